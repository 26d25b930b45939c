"""Campaigns that never mix two campaigns, report the real reason, do not depend on
the order runs finish, and leave no orphan run behind when they are killed."""
import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from lifecycle_helpers import CLI, long_run, one_line, start, two_instances
from proxops.master import campaign, cli

MC = """
[[metrics]]
name = "y_final"
signal = "a.y"
reduce = "final"

[analysis.monte_carlo]
runs = 3
seed = 11

[[analysis.monte_carlo.dispersions]]
parameter = "a.k"
relative = 0.3
"""


@pytest.fixture
def mc_scenario(demo_fmus, scenario_file):
    def make(a=None, name="camp"):
        path = scenario_file(two_instances(demo_fmus, a={"parameters": a or {}}), ["a.y -> b.u"],
                             stop_time=1.0, name=name)
        path.write_text(path.read_text() + MC)
        return path
    return make


def _mc(path, out, *extra):
    return cli.main(["mc", str(path), "--out", str(out), "--workers", "2", *map(str, extra)])


@pytest.mark.slow  # four small campaigns: ~15 s
def test_resume_refuses_another_campaigns_folder(tmp_path, mc_scenario, capsys):
    path, out = mc_scenario(), tmp_path / "mc"
    assert _mc(path, out, "--runs", 2) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["seed"] == 11 and manifest["stop_time"] is None and manifest["code_version"]
    capsys.readouterr()
    assert _mc(path, out, "--resume", "--seed", 99) == 2
    assert "made with seed 11, not 99" in one_line(capsys.readouterr().err)
    assert _mc(path, out, "--resume", "--stop-time", 0.5) == 2
    assert "stop_time null, not 0.5" in one_line(capsys.readouterr().err)
    path.write_text(path.read_text().replace("relative = 0.3", "relative = 0.2"))
    assert _mc(path, out, "--resume") == 2
    assert "made with dispersions" in one_line(capsys.readouterr().err)
    assert json.loads((out / "campaign.json").read_text())["seed"] == 11  # nothing rewritten


def test_statistics_do_not_depend_on_the_order_runs_finished():
    values = [1e16, 1.0, -1e16, 1.0, 3.0, 0.1, 0.7]
    assert np.mean(values) != np.mean(values[::-1])  # order-sensitive in floating point
    runs = {k: {"index": k, "ok": True, "metrics": {"m": v}} for k, v in enumerate(values)}
    backwards = {k: runs[k] for k in reversed(range(len(values)))}
    assert json.dumps(campaign.statistics(runs)) == json.dumps(campaign.statistics(backwards))


@pytest.mark.slow  # three small campaigns: ~40 s
def test_no_successful_run_is_a_failed_campaign_and_retry_failed_reruns(tmp_path, mc_scenario,
                                                                         capsys):
    out = tmp_path / "mc"
    assert _mc(mc_scenario(a={"fail_at": 0.3}), out) == 1
    doc = json.loads((out / "campaign.json").read_text())
    assert doc["succeeded"] == 0 and len(doc["failed"]) == 3
    assert all("fail_at reached" in f["reason"] for f in doc["failed"])
    assert "no run of the campaign succeeded" in capsys.readouterr().err
    stamp = (out / "runs/run_0000/result.json").stat().st_mtime_ns
    assert _mc(mc_scenario(a={"fail_at": 0.3}), out, "--resume") == 1
    assert (out / "runs/run_0000/result.json").stat().st_mtime_ns == stamp  # kept as failed
    assert _mc(mc_scenario(a={"fail_at": 0.3}), out, "--retry-failed") == 1
    assert (out / "runs/run_0000/result.json").stat().st_mtime_ns != stamp  # run again


def test_failure_reason_is_the_error_not_the_traceback_header():
    tb = ("Traceback (most recent call last):\n  File \"x.py\", line 1, in <module>\n"
          "    boom()\nRuntimeError: the real cause\n")
    assert campaign.failure_reason(tb, 1) == "the run process raised RuntimeError: the real cause"
    assert campaign.failure_reason("warning: w\nerror: m_C must be > 0\n", 1) == "m_C must be > 0"
    assert campaign.failure_reason("", 3) == "exit status 3"


