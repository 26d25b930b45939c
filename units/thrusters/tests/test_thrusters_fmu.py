"""The thrusters FMU: validates, fits its slot, delivers the commanded impulse."""
import numpy as np
import pytest

from proxops.units.common.tests.fmu_helpers import Driven, fmu_fixtures
from proxops.units.common.tests.scenario_data import instance_values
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

