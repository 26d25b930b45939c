"""Requirements on a signal are decided on-line, at every tick, and the report takes
those verdicts instead of re-reading the log; with every step recorded they equal
what the log gives (report.check_requirements on the re-read log is the oracle)."""
import math

import pytest

from proxops.master import report
from proxops.master.report import RunSpan, SignalSet, check_requirements, load_signals, postprocess
from proxops.master.runner import run_scenario

REQUIREMENTS = """
[[requirements]]
name = "mixed rates, held values"     # b (0.05 s) against decay (0.1 s): the log's hold
signal = "b.y - 3 * decay.y"
max = 1.0

[[requirements]]
name = "b below 1.5 from 0.5 s"
signal = "b.y"
from_first = "decay.t_local >= 0.5"
max = 1.5

[[requirements]]
name = "decay above 0.5 until 1 s"    # fails once it falls below
signal = "decay.y"
until_first = "decay.t_local >= 1.0"
min = 0.5

[[requirements]]
name = "decay above 0.01 in [1, 2] s"
signal = "decay.y"
window = [1.0, 2.0]
min = 0.01
"""


def _scenario(demo_fmus, scenario_file, stop_time=3.0):
    path = scenario_file({"decay": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1,
                                    "parameters": {"k": 1.0}},
                          "b": {"fmu": str(demo_fmus("gain", "2.0")), "step": 0.05,
                                "parameters": {"k": 3.0}}},
                         ["decay.y -> b.u"], stop_time=stop_time)
    path.write_text(path.read_text() + REQUIREMENTS)
    return path


def _from_log(sc_path, out, summary):
    from proxops.master import scenario
    sc = scenario.load(sc_path)
    span = RunSpan(reached_s=summary["sim_time_s"], stop_s=3.0)
    return check_requirements(sc.requirements, {}, SignalSet(load_signals(out / "run.mcap")), span)


def test_live_verdicts_are_reported_and_equal_the_log(tmp_path, demo_fmus, scenario_file, monkeypatch):
    path = _scenario(demo_fmus, scenario_file)
    recomputed = []
    real = report.compute_metric
    monkeypatch.setattr(report, "compute_metric",
                        lambda spec, *a, **k: recomputed.append(spec["name"]) or real(spec, *a, **k))
    summary, result = run_scenario(path, out_dir=tmp_path / "out", post=postprocess)
    assert result.completed and recomputed == []   # no requirement was read back from the log
    live = {r["name"]: r for r in summary["requirements"]}
    oracle = {r["name"]: r for r in _from_log(path, tmp_path / "out", summary)}
    assert live == oracle
    assert live["decay above 0.5 until 1 s"]["passed"] is False
    assert live["decay above 0.5 until 1 s"]["value"] == pytest.approx(math.exp(-1.0), rel=1e-12)
    assert live["b below 1.5 from 0.5 s"]["value"] == pytest.approx(3 * math.exp(-0.5), rel=1e-12)
    assert live["decay above 0.01 in [1, 2] s"]["value"] == pytest.approx(math.exp(-2.0), rel=1e-12)
    assert any("decay above 0.5 until 1 s" in w and "fails at" in w for w in summary["warnings"])


def test_a_shortened_run_leaves_a_later_window_not_evaluated(tmp_path, demo_fmus, scenario_file):
    path = _scenario(demo_fmus, scenario_file)
    summary, _ = run_scenario(path, out_dir=tmp_path / "out", post=postprocess,
                              overrides={"stop_time": 1.5})
    live = {r["name"]: r for r in summary["requirements"]}
    later = live["decay above 0.01 in [1, 2] s"]
    assert later["status"] == "not evaluated" and "ends at 2 s" in later["reason"]
    # a window its until_first event closed (at 1 s) inside the run is judged, as in a full run
    closed = live["decay above 0.5 until 1 s"]
    assert closed["status"] == "fail" and closed["value"] == pytest.approx(math.exp(-1.0), rel=1e-12)
    assert live == {r["name"]: r for r in _from_log(path, tmp_path / "out", summary)}