@pytest.mark.parametrize("args,needle", [
    (["--workers", "-1"], "--workers must be >= 1"),
    (["--seed", "-1"], "--seed must be >= 0"),
    (["--runs", "0"], "--runs must be >= 1"),
    pytest.param(["--scheduler", "tcp://127.0.0.1:9"],
                 "cannot reach the Dask scheduler at tcp://127.0.0.1:9",
                 marks=pytest.mark.slow),  # waits for the connection timeout: ~20 s
])
def test_bad_campaign_options_are_one_line(tmp_path, mc_scenario, capsys, args, needle):
    t0 = time.monotonic()
    assert _mc(mc_scenario(), tmp_path / "mc", *args) == 2
    assert needle in one_line(capsys.readouterr().err)
    assert time.monotonic() - t0 < 60


def test_a_rerun_never_reads_the_previous_attempts_summary(tmp_path, mc_scenario):
    """The old summary stays in the folder (it marks it as a run's for the rerun's
    output-folder check) but an attempt that writes none is not judged by it."""
    out = tmp_path / "run_0000"
    spec = campaign.RunSpec(index=0, label="nominal", overrides={}, out_dir=str(out))
    first = campaign.execute(str(mc_scenario()), spec, timeout_s=120.0)
    assert first["ok"], first
    again = campaign.execute(str(mc_scenario()), spec, timeout_s=120.0)   # a run folder: reused
    assert again["ok"] and again["metrics"] == first["metrics"], again
    # an attempt that cannot start writes no summary: not the previous one's verdict
    broken = campaign.execute(str(tmp_path / "missing.toml"), spec, timeout_s=120.0)
    assert not broken["ok"] and broken["metrics"] == {}, broken
    assert json.loads((out / "summary.json").read_text())["completed"] is True  # still there


def test_relative_out_is_absolute_before_it_reaches_the_workers(tmp_path, monkeypatch, mc_scenario):
    monkeypatch.chdir(tmp_path)
    from proxops.master import campaign_report, scenario
    sc = scenario.load(mc_scenario())
    out = campaign_report.CampaignOptions(out="rel/mc").folder(sc, "mc")
    assert out.is_absolute() and out == tmp_path / "rel" / "mc"
    specs = campaign.monte_carlo_runs(sc, 2, 1, out)
    assert all(Path(s.out_dir).is_absolute() for s in specs)


def _pids_writing(out: Path) -> list[int]:
    """Processes holding a file under ``out`` open (a run holds its run.mcap and its
    folder's lock; a worker's run process does so only while it runs one)."""
    found, prefix = [], str(out) + os.sep
    for p in Path("/proc").iterdir():
        if p.name.isdigit() and int(p.name) != os.getpid():
            try:
                targets = [os.readlink(fd) for fd in (p / "fd").iterdir()]
            except OSError:
                continue
            if any(t.startswith(prefix) for t in targets):
                found.append(int(p.name))
    return found


@pytest.mark.slow  # a campaign of two long runs, killed: ~16 s
def test_killed_campaign_leaves_no_run_writing_and_second_campaign_refuses(tmp_path, demo_fmus,
                                                                          scenario_file):
    path = long_run(demo_fmus, scenario_file)
    path.write_text(path.read_text() + MC.replace('"a.y"', '"a.y"'))
    out = tmp_path / "mc"
    parent = start(["mc", path, "--out", out, "--workers", "2", "--runs", "2"])
    try:
        t0 = time.monotonic()
        while len(list(out.glob("runs/run_*/run.mcap"))) < 2:
            assert time.monotonic() - t0 < 120, "the campaign's runs did not start"
            time.sleep(0.2)
        second = subprocess.run([*CLI, "mc", str(path), "--out", str(out), "--runs", "2"],
                                capture_output=True, text=True, timeout=120)
        assert second.returncode == 2 and "another campaign" in one_line(second.stderr)
        assert _pids_writing(out)  # the runs are going
    finally:
        parent.send_signal(signal.SIGKILL)
        parent.wait()
    t0 = time.monotonic()
    while _pids_writing(out) and time.monotonic() - t0 < 10:
        time.sleep(0.2)
    assert _pids_writing(out) == []
    sizes = [p.stat().st_size for p in out.glob("runs/run_*/run.mcap")]
    time.sleep(2.0)
    assert [p.stat().st_size for p in out.glob("runs/run_*/run.mcap")] == sizes  # nobody writes


@pytest.mark.slow  # two small campaigns: ~20 s
def test_identical_campaigns_give_bit_identical_campaign_json(tmp_path, mc_scenario):
    path = mc_scenario()
    assert _mc(path, tmp_path / "one", "--runs", 5) == 0
    assert _mc(path, tmp_path / "two", "--runs", 5) == 0
    one, two = ((tmp_path / d / "campaign.json").read_bytes() for d in ("one", "two"))
    assert one == two and json.loads(one)["metrics"]["y_final"]["n"] == 5


