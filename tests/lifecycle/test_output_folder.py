"""Output folders with a lifecycle: one run at a time per folder, never old and new
files mixed, summary.json written however the run ends, temporary folders removed."""
import errno
import json
import signal

import pytest
from mcap.reader import make_reader

from lifecycle_helpers import long_run, one_line, start, summary, two_instances, wait_for_running
from proxops.master import cli
from proxops.master.recorder import Recorder
from proxops.master.runner import run_scenario


def _mcap_messages(path):
    with open(path, "rb") as f:
        reader = make_reader(f)  # the indexed reader: needs a finished file (footer, summary)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        return meta, [m for _, _, m in reader.iter_messages()]


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_stops_the_run_with_a_finished_mcap_and_a_summary(tmp_path, demo_fmus, scenario_file,
                                                                 sig, code):
    out = tmp_path / "out"
    proc = start(["run", long_run(demo_fmus, scenario_file), "--out", out, "--quiet", "--no-report"])
    wait_for_running(out)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert one_line(err) == f"error: interrupted by {signal.Signals(sig).name}" \
        or one_line(err).startswith(f"error: at t = ")  # the time it stopped, when known
    s = summary(out)
    assert s["completed"] is False and signal.Signals(sig).name in s["reason"]
    meta, msgs = _mcap_messages(out / "run.mcap")
    assert meta["scenario"]["run_id"] == s["run_id"]
    last = max(m.log_time for m in msgs) / 1e9
    assert s["sim_time_s"] > 0.1 and last == pytest.approx(s["sim_time_s"], abs=0.01)
    assert "Fatal" not in s["reason"]  # not blamed on an FMU


def test_second_run_into_the_same_folder_refuses_in_one_line(tmp_path, demo_fmus, scenario_file):
    out = tmp_path / "out"
    first = start(["run", long_run(demo_fmus, scenario_file), "--out", out, "--quiet", "--no-report"])
    try:
        wait_for_running(out)
        second = start(["run", "demo", "--out", out, "--quiet"])
        _, err = second.communicate(timeout=120)
        assert second.returncode == 2
        line = one_line(err)
        assert "another proxops run" in line and str(first.pid) in line and str(out) in line
        assert summary(out)["reason"] == "running"  # the first run's folder untouched
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=60)
    assert first.returncode == 143
    _mcap_messages(out / "run.mcap")  # the first run's MCAP is intact


def test_killed_run_never_leaves_the_previous_summary(tmp_path, demo_fmus, scenario_file):
    """Run 2 s into o, then a long run into o killed: o/ says the long run did not finish."""
    out = tmp_path / "out"
    short = scenario_file(two_instances(demo_fmus), ["a.y -> b.u"], stop_time=2.0, name="short",
                          record='formats = ["mcap", "csv"]')
    assert cli.main(["run", str(short), "--out", str(out), "--quiet"]) == 0
    old = summary(out)
    assert old["completed"] and (out / "a.csv").exists()
    proc = start(["run", long_run(demo_fmus, scenario_file), "--out", out, "--quiet", "--no-report"])
    wait_for_running(out)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    s = summary(out)
    assert s["run_id"] != old["run_id"]
    assert s["completed"] is False and s["reason"] == "running" and s["scenario"] == "long"
    assert not (out / "a.csv").exists()  # the old run's files went when the new one started
    assert (out / ".proxops.lock").exists()  # a killed run leaves its lock file, free


def test_a_finished_run_leaves_no_lock_file(tmp_path, demo_fmus, scenario_file):
    out = tmp_path / "out"
    ok = scenario_file(two_instances(demo_fmus), ["a.y -> b.u"], stop_time=0.5, name="ok")
    s, _ = run_scenario(ok, out_dir=out)
    assert s["completed"] and not (out / ".proxops.lock").exists()
    run_scenario(ok, out_dir=out)   # and the folder is still a run folder for the next run
    assert summary(out)["completed"] and not (out / ".proxops.lock").exists()


def test_a_lock_taken_on_a_removed_lock_file_is_not_held(tmp_path):
    """Open, then the holder releases (removing the file), then flock: that lock is on
    a file nobody else opens, so acquire takes the current file's instead."""
    import fcntl
    import os
    from proxops.master.lifecycle import _Lock
    path = tmp_path / ".proxops.lock"
    first = _Lock(path)
    assert first.acquire()
    late = os.open(path, os.O_RDWR)           # a second process's open, before the release
    assert not _Lock(path).acquire()          # held: refused
    first.release()
    assert not path.exists()
    fcntl.flock(late, fcntl.LOCK_EX | fcntl.LOCK_NB)   # succeeds on the removed file ...
    assert not _Lock(path)._is_current(late)            # ... which acquire would not accept
    os.close(late)
    second = _Lock(path)
    assert second.acquire() and second._is_current(second.fd) and not _Lock(path).acquire()
    second.release()


