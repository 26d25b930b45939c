import numpy as np
import pytest

from proxops.units.common.tests.fmu_helpers import fmu_fixtures
from proxops.units.common.tests.twin_checks import check_fmu_fits_slot

G0 = 9.80665


fmu, unit = fmu_fixtures("thrusters_ideal")


def test_fits_the_thrusters_slot(fmu):
    check_fmu_fits_slot(fmu, "thrusters", omitted=("thruster_on",))


def test_wrench_is_delivered_exactly_and_propellant_follows_isp(unit):
    rng = np.random.default_rng(6)
    isp, arm, dt = 290.0, 1.1, 0.01
    unit.set("Isp_s", isp)
    unit.set("torque_arm_m", arm)
    F0, tau0 = rng.normal(size=3), rng.normal(size=3)
    unit.initialise(F_cmd_C=F0.tolist(), tau_cmd_C=tau0.tolist())
    assert unit.get("F_C", 3) == F0.tolist() and unit.get("tau_C", 3) == tau0.tolist()
    assert unit.get("m_prop_used") == [0.0] and unit.get("saturated") == [False]
    expected_kg, t = 0.0, 0.0
    for _ in range(20):
        F, tau = rng.normal(size=3) * 5.0, rng.normal(size=3)
        unit.set("F_cmd_C", F.tolist())
        unit.set("tau_cmd_C", tau.tolist())
        unit.step(t, dt)
        t += dt
        expected_kg += (np.linalg.norm(F) + np.linalg.norm(tau) / arm) / (isp * G0) * dt
        assert unit.get("F_C", 3) == F.tolist() and unit.get("tau_C", 3) == tau.tolist()
    assert unit.get("m_prop_used")[0] == pytest.approx(expected_kg, rel=1e-12)
    assert expected_kg > 0


def test_zero_command_uses_no_propellant(unit):
    unit.initialise()
    for k in range(10):
        unit.step(k * 0.01, 0.01)
    assert unit.get("m_prop_used") == [0.0] and unit.get("F_C", 3) == [0.0, 0.0, 0.0]


def test_nonpositive_isp_is_refused_by_name(unit):
    unit.set("Isp_s", 0.0)
    unit.initialise()
    assert any(s == 3 and "Isp_s" in m for s, m in unit.messages)