def _reused_against_fresh(path, tmp_path, n_runs, seed, stop_time=None):
    """Runs 0..n-1 in one reused run process, then the last run alone in a fresh
    process: (results in the reused process, the fresh result, the pids used)."""
    from proxops.master import scenario as scenario_mod
    from proxops.master.diff import diff_runs

    sc = scenario_mod.load(path)
    specs = campaign.monte_carlo_runs(sc, n_runs, seed, tmp_path / "reused")
    worker = campaign.RunProcess()
    pids = []
    try:
        campaign._RUN_PROCESSES.process, saved = worker, campaign._RUN_PROCESSES.process
        reused = []
        for spec in specs:
            reused.append(campaign.execute(str(path), spec, 300.0, stop_time))
            pids.append(worker.proc.pid)
    finally:
        campaign._RUN_PROCESSES.process = saved
        worker.close()
    alone = campaign.monte_carlo_runs(sc, n_runs, seed, tmp_path / "fresh")[-1]
    fresh = campaign.execute(str(path), alone, 300.0, stop_time, fresh_process=True)
    difference = diff_runs(specs[-1].out_dir, alone.out_dir)
    assert difference.same, "\n".join(difference.lines)
    return reused, fresh, pids


def test_a_run_in_a_reused_run_process_equals_it_in_a_fresh_process(tmp_path, mc_scenario):
    """A worker's run process runs the campaign's runs one after another; run k
    there gives the log (message for message) and result of run k alone in a
    process of its own."""
    reused, fresh, pids = _reused_against_fresh(mc_scenario(), tmp_path, 3, 11)
    assert len(set(pids)) == 1  # the three runs in one process
    assert all(r["ok"] for r in reused) and fresh["ok"]
    assert reused[-1]["metrics"] == fresh["metrics"] and reused[-1]["metrics"]
    assert len({json.dumps(r["metrics"]) for r in reused}) == 3  # the runs differ by their draws


def test_a_run_process_is_replaced_after_a_run_that_ended_it(tmp_path, mc_scenario):
    """A worker's run process that is gone (a crash, the watchdog's exit, here a
    kill between two runs) is replaced: the next run gets a new one."""
    from proxops.master import scenario as scenario_mod
    path = mc_scenario()
    specs = campaign.monte_carlo_runs(scenario_mod.load(path), 2, 11, tmp_path / "mc")
    worker = campaign.RunProcess()
    try:
        campaign._RUN_PROCESSES.process, saved = worker, campaign._RUN_PROCESSES.process
        first = campaign.execute(str(path), specs[0], 120.0)
        pid = worker.proc.pid
        os.kill(pid, signal.SIGKILL)  # between runs: the next run notices it is gone
        worker.proc.wait()
        second = campaign.execute(str(path), specs[1], 120.0)
        assert first["ok"] and second["ok"] and worker.proc.pid != pid
    finally:
        campaign._RUN_PROCESSES.process = saved
        worker.close()


@pytest.mark.slow  # four 0.5 s SC2 runs with every Python unit: ~60 s under load
def test_a_reused_run_process_gives_sc2_leo_runs_bit_for_bit(tmp_path):
    """The pythonfmu units (navigation, guidance, control, cameras, sensors) keep no
    state from one run to the next in a reused run process: run 2 of the SC2
    Monte Carlo after runs 0 and 1 there is run 2 alone, message for message."""
    from proxops.master.runner import find_scenario
    reused, fresh, pids = _reused_against_fresh(find_scenario("sc2-leo"), tmp_path, 3, 7,
                                                stop_time=0.5)
    assert len(set(pids)) == 1 and all(r["ok"] for r in reused) and fresh["ok"]


def test_campaign_runs_compute_metrics_and_requirements_without_the_pictures(tmp_path, demo_fmus):
    """`run --metrics-only` (what a campaign's runs do): the summary's metrics and
    requirements of a full run, and neither plots/ nor report.html."""
    demo_fmus("decay", "2.0")
    full, lean = tmp_path / "full", tmp_path / "lean"
    assert cli.main(["run", "demo", "--out", str(full), "--quiet"]) == 0
    assert cli.main(["run", "demo", "--out", str(lean), "--quiet", "--metrics-only"]) == 0
    a, b = (json.loads((d / "summary.json").read_text()) for d in (full, lean))
    assert a["metrics"] and a["requirements"]
    assert (a["metrics"], a["requirements"]) == (b["metrics"], b["requirements"])
    assert (full / "report.html").is_file() and any((full / "plots").iterdir())
    assert not (lean / "report.html").exists() and not (lean / "plots").exists()
