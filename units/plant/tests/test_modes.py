"""`proxops bench plant-modes` (units/plant/modes.py) on the nominal scenarios'
plants: the surveys run with the harmonic drives the scenarios declare (they
stopped at initialisation when the drives came in: a 2 ms sub-step is too coarse
for the 220 Hz wrist gear), and a plant that refuses its parameters ends the
command with one line naming the scenario and the variable."""
import copy

import pytest

from proxops.units.common.tests.scenario_data import SC1, SC2, _composed, instance_parameters
from proxops.units.plant import modes


@pytest.mark.parametrize("scenario", [SC1, SC2])
def test_surveys_take_the_scenarios_drives_at_their_sub_step(lib, scenario):
    params = instance_parameters(scenario, "plant")
    assert params["drive_model"] == 1                     # the nominal runs' harmonic drives
    h_scenario = params.get("h_int", 1e-3)
    assert modes._survey_plant(lib, params, 0.01).get("h_int") == pytest.approx(h_scenario)
    # ideal joints carry no gear mode: the survey keeps its coarse step
    assert modes._survey_plant(lib, {**params, "drive_model": 0}, 0.01).get("h_int") == 0.01


def test_panel_survey_runs_on_the_nominal_plant(lib):
    """The symmetric panel mode of the free SC2 target, above its cantilevered f_flex
    (the bus recoils), from the nominal plant as composed."""
    params = instance_parameters(SC2, "plant")
    out = modes.panel_modes(lib, params, duration=6.0)
    assert params["f_flex"] < out["symmetric"] < 1.2 * params["f_flex"]
    assert out["antisymmetric"] > out["symmetric"]


def test_a_refused_parameter_is_one_line(lib, capsys):
    composed = copy.deepcopy(_composed(SC2))
    composed["instance"]["plant"]["parameters"]["k_gear"] = [4 * 4700.0] * 7
    assert modes.main(["--scenario", "sc2-leo"], compose=lambda name: composed) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: sc2-leo: plant: parameter k_gear[7] = 18800 N.m/rad") and "\n" not in err
