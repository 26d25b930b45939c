"""Arm model: plain forward kinematics agrees with pinocchio; the scenarios'
[system] data are consistent (start short of G, derived inertias and masses)."""
import numpy as np
import pinocchio as pin
import pytest

from proxops.units.common import arm_model as am
from proxops.units.common import quaternion as quat
from proxops.units.common.tests.scenario_data import loop_case, system

NAMES = ("sc1", "sc2")


@pytest.mark.parametrize("name", NAMES)
def test_fk_matches_pinocchio(name):
    scenario = loop_case(name)
    rng = np.random.default_rng(7)
    model = am.build_model(scenario.chaser)
    data = model.createData()
    ee = model.getFrameId("E")
    for _ in range(50):
        q_O_C = quat.normalize(rng.normal(size=4))
        r_C_O = rng.normal(size=3)
        q = rng.uniform(-np.pi, np.pi, size=7)
        pin.framesForwardKinematics(model, data, am.pin_configuration(r_C_O, q_O_C, q))
        r_E_O, q_O_E = am.end_effector_O(scenario.chaser.arm, r_C_O, q_O_C, q)
        np.testing.assert_allclose(data.oMf[ee].translation, r_E_O, atol=1e-12)
        assert quat.angle_between(quat.from_dcm(data.oMf[ee].rotation), q_O_E) < 1e-7


def test_stretched_arm_reaches_along_x_C():
    arm = loop_case("sc2").chaser.arm
    r_E_C, q_C_E = am.end_effector_C(arm, np.zeros(7))
    np.testing.assert_allclose(r_E_C, arm.r_A0_C + [arm.reach_m, 0, 0], atol=1e-12)
    assert arm.reach_m == pytest.approx(2.16)  # li + l1 + l2 + lf + lo of Table 4
    assert quat.angle_between(q_C_E, arm.q_C_A0) < 1e-9


def test_masses_and_stacked_model():
    s = loop_case("sc2")
    free = am.build_model(s.chaser)
    assert pin.computeTotalMass(free) == pytest.approx(372.0 + sum(s.chaser.arm.link_masses_kg))
    r_T_E, q_E_T = am.grasp_pose_in_E(s.target)
    stacked = am.build_model(s.chaser, s.target, r_T_E, q_E_T)
    assert pin.computeTotalMass(stacked) == pytest.approx(pin.computeTotalMass(free) + 150.0)
    data = stacked.createData()
    x = am.pin_configuration(s.r_C_O0, s.q_O_C0, s.q0_rad)
    pin.framesForwardKinematics(stacked, data, x)
    E, G = data.oMf[stacked.getFrameId("E")], data.oMf[stacked.getFrameId("G")]
    np.testing.assert_allclose(G.translation, E.translation, atol=1e-12)
    np.testing.assert_allclose(G.rotation, E.rotation, atol=1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_initial_configuration_short_of_grasp_point(name):
    scenario = loop_case(name)
    r_E_O, q_O_E = am.end_effector_O(scenario.chaser.arm, scenario.r_C_O0, scenario.q_O_C0,
                                     scenario.q0_rad)
    r_G_O, q_O_G = am.grasp_point_O(scenario.target, scenario.r_T_O0, scenario.q_O_T0)
    expected = {"sc1": 0.54, "sc2": 0.3}[name]  # paper §2.3, §2.4
    assert np.linalg.norm(r_G_O - r_E_O) == pytest.approx(expected, abs=1e-3)
    assert quat.angle_between(q_O_E, q_O_G) < 1e-3


def _box(mass_kg, dims_m):
    a, b, c = dims_m
    return mass_kg / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


@pytest.mark.parametrize("name", NAMES)
def test_derived_values_follow_from_the_data_they_are_derived_from(name):
    """References carry no arithmetic, so [system] writes some values out: the
    target's bus inertia (a homogeneous box), its inertia with the panels at
    rest (each panel's box and its parallel-axis term), the chaser mass with
    the arm, and the orbit radius."""
    s = system(name)
    t, c = s["target"], s["chaser"]
    bus = _box(t["m_kg"] - 2 * t["m_panel_kg"], t["bus_dim_m"])
    np.testing.assert_allclose(am.inertia_matrix(t["I_Tbus_T"]), bus, rtol=1e-12)
    total = bus.copy()
    y = 0.5 * t["bus_dim_m"][1] + t["l_beam_m"] + 0.5 * t["panel_dim_m"][1]
    for side in (+1.0, -1.0):
        r = np.array([0.0, side * y, 0.0])
        total += _box(t["m_panel_kg"], t["panel_dim_m"]) + t["m_panel_kg"] * (r @ r * np.eye(3) - np.outer(r, r))
    np.testing.assert_allclose(np.reshape(t["I_T"], (3, 3)), total, rtol=1e-12)
    assert c["m_with_arm_kg"] == pytest.approx(c["m_kg"] + sum(s["arm"]["m_link_kg"]), rel=1e-15)
    assert s["orbit"]["radius_m"] == pytest.approx(6378137.0 + s["orbit"]["alt_m"], rel=1e-15)
