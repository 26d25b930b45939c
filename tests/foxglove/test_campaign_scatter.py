"""The Monte Carlo report's scatter of one metric against another
([[analysis.monte_carlo.scatter]]; SC2/SC1 plot the EE position error at grasp
against the EE attitude error at grasp)."""

import numpy as np
import pytest

from proxops.master import campaign_report

CAMPAIGN = """
[[metrics]]
name = "y_final"
signal = "decay.y"
reduce = "final"

[[metrics]]
name = "y_max"
signal = "decay.y"
reduce = "max"

[analysis.monte_carlo]
runs = 3
seed = 5

[[analysis.monte_carlo.dispersions]]
parameter = "decay.k"
relative = 0.3

[[analysis.monte_carlo.scatter]]
x = "y_final"
y = "y_max"
x_max = 0.5
"""


def test_the_scatter_has_one_point_per_successful_run(tmp_path, monkeypatch):
    seen = {}

    def fake(xs, ys, runs, path, *args, **kw):
        seen.update(xs=xs, ys=ys, runs=runs, limits=kw.get("limits"))
        path.write_bytes(b"png")
        return path

    monkeypatch.setattr("proxops.master.report_media.scatter", fake)
    results = {0: {"ok": True, "index": 0, "metrics": {"a": 0.1, "b": 2.0}},
               1: {"ok": False, "index": 1, "metrics": {}},
               2: {"ok": True, "index": 2, "metrics": {"a": 0.3, "b": None}},  # not evaluated
               3: {"ok": True, "index": 3, "metrics": {"a": 0.2, "b": 1.0}}}
    (path,) = campaign_report._scatters(results, [{"x": "a", "y": "b", "y_max": 1.5}], tmp_path)
    assert path.name == "scatter_a_b.png"
    assert seen == {"xs": [0.1, 0.2], "ys": [2.0, 1.0], "runs": [0, 3], "limits": (None, 1.5)}


def test_campaign_report_embeds_the_scatter(tmp_path, demo_fmus, scenario_file):
    path = scenario_file({"decay": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1}}, [],
                         stop_time=1.0, name="camp")
    path.write_text(path.read_text() + CAMPAIGN)
    out = tmp_path / "mc"
    options = campaign_report.CampaignOptions(out=out, workers=1, timeout_s=120.0)
    assert campaign_report.monte_carlo(path, options) == 0
    png = out / "plots" / "scatter_y_final_y_max.png"
    from PIL import Image

    with Image.open(png) as im:
        assert im.size[0] > 300 and np.asarray(im.convert("L")).std() > 10
    assert 'alt="scatter_y_final_y_max"' in (out / "report.html").read_text()


def test_a_scatter_without_its_axes_is_refused(tmp_path, scenario_file, demo_fmus):
    from proxops.master import scenario
    from proxops.master.errors import ScenarioError

    path = scenario_file({"decay": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1}}, [],
                         stop_time=1.0, name="bad")
    path.write_text(path.read_text() + "\n[analysis.monte_carlo]\n[[analysis.monte_carlo.scatter]]\nx = \"y_final\"\n")
    with pytest.raises(ScenarioError, match="scatter.*needs y"):
        scenario.load(path)
