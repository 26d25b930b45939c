"""Thrust torque from a chaser CoM offset: the thrusters report their wrench
about the nominal CoM (r_Cnom_C, thrusters.r_com_C); the plant applies F_C there,
so about the true CoM (r_Ccom_C) the torque includes (r_nom - r_true) x F.

The issue's case: 1 N along x_C, true CoM 0.1 m off along y_C, nominal CoM at C.
Free space (gravity off), slosh off, rigid panels: nothing else acts."""
import numpy as np
import pytest

from proxops.units.common import quaternion as quat
from proxops.units.plant.tests.scenario_plant import inertia_matrix, scenario_plant

FREE = dict(gravity=False, gravity_gradient=False, slosh_enabled=False, flex_enabled=False,
            w_TO_T0=[0.0, 0.0, 0.0])
F_C = np.array([1.0, 0.0, 0.0])
R_TRUE = np.array([0.0, 0.1, 0.0])


def test_rigid_bus_spins_up_with_the_offset_torque(lib):
    """With a (nearly) massless arm the chaser is one rigid body: Euler's
    equation from rest gives dw = I^-1 tau t, tau = (r_nom - r_true) x F about
    the true CoM (I_C_C is about the bus CoM)."""
    plant = scenario_plant(lib, **FREE, r_Ccom_C=R_TRUE, m_link=[1e-4] * 7, h_int=1e-3)
    plant.initialize()
    plant.set("F_C", F_C)
    plant.step(1.0)
    tau = np.cross(np.zeros(3) - R_TRUE, F_C)   # [0, 0, +0.1] N m
    expected = np.linalg.solve(inertia_matrix(plant.get("I_C_C")), tau) * 1.0
    dw = plant.get("w_CI_C")
    assert expected[2] == pytest.approx(0.1 / 140.0)
    np.testing.assert_allclose(dw, expected, rtol=0, atol=2e-3 * abs(expected[2]))


def test_the_sc2_chaser_with_its_arm(lib):
    """The SC2 chaser with its free arm: the issue's Delta w_z (about +5e-4
    rad/s after 1 s; -1e-5 with the force at the true CoM), and the angular
    momentum balance dL/dt = r_F x F about the O origin, with r_F the nominal
    CoM (here C) along the run, which would be off by 0.1 N m s with the force
    applied at the true CoM."""
    plant = scenario_plant(lib, **FREE, r_Ccom_C=R_TRUE, h_int=1e-3)
    plant.initialize()
    L0 = plant.get("L_tot_O")
    plant.set("F_C", F_C)
    moment, dt = [], 0.01
    for k in range(101):
        if k:
            plant.step(dt)
        F_O = quat.rotate(plant.get("q_O_C"), F_C)
        moment.append(np.cross(plant.get("r_C_O"), F_O))
    moment = np.array(moment)
    impulse = dt * (moment[1:-1].sum(axis=0) + 0.5 * (moment[0] + moment[-1]))  # trapezoid
    dL = plant.get("L_tot_O") - L0
    np.testing.assert_allclose(dL, impulse, rtol=0, atol=1e-6)
    dw_z = plant.get("w_CI_C")[2]
    assert 4e-4 < dw_z < 8e-4, dw_z
    # the same torque given as tau_C with the CoM at the nominal point spins it identically
    same = scenario_plant(lib, **FREE, r_Ccom_C=R_TRUE, r_Cnom_C=R_TRUE, h_int=1e-3)
    same.initialize()
    same.set("F_C", F_C)
    same.set("tau_C", np.cross(-R_TRUE, F_C))
    same.step(1.0)
    np.testing.assert_allclose(same.get("w_CI_C"), plant.get("w_CI_C"), rtol=0, atol=1e-12)


def test_torque_cancelled_by_the_matching_tau_c(lib):
    """A thruster set that knows the true CoM commands tau_C = -(r_nom - r_true) x F:
    no rotation from the offset, whatever the arm does."""
    plant = scenario_plant(lib, **FREE, r_Ccom_C=R_TRUE, m_link=[1e-4] * 7, h_int=1e-3)
    plant.initialize()
    plant.set("F_C", F_C)
    plant.set("tau_C", -np.cross(-R_TRUE, F_C))
    plant.step(1.0)
    assert np.max(np.abs(plant.get("w_CI_C"))) < 1e-9


def test_target_com_and_bus_centre_outputs(lib):
    """The issue's case: r_Tcom_T = [0.1, 0.05, -0.08] m and a 0.2 rad/s tumble,
    free space. T (r_T_O, the bus centre the grapple and markers hang on) swings
    round the CoM; the CoM (r_Tcom_O) stays where it started, at
    T + R_O_T c_T with c_T = m_bus r_Tcom_T / m_T (the rigid panels sit
    symmetrically about T)."""
    c_bus = np.array([0.1, 0.05, -0.08])
    plant = scenario_plant(lib, gravity=False, gravity_gradient=False, flex_enabled=False,
                       r_Tcom_T=c_bus, w_TO_T0=[0.0, 0.2, 0.0], h_int=2e-3)
    plant.initialize()
    m_T, m_panel = plant.get("m_T"), plant.get("m_panel")
    c_T = (m_T - 2 * m_panel) / m_T * c_bus
    com0 = plant.get("r_Tcom_O")
    np.testing.assert_allclose(com0, plant.get("r_T_O") + quat.rotate(plant.get("q_O_T"), c_T), atol=1e-14)
    np.testing.assert_allclose(plant.get("v_Tcom_O"), 0.0, atol=1e-15)  # v_T_O0 = 0 is the CoM's
    T0 = plant.get("r_T_O")
    for _ in range(10):
        plant.step(1.0)
    np.testing.assert_allclose(plant.get("r_Tcom_O"), com0, atol=1e-12)
    np.testing.assert_allclose(plant.get("v_Tcom_O"), 0.0, atol=1e-13)
    moved = np.linalg.norm(plant.get("r_T_O") - T0)
    assert moved > 0.1  # T goes round the CoM (0.19 m in 10 s here)
    np.testing.assert_allclose(plant.get("r_Tcom_O"),
                               plant.get("r_T_O") + quat.rotate(plant.get("q_O_T"), c_T), atol=1e-12)
