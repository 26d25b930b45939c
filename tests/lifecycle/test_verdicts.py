"""A verdict is given only when the run's data can give it: a metric whose window
or time lies beyond the run's end is "not evaluated", and the report never hides
the run's own error."""
import json

import pytest

from lifecycle_helpers import one_line, two_instances
from proxops.master import cli

ANALYSIS = """
[[metrics]]
name = "y_final"
signal = "a.y"
reduce = "final"

[[metrics]]
name = "y_at_8"
signal = "a.y"
reduce = "at"
at = 8.0

[[metrics]]
name = "y_max_early"
signal = "a.y"
window = [0.0, 1.0]

[[metrics]]
name = "y_mean_until_low"
signal = "a.y"
reduce = "mean"
until_first = "a.y < 0.8"

[[metrics]]
name = "first_low"
signal = "a.y"
reduce = "at_first"
event = "a.y < 0.5"

[[requirements]]
name = "settles"
metric = "y_final"
max = 0.5

[[requirements]]
name = "at 8 s"
metric = "y_at_8"
max = 10.0

[[requirements]]
name = "early"
metric = "y_max_early"
max = 10.0

[[requirements]]
name = "late signal"
signal = "a.y"
window = [7.0, 10.0]
max = 10.0
"""


def _scenario(demo_fmus, scenario_file, a=None):
    path = scenario_file(two_instances(demo_fmus, a={"parameters": {"k": 0.3, **(a or {})}}),
                         ["a.y -> b.u"], stop_time=10.0)
    path.write_text(path.read_text() + ANALYSIS)
    return path


def _verdicts(out):
    s = json.loads((out / "summary.json").read_text())
    return s, {r["name"]: r for r in s["requirements"]}


def test_full_run_gives_every_verdict(tmp_path, demo_fmus, scenario_file, capsys):
    out = tmp_path / "out"
    assert cli.main(["run", str(_scenario(demo_fmus, scenario_file)), "--out", str(out),
                     "--quiet", "--strict"]) == 0
    s, req = _verdicts(out)
    assert all(r["status"] == "pass" and r["passed"] is True for r in req.values())
    assert s["metrics"]["first_low"] == pytest.approx(0.5, abs=0.05)


def test_shortened_run_does_not_judge_what_it_did_not_reach(tmp_path, demo_fmus, scenario_file,
                                                            capsys):
    out = tmp_path / "out"
    assert cli.main(["run", str(_scenario(demo_fmus, scenario_file)), "--out", str(out),
                     "--quiet", "--stop-time", "2"]) == 0
    s, req = _verdicts(out)
    assert req["early"]["status"] == "pass"  # its window [0, 1] s lies inside the run
    for name in ("settles", "at 8 s", "late signal"):
        assert req[name]["status"] == "not evaluated" and req[name]["passed"] is None
        assert req[name]["value"] is None and "the run ended at 2 s" in req[name]["reason"]
    assert s["metrics"]["y_at_8"] is None and "8 s" in s["metrics_not_evaluated"]["y_at_8"]
    # a window closed by an event the run reached (y < 0.8 near 0.7 s) is the full run's
    full = tmp_path / "full"
    assert cli.main(["run", str(_scenario(demo_fmus, scenario_file)), "--out", str(full), "--quiet"]) == 0
    whole = json.loads((full / "summary.json").read_text())["metrics"]["y_mean_until_low"]
    assert 0.8 < whole < 1.0 and s["metrics"]["y_mean_until_low"] == whole
    capsys.readouterr()
    assert cli.main(["run", str(_scenario(demo_fmus, scenario_file)), "--out", str(out),
                     "--quiet", "--stop-time", "2"]) == 0
    printed = capsys.readouterr().out
    assert "[NOT EVALUATED] at 8 s" in printed and "[FAIL]" not in printed
    # --strict does not count "not evaluated" as a pass
    assert cli.main(["run", str(_scenario(demo_fmus, scenario_file)), "--out", str(out),
                     "--quiet", "--stop-time", "2", "--strict"]) == 1


def test_the_report_never_replaces_the_run_error(tmp_path, demo_fmus, scenario_file, capsys):
    out = tmp_path / "out"
    path = _scenario(demo_fmus, scenario_file, a={"fail_at": 1.5})
    assert cli.main(["run", str(path), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "fail_at reached" in one_line(err) and "instance 'a'" in one_line(err)
    s, req = _verdicts(out)
    assert "fail_at reached" in s["reason"] and "report_error" not in s
    assert req["early"]["status"] == "pass"  # its window [0, 1] s ended before the failure
    assert req["settles"]["status"] == "not evaluated"


@pytest.mark.slow  # opens every unit of SC2: ~25 s
def test_a_bad_plant_parameter_is_reported_as_itself(tmp_path, capsys):
    """The issue's case: the plant refuses m_C = -5 at initialisation; the report
    must not replace that with "no recorded instance 'plant'"."""
    out = tmp_path / "out"
    code = cli.main(["run", "sc2-leo", "--set", "plant.m_C=-5", "--stop-time", "0.5",
                     "--out", str(out), "--quiet"])
    line = one_line(capsys.readouterr().err)
    assert code == 1 and "m_C must be > 0" in line and "instance 'plant'" in line
    s, req = _verdicts(out)
    assert "m_C must be > 0" in s["reason"] and "report_error" not in s
    assert req and all(r["status"] == "not evaluated" for r in req.values())