def test_failed_rerun_replaces_the_whole_previous_run(tmp_path, demo_fmus, scenario_file):
    out = tmp_path / "out"
    ok = scenario_file(two_instances(demo_fmus), ["a.y -> b.u"], stop_time=2.0, name="ok")
    run_scenario(ok, out_dir=out)
    bad = scenario_file(two_instances(demo_fmus, a={"parameters": {"fail_at": 0.5}}), ["a.y -> b.u"],
                        stop_time=2.0, name="bad")
    s, result = run_scenario(bad, out_dir=out)
    assert not result.completed
    on_disk = summary(out)
    assert on_disk["scenario"] == "bad" and on_disk["completed"] is False
    assert "fail_at reached" in on_disk["reason"] and on_disk["sim_time_s"] == pytest.approx(0.5)
    meta, msgs = _mcap_messages(out / "run.mcap")
    assert meta["scenario"]["run_id"] == on_disk["run_id"]
    assert max(m.log_time for m in msgs) <= 500_000_000


def test_refusal_before_time_zero_is_in_the_summary_too(tmp_path, demo_fmus, scenario_file, capsys):
    out = tmp_path / "out"
    path = scenario_file(two_instances(demo_fmus), ["a.y -> b.nothere"], name="wired")
    assert cli.main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    line = one_line(capsys.readouterr().err)
    s = summary(out)
    assert s["completed"] is False and s["phase"] == "setup" and "nothere" in s["reason"]
    assert s["reason"] in line


def test_temporary_folders_are_removed_and_stale_ones_swept(tmp_path, demo_fmus, scenario_file):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {"TMPDIR": str(tmp)}
    out = tmp_path / "out"
    short = scenario_file(two_instances(demo_fmus), ["a.y -> b.u"], stop_time=1.0, name="short")
    proc = start(["run", short, "--out", out, "--quiet"], env=env)
    proc.communicate(timeout=120)
    assert proc.returncode == 0 and list(tmp.iterdir()) == []
    proc = start(["run", long_run(demo_fmus, scenario_file), "--out", out, "--quiet", "--no-report"],
                 env=env)
    wait_for_running(out)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    stale = list(tmp.iterdir())
    assert len(stale) == 1 and any(p.name.startswith("proxops-fmu-") for p in stale[0].iterdir())
    proc = start(["run", short, "--out", tmp_path / "out2", "--quiet"], env=env)
    proc.communicate(timeout=120)
    assert proc.returncode == 0 and list(tmp.iterdir()) == []


def test_a_run_starting_in_parallel_never_sweeps_a_fresh_temporary_folder(tmp_path, monkeypatch):
    """The race behind a FileNotFoundError on a run's lock in parallel campaigns:
    another run's sweep came between the creation of a temporary folder and its
    lock, took it for a killed run's and removed it."""
    import tempfile

    from proxops.master.lifecycle import TEMP_PREFIX, RunTemp
    real_mkdtemp = tempfile.mkdtemp
    swept = []

    def mkdtemp_then_another_run_sweeps(*args, **kwargs):
        path = real_mkdtemp(*args, **kwargs)
        swept.append(RunTemp.sweep_stale(tmp_path))
        return path

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    monkeypatch.setattr(tempfile, "mkdtemp", mkdtemp_then_another_run_sweeps)
    with RunTemp() as run_temp:
        assert swept == [0] and run_temp.path.is_dir()
        assert run_temp.path.name.startswith(TEMP_PREFIX)
        assert RunTemp.sweep_stale(tmp_path) == 0 and run_temp.path.is_dir()  # locked: alive
    assert list(tmp_path.iterdir()) == []


def test_out_that_is_a_file_or_unwritable_is_one_line(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("x")
    assert cli.main(["run", "demo", "--out", str(f), "--quiet"]) == 2
    assert "must be a folder" in one_line(capsys.readouterr().err)
    assert cli.main(["run", "demo", "--out", "/proc/proxops-no-such-dir/out", "--quiet"]) == 2
    line = one_line(capsys.readouterr().err)
    assert line.startswith("error: /proc/proxops-no-such-dir/out")


def test_full_disk_during_the_run_is_a_failed_run_with_a_summary(tmp_path, demo_fmus, scenario_file,
                                                                 monkeypatch):
    path = scenario_file(two_instances(demo_fmus), ["a.y -> b.u"], stop_time=5.0)
    real = Recorder.record
    calls = {"n": 0}

    def record(self, node, t):
        calls["n"] += 1
        if calls["n"] > 30:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, node, t)

    monkeypatch.setattr(Recorder, "record", record)
    s, result = run_scenario(path, out_dir=tmp_path / "out")
    assert not result.completed and "no space left" in s["reason"]
    assert summary(tmp_path / "out")["completed"] is False


