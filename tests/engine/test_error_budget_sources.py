"""Error-budget sources that build on each other: a source run from its own
scenario file, ``extends`` (an earlier source's overrides, then its own),
``baseline`` (the deviation from another source's run) and ``breakdown_of``
(left out of the linear sum). What the SC1/SC2 sensor rows rely on."""
import json

import pytest

from proxops.master import campaign, campaign_report
from proxops.master import scenario as scenario_mod
from proxops.master.errors import ScenarioError

SOURCES = """
[[metrics]]
name = "y_final"
signal = "decay.y"
reduce = "final"

[[analysis.error_budget.sources]]
name = "other x0"
set = ["decay.x0=2.0"]

[[analysis.error_budget.sources]]
name = "other x0, faster decay"
extends = "other x0"
set = ["decay.k=2.0"]
baseline = "other x0"
breakdown_of = "other x0"

[[analysis.error_budget.sources]]
name = "twin file"
scenario = "twin.toml"
"""


@pytest.fixture
def budget_scenario(demo_fmus, scenario_file, tmp_path):
    instances = {"decay": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1}}
    twin = scenario_file(instances, stop_time=2.0, name="twin")
    # the twin file is the benchmark with a larger start value: its row must show it
    twin.write_text(twin.read_text() + "parameters = { x0 = 3.0 }\n" + SOURCES.split("[[analysis")[0])
    path = scenario_file(instances, stop_time=2.0, name="budget")
    path.write_text(path.read_text() + SOURCES)
    return path


def test_sources_extend_and_subtract_their_baseline(tmp_path, budget_scenario):
    out = tmp_path / "eb"
    assert campaign_report.error_budget(budget_scenario, campaign_report.CampaignOptions(
        out=out, workers=1, timeout_s=120.0)) == 0
    table = json.loads((out / "error_budget.json").read_text())
    y = {label: json.loads((out / "runs" / campaign._slug(label) / "result.json").read_text())
         ["metrics"]["y_final"] for label in ("benchmark", "other x0", "other x0, faster decay",
                                              "twin file")}
    rows = table["sources"]
    assert rows["other x0"]["metrics"]["y_final"]["deviation"] == pytest.approx(
        y["other x0"] - y["benchmark"])
    both = rows["other x0, faster decay"]
    assert both["baseline"] == "other x0"
    # extends: x0 = 2 and k = 2 together, not k alone
    overrides = json.loads((out / "runs/other_x0__faster_decay/overrides.json").read_text())
    assert overrides["sets"] == ["decay.x0=2.0", "decay.k=2.0"]
    assert both["metrics"]["y_final"]["deviation"] == pytest.approx(
        y["other x0, faster decay"] - y["other x0"])
    assert y["twin file"] != pytest.approx(y["benchmark"])
    assert rows["twin file"]["metrics"]["y_final"]["deviation"] == pytest.approx(
        y["twin file"] - y["benchmark"])
    # the breakdown row is inside "other x0": the sum leaves it out
    assert table["linear_sum"]["y_final"] == pytest.approx(
        abs(y["other x0"] - y["benchmark"]) + abs(y["twin file"] - y["benchmark"]))


@pytest.mark.parametrize("source, message", [
    ('extends = "later"', "extends 'later' is not the benchmark or an earlier source"),
    ('baseline = "nobody"', "baseline 'nobody' is not the benchmark or an earlier source"),
    ('scenario = "missing.toml"', "scenario 'missing.toml' not found"),
    ('breakdown_of = "nobody"', "breakdown_of 'nobody' names no source"),
])
def test_a_bad_source_reference_is_one_line_naming_the_source(tmp_path, demo_fmus, scenario_file,
                                                              source, message):
    path = scenario_file({"decay": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1}}, name="bad")
    path.write_text(path.read_text() + f'[[analysis.error_budget.sources]]\nname = "s"\n{source}\n'
                    '[[analysis.error_budget.sources]]\nname = "later"\nset = ["decay.k=2.0"]\n')
    with pytest.raises(ScenarioError) as err:
        campaign.error_budget_runs(scenario_mod.load(path), tmp_path / "eb")
    assert "source 's'" in str(err.value) and message in str(err.value)
