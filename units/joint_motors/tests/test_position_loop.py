"""The drive's position loop (model.py, README.md "Position loop"): one joint of
rotor + link inertia with Coulomb friction, driven at the 10 ms exchange.

The feed-forward alone (an outer PD command, as the control law's joint rows give)
leaves the friction's steady error F / k; the loop's integral removes it. Without
friction the loop's linear response follows the discrete closed loop computed by
scipy (ZOH double integrator under the sampled PID)."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import cont2discrete

from proxops.units.joint_motors.model import JointMotorDrives
from proxops.units.joint_motors.tests.maxon import motor

DT_S = 0.01                  # the exchange step: the loop's sample period
INERTIA_KGM2 = 0.4           # a wrist joint: 0.214 reflected rotor + link
GAINS = dict(kp_pos_Nm_rad=100.0, kd_pos_Nm_s_rad=15.0, ki_pos_Nm_rad_s=100.0)
OUTER_KP_NM_RAD = 2.0 * INERTIA_KGM2      # the control law's 2 1/s2 joint gain
OUTER_KD_NMS_RAD = 2.2 * INERTIA_KGM2
STEP_RAD = 0.01


def joint_response(position_loop: bool, coulomb_Nm: float, duration_s: float = 6.0):
    """Joint angle at each exchange after a STEP_RAD reference step."""
    drives = JointMotorDrives(motor(position_loop=position_loop, **GAINS))
    state = np.zeros(2)                     # angle, rate (rigid joint: motor = link)
    q_ref = np.full(7, STEP_RAD)
    angles = []
    for k in range(round(duration_s / DT_S)):
        q, qd = state
        tau_ff = OUTER_KP_NM_RAD * (STEP_RAD - q) - OUTER_KD_NMS_RAD * qd
        tau = drives.step(k * DT_S, DT_S, np.full(7, tau_ff), np.full(7, qd), np.full(7, q), q_ref,
                          np.zeros(7))["tau_q"][0]

        def rhs(_t, x):   # Coulomb friction, regularised like the plant's (1e-3 rad/s)
            return [x[1], (tau - coulomb_Nm * np.tanh(x[1] / 1e-3)) / INERTIA_KGM2]
        state = solve_ivp(rhs, (0.0, DT_S), state, method="LSODA", rtol=1e-9, atol=1e-12).y[:, -1]
        angles.append(state[0])
    return np.array(angles)


def discrete_reference(duration_s: float = 6.0):
    """The same loop with an ideal torque source, exactly: ZOH double integrator,
    torque from the sampled state (PID of the drive + the outer PD)."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0 / INERTIA_KGM2]])
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), DT_S, method="zoh")
    kp = GAINS["kp_pos_Nm_rad"] + OUTER_KP_NM_RAD
    kd = GAINS["kd_pos_Nm_s_rad"] + OUTER_KD_NMS_RAD
    x, integral, out = np.zeros(2), 0.0, []
    for _ in range(round(duration_s / DT_S)):
        error = STEP_RAD - x[0]
        integral += error * DT_S
        tau = kp * error - kd * x[1] + GAINS["ki_pos_Nm_rad_s"] * integral
        x = Ad @ x + Bd[:, 0] * tau
        out.append(x[0])
    return np.array(out)


def test_feed_forward_alone_stalls_at_the_friction_band():
    coulomb = 0.1
    q = joint_response(position_loop=False, coulomb_Nm=coulomb)
    stall = STEP_RAD - q[-1]
    # the outer PD's stiffness holds it against friction: error ~ F / kp_outer = 0.125 rad
    # > the step itself: the joint does not move at all
    assert stall == pytest.approx(STEP_RAD, rel=0.05)


def test_position_loop_removes_the_steady_error_friction_leaves():
    q = joint_response(position_loop=True, coulomb_Nm=0.1, duration_s=12.0)
    # the integral builds up the 0.1 N m while the joint sticks, then it slips: after
    # a few such cycles (~1 s integral time kp/ki) the error is 0.1 % of the step
    last_2_s = q[-round(2.0 / DT_S):]
    assert np.max(np.abs(STEP_RAD - last_2_s)) < 1e-3 * STEP_RAD * 5


def test_linear_part_follows_the_discrete_closed_loop():
    q = joint_response(position_loop=True, coulomb_Nm=0.0)
    ref = discrete_reference()
    # the current loop's ~3 ms rise is the only difference to the ideal torque source
    # (measured: 0.5 % of the step at most, in the first steps)
    assert np.max(np.abs(q - ref)) < 0.01 * STEP_RAD
    assert q[-1] == pytest.approx(STEP_RAD, rel=1e-3)


def test_loop_is_off_without_a_reference():
    drives = JointMotorDrives(motor(position_loop=True, **GAINS))
    tau = drives.step(0.0, DT_S, np.zeros(7), np.zeros(7), np.zeros(7), np.full(7, 1.0), np.zeros(7),
                      ref_valid=False)["tau_q"]
    np.testing.assert_array_equal(tau, 0.0)
    np.testing.assert_array_equal(drives.position_integral_rad_s, 0.0)
