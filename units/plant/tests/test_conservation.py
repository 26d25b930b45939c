"""Free space (gravity and disturbances off), arm driven by joint torques only:
total linear and angular momentum are conserved and the energy change equals the
work of the joint torques (slosh and panel modes active, undamped)."""
import numpy as np
import pytest

from proxops.units.plant.tests.scenario_plant import scenario_plant

FREE_SPACE = dict(gravity=False, gravity_gradient=False, zeta_slosh=[0.0, 0.0], zeta_flex=0.0,
                  v_C_O0=[0.01, -0.004, 0.002], w_CO_C0=[0.002, -0.001, 0.003],
                  v_T_O0=[-0.003, 0.001, 0.0])


def _joint_torques(plant, t, q_start):
    """Joint PD tracking sinusoids of 0.5 rad about the start (a real arm motion),
    gains scaled by each joint's own inertia (diagonal of the mass matrix) for a
    1 rad/s bandwidth, so no joint spins up unrealistically."""
    nq, nv, _ = plant.dims()
    x = plant.state()
    H = np.diag(plant.crba(x[:nq]))
    k = np.arange(7)
    q_ref = q_start + 0.5 * np.sin(0.1 * (k + 1) * t + k)
    qd_ref = 0.05 * (k + 1) * np.cos(0.1 * (k + 1) * t + k)
    inertia = H[6:13]
    return inertia * ((q_ref - plant.get("q")) + 2.0 * (qd_ref - plant.get("qd")))


def test_momentum_and_energy_over_100_s_of_arm_motion(lib):
    plant = scenario_plant(lib, **FREE_SPACE)
    plant.initialize()
    p0, L0, E0 = plant.get("p_tot_I"), plant.get("L_tot_I"), plant.get("E_tot")
    q_start = plant.get("q")
    dt, t = 0.01, 0.0
    for _ in range(10000):
        plant.set("tau_q", _joint_torques(plant, t, q_start))
        plant.step(dt)
        t += dt
    p1, L1, E1, W = plant.get("p_tot_I"), plant.get("L_tot_I"), plant.get("E_tot"), plant.get("W_joint")
    assert np.max(np.abs(plant.get("q") - q_start)) > 0.3  # the arm really moved
    assert np.linalg.norm(p1 - p0) <= 1e-9 * np.linalg.norm(p0)
    assert np.linalg.norm(L1 - L0) <= 1e-9 * np.linalg.norm(L0)
    assert abs(W) > 0.05 * E0 or abs(W) > 1e-3  # the torques did work
    assert abs((E1 - E0) - W) <= 1e-6 * max(abs(W), E0)
    # the diagnostics in O axes are the same vectors rotated
    assert np.linalg.norm(plant.get("p_tot_O")) == pytest.approx(np.linalg.norm(p1), rel=1e-12)


def test_damping_dissipates(lib):
    """Control: with slosh damping on, energy decays below the work done."""
    plant = scenario_plant(lib, **{**FREE_SPACE, "zeta_slosh": [0.3, 0.3]})
    plant.initialize()
    E0, q_start = plant.get("E_tot"), plant.get("q")
    t = 0.0
    for _ in range(2000):
        plant.set("tau_q", _joint_torques(plant, t, q_start))
        plant.step(0.01)
        t += 0.01
    assert plant.get("E_tot") - E0 < plant.get("W_joint") - 1e-6


def test_base_inputs_change_momentum_as_applied(lib):
    """A constant body-fixed force F_C for 1 s on a non-rotating chaser adds F*t."""
    plant = scenario_plant(lib, gravity=False, gravity_gradient=False, w_TO_T0=[0.0, 0.0, 0.0],
                       slosh_enabled=False)
    plant.initialize()
    p0 = plant.get("p_tot_I")
    plant.set("F_C", [2.0, 0.0, 0.0])
    for _ in range(100):
        plant.step(0.01)
    dp = plant.get("p_tot_I") - p0
    # the bus hardly rotates (the force is through its CoM; only arm coupling), so dp ~ 2 N.s along x_C = x_I
    q_I_C = plant.get("q_I_C")
    from proxops.units.common import quaternion as quat
    assert np.linalg.norm(dp - quat.rotate(q_I_C, [2.0, 0, 0])) < 1e-3
