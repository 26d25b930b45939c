"""The error budget's source runs (`proxops eb sc1-geo-ideal` / `sc2-leo-ideal`) as
the campaign builds them, without simulating: a source that swaps a unit back in
runs it on the data the scenario gives that unit, never on the unit's start
values. The benchmark files remove the real actuators' parameters; a source
that swaps them back must set them back."""
import pytest

from proxops.master import campaign
from proxops.master import scenario as scenario_mod

from .helpers import SCENARIOS

PAIRS = [("sc1_geo.toml", "sc1_geo_ideal.toml"), ("sc2_leo.toml", "sc2_leo_ideal.toml")]
# not the unit's behaviour: whether the vision cameras write their frames
_NOT_PHYSICS = {"save_frames"}


def _source_runs(ideal):
    """(source name, the scenario that source runs, with its overrides applied)."""
    bench = scenario_mod.load(SCENARIOS / ideal)
    for spec in campaign.error_budget_runs(bench, SCENARIOS / "unused"):
        o = spec.overrides
        yield spec.label, scenario_mod.load(o.get("scenario", SCENARIOS / ideal),
                                            {"sets": o["sets"], "replaces": o["replaces"]})


@pytest.mark.parametrize("nominal,ideal", PAIRS)
def test_a_swapped_in_unit_runs_on_the_data_of_the_file_it_comes_from(nominal, ideal):
    """In every source run, an instance (the plant aside: the sources move its
    parameters on purpose) that runs the nominal file's unit has every parameter
    the nominal file gives it, and one that runs the benchmark's unit has the
    benchmark's: SC2's thrusters and wheels sources had none of their data."""
    ref = {"nominal": scenario_mod.load(SCENARIOS / nominal).instances,
           "benchmark": scenario_mod.load(SCENARIOS / ideal).instances}
    wrong = []
    runs = list(_source_runs(ideal))
    assert len(runs) > 10   # the benchmark and the Table 10/11 sources
    for label, sc in runs:
        for inst, spec in sc.instances.items():
            if inst == "plant":
                continue
            for origin, instances in ref.items():
                if inst in instances and instances[inst].unit == spec.unit:
                    want = {k: v for k, v in instances[inst].parameters.items() if k not in _NOT_PHYSICS}
                    wrong += [f"{label}: {inst}.{k} = {spec.parameters.get(k, 'the start value')}, "
                              f"the {origin} file has {v}" for k, v in want.items()
                              if spec.parameters.get(k) != v]
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize("nominal,ideal", PAIRS)
def test_the_bldc_source_runs_the_drives_of_the_nominal_run(nominal, ideal):
    """The "BLDC joint motors" source: the real motors with the nominal position loop
    and gear ratio, the plant's harmonic drives with the nominal friction; the plant
    otherwise the benchmark's (no sloshing, no environment)."""
    nom = scenario_mod.load(SCENARIOS / nominal).instances
    bench = scenario_mod.load(SCENARIOS / ideal).instances
    bldc = dict(_source_runs(ideal))["BLDC joint motors"].instances
    assert bldc["motors"].unit == nom["motors"].unit == "joint_motors"
    assert bldc["motors"].parameters == nom["motors"].parameters
    assert nom["motors"].parameters["position_loop"] is True
    plant, nom_plant = bldc["plant"].parameters, nom["plant"].parameters
    assert bench["plant"].parameters["drive_model"] == 0
    assert plant["drive_model"] == nom_plant["drive_model"] == 1
    switches = ("slosh_enabled", "gravity_gradient", "j2", "third_body", "srp", "drag")
    for key in switches:
        assert plant[key] == bench["plant"].parameters[key] is False, key
    # every other plant value the nominal's: the drive data (gear, rotor, friction) included
    assert {k: v for k, v in plant.items() if k not in switches} == \
        {k: v for k, v in nom_plant.items() if k not in switches}
    assert {"tau_coulomb", "b_visc"} <= set(nom_plant)
