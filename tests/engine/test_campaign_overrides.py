"""``proxops mc S --set ... --replace ...``: a Monte Carlo campaign with another
unit in a slot (the combined vs decoupled comparison) or a value changed in every
run, over the same draws as the plain campaign (run k for run k)."""
import json

import pytest

from proxops.master import campaign_report, cli
from proxops.master.errors import ProxopsError

CAMPAIGN = """
[[metrics]]
name = "y_final"
signal = "decay.y"
reduce = "final"

[[metrics]]
name = "g_final"
signal = "gain.y"
reduce = "final"

[analysis.monte_carlo]
runs = 2
seed = 5

[[analysis.monte_carlo.dispersions]]
parameter = "decay.k"
relative = 0.3
"""


@pytest.fixture
def mc_scenario(demo_fmus, scenario_file):
    path = scenario_file({"decay": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1},
                          "gain": {"unit": "demo_gain", "step": 0.1}},
                         ["decay.y -> gain.u"], stop_time=1.0, name="mcov")
    path.write_text(path.read_text() + CAMPAIGN)
    return path


def _runs(out):
    return {k: (json.loads((out / f"runs/run_{k:04d}/overrides.json").read_text()),
                json.loads((out / f"runs/run_{k:04d}/result.json").read_text())) for k in range(2)}


def test_every_run_gets_the_overrides_over_the_same_draws(tmp_path, mc_scenario):
    opts = dict(workers=1, timeout_s=120.0)
    plain, other = tmp_path / "plain", tmp_path / "other"
    assert campaign_report.monte_carlo(mc_scenario, campaign_report.CampaignOptions(out=plain, **opts)) == 0
    assert cli.main(["mc", str(mc_scenario), "--out", str(other), "--workers", "1",
                     "--set", "decay.x0=2.0", "--replace", "gain=demo_decay"]) == 0
    a, b = _runs(plain), _runs(other)
    for k in range(2):
        (ov_a, res_a), (ov_b, res_b) = a[k], b[k]
        assert ov_b["replaces"] == ["gain=demo_decay"] and ov_a["replaces"] == []
        assert ov_b["sets"] == ["decay.x0=2.0", *ov_a["sets"]]      # the same draw of decay.k
        assert ov_b["seed"] == ov_a["seed"]
        # decay.y is linear in x0 and does not see the gain slot: exactly twice the plain run
        assert res_b["metrics"]["y_final"] == pytest.approx(2 * res_a["metrics"]["y_final"], rel=1e-12)
        # the gain slot now holds a decay unit: its output is another one
        assert res_b["metrics"]["g_final"] != pytest.approx(res_a["metrics"]["g_final"], rel=1e-3)
    doc = json.loads((other / "campaign.json").read_text())
    assert doc["replaces"] == ["gain=demo_decay"] and doc["sets"] == ["decay.x0=2.0"]
    manifest = json.loads((other / "manifest.json").read_text())
    assert manifest["replaces"] == ["gain=demo_decay"]
    # resuming it as the plain campaign is refused: another campaign
    with pytest.raises(ProxopsError, match="replaces"):
        campaign_report.monte_carlo(mc_scenario, campaign_report.CampaignOptions(out=other, resume=True, **opts))


def test_a_bad_override_is_one_line_before_any_run(tmp_path, mc_scenario, capsys):
    out = tmp_path / "bad"
    assert cli.main(["mc", str(mc_scenario), "--out", str(out), "--replace", "nothere=demo_decay"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no instance 'nothere'" in err[0] and "Traceback" not in err[0]
    assert not (out / "runs").exists()
