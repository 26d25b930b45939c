"""Joint drive model: PID current loop, winding dynamics, back-EMF, saturation."""
import numpy as np
import pytest

from proxops.units.joint_motors.model import JointMotorDrives, MotorParams
from proxops.units.joint_motors.tests.maxon import motor

ZERO = np.zeros(7)


def step_response(command_Nm: float, duration_s: float, dt_s: float, qd=ZERO, params=None):
    drives = JointMotorDrives(params or motor())
    cmd = np.full(7, command_Nm)
    n = round(duration_s / dt_s)
    return np.array([drives.step(k * dt_s, dt_s, cmd, qd)["tau_q"] for k in range(n)])


def test_step_response_lags_and_overshoots_then_settles():
    dt = 1e-4
    tau = step_response(5.0, 0.05, dt)[:, 0]
    t = (np.arange(tau.size) + 1) * dt
    overshoot = tau.max() / 5.0 - 1.0
    rise_s = t[np.argmax(tau >= 4.5)]
    assert 0.05 <= overshoot <= 0.30          # the PID overshoot of §6.1.1
    assert 1.0e-3 <= rise_s <= 8.0e-3          # and its delay
    np.testing.assert_allclose(tau[t > 0.03], 5.0, rtol=0.02)  # settled, no steady error


def test_lag_is_visible_at_the_communication_rate():
    tau = step_response(5.0, 0.1, 0.01)[:, 0]
    assert tau[0] < 0.9 * 5.0       # first 10 ms step: the loop has not caught up (~83 %)
    assert tau[1] > 5.0             # second step: the tail of the overshoot, averaged
    assert tau[-1] == pytest.approx(5.0, rel=1e-3)


@pytest.mark.parametrize("command", [10.0, -10.0, 25.0, -40.0])
def test_torque_never_exceeds_the_joint_limit(command):
    tau = step_response(command, 0.05, 1e-4)
    assert np.abs(tau).max() <= 10.0
    assert np.abs(tau[-1]).max() == pytest.approx(10.0, rel=1e-3)


def test_back_emf_limits_torque_at_speed():
    p = motor()
    rate = 27.0 / (p.back_emf_V_s_rad * p.gear_ratio)  # emf = ke N qd = 27 V of the 28 V bus
    qd = np.full(7, rate)
    tau = step_response(8.0, 0.1, 0.001, qd=qd)[:, 0]
    available = (p.bus_voltage_V - p.back_emf_V_s_rad * p.gear_ratio * rate) / p.resistance_ohm
    assert tau[-1] == pytest.approx(available * p.gear_ratio * p.torque_constant_Nm_A, rel=0.01)
    assert tau[-1] < 8.0
    # braking against the motion has the whole bus plus the emf: it reaches the command
    assert step_response(-8.0, 0.1, 0.001, qd=qd)[-1, 0] == pytest.approx(-8.0, rel=1e-3)


def test_zero_command_gives_zero_torque_even_while_moving():
    tau = step_response(0.0, 0.1, 0.01, qd=np.linspace(-1, 1, 7))
    np.testing.assert_allclose(tau[-1], 0.0, atol=1e-3)


def test_outputs_do_not_depend_on_the_communication_step():
    coarse = step_response(3.0, 0.06, 0.01)
    fine = step_response(3.0, 0.06, 0.002)
    # average of the fine steps over each coarse step is the coarse output
    np.testing.assert_allclose(fine.reshape(6, 5, 7).mean(axis=1), coarse, rtol=1e-9, atol=1e-12)


def test_bad_inputs_and_parameters_are_named():
    with pytest.raises(ValueError, match="qd"):
        JointMotorDrives(motor()).step(0.0, 0.01, ZERO, np.zeros(6))
    with pytest.raises(ValueError, match="inductance_H"):
        JointMotorDrives(motor(inductance_H=0.0))


