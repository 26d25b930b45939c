"""run --isolate: a segfault inside an FMU's code ends only the child process; the
parent prints one line and leaves a finished MCAP and a summary."""
import signal

from mcap.reader import make_reader

from lifecycle_helpers import long_run, one_line, start, summary


def test_a_crashing_fmu_becomes_a_message_a_finished_mcap_and_a_summary(tmp_path, demo_fmus,
                                                                        scenario_file):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    out = tmp_path / "out"
    # late enough that the MCAP has been flushed (once per wall second) before the crash
    path = long_run(demo_fmus, scenario_file, a={"crash_at": 40.0})
    proc = start(["run", path, "--out", out, "--quiet", "--no-report", "--isolate"],
                 env={"TMPDIR": str(tmp)})
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 1, err
    line = one_line(err)
    # the instance, the call and the time come from the run process's call note
    assert line.startswith("error: instance 'a', in doStep, at t = 40 s: the run process died "
                           "with SIGSEGV"), line
    assert "run.mcap finished" in line
    s = summary(out)
    assert s["completed"] is False and "SIGSEGV" in s["reason"]
    with open(out / "run.mcap", "rb") as f:
        msgs = [m for _, _, m in make_reader(f).iter_messages()]
    last = max(m.log_time for m in msgs) / 1e9
    assert 0.0 < last <= 40.0 and s["sim_time_s"] == last
    assert list(tmp.iterdir()) == []  # the child's extracted FMUs are gone too


def test_isolated_run_passes_signals_and_exit_codes_through(tmp_path, demo_fmus, scenario_file):
    out = tmp_path / "out"
    proc = start(["run", long_run(demo_fmus, scenario_file), "--out", out, "--quiet", "--no-report",
                  "--isolate"])
    import time
    t0 = time.monotonic()
    while not (out / "run.mcap").exists() or (out / "run.mcap").stat().st_size < 20_000:
        assert time.monotonic() - t0 < 120
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)  # to the parent only: passed on to the run
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and "interrupted by SIGTERM" in one_line(err)
    assert summary(out)["reason"].endswith("interrupted by SIGTERM")