def test_relative_out_is_made_absolute_at_start(tmp_path, demo_fmus, scenario_file, monkeypatch):
    """FMPy can change the working directory when an FMU fails to load; the run's
    folder must not move with it."""
    import os
    path = scenario_file(two_instances(demo_fmus), ["a.y -> b.u"], stop_time=1.0)
    monkeypatch.chdir(tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    from proxops.master import system as system_mod
    real = system_mod.System.__init__

    def init(self, *a, **kw):
        os.chdir(elsewhere)  # what a failing library load can do
        real(self, *a, **kw)

    monkeypatch.setattr(system_mod.System, "__init__", init)
    run_scenario(path, out_dir="rel")
    assert (tmp_path / "rel" / "summary.json").exists() and not (elsewhere / "rel").exists()
    assert os.getcwd() == str(tmp_path)  # and the working directory is given back


def test_timeout_stops_the_run_at_a_communication_point(tmp_path, demo_fmus, scenario_file):
    out = tmp_path / "out"
    proc = start(["run", long_run(demo_fmus, scenario_file), "--out", out, "--quiet", "--no-report",
                  "--timeout", "3"])
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1
    line = one_line(err)
    assert "timed out after 3 s of wall time (--timeout)" in line and "did not return" not in line
    s = summary(out)
    assert s["completed"] is False and s["reason"] == line[len("error: "):]
    _, msgs = _mcap_messages(out / "run.mcap")
    assert max(m.log_time for m in msgs) / 1e9 == pytest.approx(s["sim_time_s"], abs=0.01)


@pytest.mark.slow  # SC2 with all its Python units: ~30 s
def test_sigint_during_python_fmus_is_not_blamed_on_an_fmu(tmp_path):
    """Ctrl-C used to raise KeyboardInterrupt inside a Python FMU's doStep, which
    came back as that FMU's "Fatal" (camera_cs); now the master stops itself."""
    out = tmp_path / "out"
    proc = start(["run", "sc2-leo", "--stop-time", "60", "--out", out, "--quiet", "--no-report"])
    wait_for_running(out, timeout=240)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    s = summary(out)
    assert s["reason"].endswith("interrupted by SIGINT") and "Fatal" not in s["reason"]
    assert "instance" not in one_line(err)
    _mcap_messages(out / "run.mcap")  # finished


def test_an_internal_error_is_one_line_with_a_summary(tmp_path, demo_fmus, scenario_file,
                                                      monkeypatch, capsys):
    """A bug in the master (here: an observer that raises) is not the user's input,
    but it still ends as one line and a finished MCAP, not a traceback."""
    from proxops.master import live
    path = scenario_file(two_instances(demo_fmus), ["a.y -> b.u"], stop_time=2.0)

    def broken(self, t_ticks, master):
        if t_ticks > 500_000_000:
            raise KeyError("no such thing")
    monkeypatch.setattr(live.OnlineChecks, "__call__", broken)
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--quiet"]) == 1
    line = one_line(capsys.readouterr().err)
    assert line.startswith("error: internal error: KeyError") and "PROXOPS_DEBUG" in line
    assert summary(out)["completed"] is False
    _mcap_messages(out / "run.mcap")


def test_a_folder_that_was_never_a_run_folder_is_not_cleared(tmp_path, capsys):
    mine = tmp_path / "mine"
    (mine / "plots").mkdir(parents=True)
    (mine / "plots" / "my_figure.png").write_bytes(b"not proxops")
    assert cli.main(["run", "demo", "--out", str(mine), "--quiet"]) == 2
    assert "not a proxops run folder" in one_line(capsys.readouterr().err)
    assert (mine / "plots" / "my_figure.png").exists() and not (mine / ".proxops.lock").exists()
    other = tmp_path / "other"  # unrelated files, none with a run's names: the run goes beside
    other.mkdir()
    (other / "notes.txt").write_text("x")
    assert cli.main(["run", "demo", "--out", str(other), "--quiet"]) == 0
    assert (other / "notes.txt").exists() and (other / "summary.json").exists()