def _light_joint_loop(params: MotorParams, inertia_kg_m2=0.01, dt_s=0.01, n_steps=100):
    """A free joint of small inertia driven by the drives in a co-simulation loop:
    the drive sees the joint rate held over each communication step. Command: a slow
    0.05 N m sine. Returns (qd of the loop, qd of an ideal torque source)."""
    drives = JointMotorDrives(params)
    qd = np.full(7, 0.05)
    qd_ideal = qd.copy()
    for k in range(n_steps):
        cmd = np.full(7, 0.05 * np.sin(2.0 * np.pi * k * dt_s))
        tau = drives.step(k * dt_s, dt_s, cmd, qd)["tau_q"]
        qd = qd + tau / inertia_kg_m2 * dt_s
        qd_ideal = qd_ideal + cmd / inertia_kg_m2 * dt_s
    return qd, qd_ideal


def test_back_emf_feedforward_keeps_a_light_joint_loop_stable():
    # SC2's wrist link: without the feedforward the PID's back-EMF rejection acts as
    # a delayed damper of ~20 N m/(rad/s) and the loop diverges (seen in the scenario)
    qd, _ = _light_joint_loop(motor(emf_feedforward=False))
    assert np.all(np.abs(qd) > 1.0)
    qd, qd_ideal = _light_joint_loop(motor())
    np.testing.assert_allclose(qd, qd_ideal, atol=0.02)  # the joint follows the torque


def test_feedforward_leaves_the_torque_independent_of_the_rate_below_the_voltage_limit():
    slow = step_response(3.0, 0.05, 0.01)
    moving = step_response(3.0, 0.05, 0.01, qd=np.full(7, 2.0))
    np.testing.assert_allclose(moving, slow, rtol=1e-9, atol=1e-12)


def _closed_loop_current(p: MotorParams, i_ref_A: float, n_ticks: int):
    """The closed form of the sampled RL + PI loop (scipy, not the model's
    stepping): the winding 1/(L s + R) held over one loop period T (ZOH, exact:
    scipy cont2discrete), one period of computation delay z^-1, the PI
    kp + ki T z/(z - 1) (the integral includes the current sample). Returns the
    current at the ticks 1..n after a reference step at tick 0, and the
    closed loop's poles."""
    from scipy import signal
    T = 1.0 / p.loop_rate_Hz
    num_g, den_g, _ = signal.cont2discrete(([1.0], [p.inductance_H, p.resistance_ohm]), T, method="zoh")
    G = np.poly1d(np.ravel(num_g)), np.poly1d(den_g)
    C = np.poly1d([p.kp_V_A + p.ki_V_As * T, -p.kp_V_A]), np.poly1d([1.0, -1.0])
    open_num, open_den = C[0] * G[0], C[1] * G[1] * np.poly1d([1.0, 0.0])   # x z^-1: the delay
    closed = signal.dlti(open_num.coeffs, (open_den + open_num).coeffs, dt=T)
    _, (i_A,) = signal.dstep(closed, n=n_ticks + 1)
    return i_ref_A * i_A[1:, 0], np.roots((open_den + open_num).coeffs)


def test_datasheet_current_loop_is_stable_and_follows_the_closed_form():
    """The datasheet winding with its gains (the scenarios' [system.drives]): the
    sampled loop's poles lie inside the unit circle, and the model's current
    at each tick after a 5 N m step (joints at rest: no back-EMF, far from the
    bus voltage) is the closed form's."""
    p = motor()
    i_ref = 5.0 / (p.gear_ratio * p.torque_constant_Nm_A)
    n = 40
    oracle, poles = _closed_loop_current(p, i_ref, n)
    assert np.abs(poles).max() < 0.9                        # stable, with margin, at 1 kHz
    drives = JointMotorDrives(p)
    T = 1.0 / p.loop_rate_Hz
    current = []
    for k in range(n):
        drives.step(k * T, T, np.full(7, 5.0), ZERO)
        current.append(drives.current_A[0])
    np.testing.assert_allclose(current, oracle, rtol=0, atol=1e-12 * i_ref)
    assert 0.05 < oracle.max() / i_ref - 1.0 < 0.2           # the README's ~12 % overshoot
