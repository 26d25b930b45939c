"""Full SC1/SC2 runs, benchmark and nominal (slow): every requirement the scenario
declares passes, and summary.json carries what a GNC engineer reads first.

Wall times of the runs alone on the 2-core development machine: sc2-leo-ideal ~7 s,
sc1-geo-ideal ~10 s, sc2-leo ~35 s, sc1-geo ~45 s (the README's results table)."""
import pytest

from .helpers import SCENARIOS, SUMMARY_METRICS, parse_report, run

pytestmark = pytest.mark.slow


@pytest.mark.timeout(1200)  # one full run: 7-45 s on an idle 2-core machine, several times that under load
@pytest.mark.parametrize("name", ["sc2_leo_ideal.toml", "sc1_geo_ideal.toml", "sc2_leo.toml", "sc1_geo.toml"])
def test_full_run_meets_every_declared_requirement(name, tmp_path):
    summary = run(SCENARIOS / name, tmp_path)
    assert summary["completed"], summary["error"]
    assert summary["captured"] is True
    for key in SUMMARY_METRICS:
        assert summary["metrics"][key] is not None, key
    failed = [r for r in summary["requirements"] if not r["passed"]]
    assert not failed, failed
    parse_report(tmp_path / "report.html")


@pytest.mark.timeout(1200)
@pytest.mark.parametrize("name", ["sc2_leo_tumble_x.toml", "sc2_leo_tumble_z.toml"])
def test_third_scenario_runs_as_written(name, tmp_path):
    """Issue 21 point 9: the one-file scenarios (no Python, at most 60 lines) run end
    to end and meet every requirement SC2 declares, as their headers report."""
    assert len((SCENARIOS / name).read_text().splitlines()) <= 60
    summary = run(SCENARIOS / name, tmp_path)
    assert summary["completed"], summary["error"]
    assert summary["captured"] is True
    assert summary["requirements"] and all(r["value"] is not None for r in summary["requirements"])
    failed = [(r["name"], r["value"]) for r in summary["requirements"] if not r["passed"]]
    assert not failed, failed
