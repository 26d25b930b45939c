"""The thrusters FMU: validates, fits its slot, delivers the commanded impulse."""
import numpy as np
import pytest

from proxops.units.common.tests.fmu_helpers import Driven, fmu_fixtures
from proxops.units.common.tests.scenario_data import SCENARIOS, instance_values
from proxops.units.common.tests.twin_checks import check_fmu_fits_slot


fmu, unit = fmu_fixtures("thrusters", "sc2", "thrusters")


def test_validates_and_fits_the_thrusters_slot(fmu):
    check_fmu_fits_slot(fmu, "thrusters")


def simulate(unit, F_cmd, tau_cmd, duration_s, dt_s=0.01, **params):
    for name, value in params.items():
        unit.set(name, value)
    unit.initialise(F_cmd_C=list(F_cmd), tau_cmd_C=list(tau_cmd))
    F, on = [], []
    for k in range(round(duration_s / dt_s)):
        unit.step(k * dt_s, dt_s)
        F.append(unit.get("F_C", 3))
        on.append(unit.get("thruster_on", 24))
    return np.array(F), np.array(on), unit.get("m_prop_used")[0]


def test_delivers_the_commanded_impulse_with_pulses(unit):
    F_cmd = [0.4, 0.0, -0.6]
    F, on, m_used = simulate(unit, F_cmd, [0.0, 0.0, 0.0], 8.0, thrust_error_sigma=0.0,
                             misalignment_sigma_rad=0.0)
    np.testing.assert_allclose(F[200:].mean(axis=0), F_cmd, atol=0.03)
    assert on.any() and not on.all()          # pulsed, not continuous
    impulse = np.abs(F).sum() * 0.01          # single-sign axes: no cancellation
    isp_s = instance_values("sc2", "thrusters")["Isp_s"]
    assert m_used == pytest.approx(impulse / (isp_s * 9.80665), rel=1e-6)
    assert unit.messages == [] or all(s == 0 for s, _ in unit.messages)


def test_saturation_flag_through_the_fmu(unit):
    simulate(unit, [50.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.1)
    assert unit.get("saturated") == [True]


def test_seed_changes_the_thrust_errors(fmu):
    runs = []
    for seed in (3, 3, 4):
        d = Driven(fmu)
        try:
            runs.append(simulate(d, [0.3, 0.2, 0.0], [0.05, 0.0, 0.0], 2.0, seed=seed)[0])
        finally:
            d.close()
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.allclose(runs[0], runs[2])


def test_bad_parameter_is_reported_by_name(unit):
    unit.set("pwpf_u_off", 0.5)  # above u_on
    unit.initialise()
    assert any(status == 3 and "u_off" in msg for status, msg in unit.messages)


# the spacecraft's values each thrusters unit takes from the scenario: its start
# values describe no spacecraft (README.md, Parameters)
SYSTEM_VALUES = {"thrusters": {"thrust_N", "Isp_s", "bus_size"}, "thrusters_ideal": {"Isp_s", "torque_arm_m"}}


def _runs_of(path):
    """(label, scenario) of every run a scenario file stands for: itself and, for an
    error budget, each source's run (its replace/set, on its own scenario file)."""
    from proxops.master import campaign, scenario as scenario_mod
    sc = scenario_mod.load(path)
    yield path.stem, sc
    if sc.extra.get("analysis", {}).get("error_budget"):
        for spec in campaign.error_budget_runs(sc, path.parent / "unused"):
            if spec.label == "benchmark":
                continue
            run = scenario_mod.load(spec.overrides.get("scenario") or path)
            scenario_mod.apply_overrides(run, sets=spec.overrides["sets"], replaces=spec.overrides["replaces"])
            yield f"{path.stem}: {spec.label}", run


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.stem)
def test_every_run_gives_its_thrusters_the_spacecraft_values(path):
    checked = 0
    for label, sc in _runs_of(path):
        inst = sc.instances.get("thrusters")
        if inst is None or inst.unit not in SYSTEM_VALUES:
            continue
        missing = SYSTEM_VALUES[inst.unit] - set(inst.parameters)
        assert not missing, f"{label}: {inst.unit} gets no {', '.join(sorted(missing))}"
        checked += 1
    assert checked or path.stem == "demo"
