import numpy as np
import pytest

from proxops.units.common import quaternion as quat
from proxops.units.common.tests.scenario_data import loop_case, system
from proxops.units.guidance.planner import Clik, JointLimits, pose_error_E
from proxops.units.common.nominal import NominalModel
from proxops.units.guidance.trajectory import PoseState

SC2 = loop_case("sc2")   # scenarios/sc2_leo.toml
# the arm's joint ranges, as the scenario gives them ([system.arm])
Q_MIN_RAD = np.array(system("sc2")["arm"]["q_min_rad"], dtype=float)
Q_MAX_RAD = np.array(system("sc2")["arm"]["q_max_rad"], dtype=float)

Z = np.zeros(3)
BASE = (SC2.r_C_O0, SC2.q_O_C0, Z, Z)


def _ee_error(model, q, ref):
    _, r_E, R_O_E = model.arm_jacobian(model.configuration(BASE[0], BASE[1], q))
    return np.linalg.norm(pose_error_E(r_E, R_O_E, ref))


def _start_pose(model):
    return model.end_effector(model.configuration(BASE[0], BASE[1], SC2.q0_rad))


def test_clik_tracks_a_moving_reference_with_decaying_error():
    model = NominalModel(SC2.chaser)
    clik = Clik(model, gain_1_s=2.0, null_gain=0.0, limits=JointLimits(Q_MIN_RAD, Q_MAX_RAD))
    r0, q0 = _start_pose(model)
    v = np.array([0.01, 0.004, -0.003])   # m/s
    w = np.array([0.0, 0.02, 0.01])       # rad/s, in the reference frame
    offset = np.array([0.03, -0.02, 0.01])  # initial error, m

    def ref(t):
        return PoseState(r0 + offset + v * t, v, Z, quat.propagate(q0, w, t), w, Z)

    q, dt, errors = SC2.q0_rad.copy(), 0.05, []
    for k in range(1, 81):
        j = clik.step(q, ref(k * dt), BASE, dt)
        q = j.q_rad
        errors.append(_ee_error(model, q, ref(k * dt)))
    errors = np.array(errors)
    assert errors[0] > 0.02
    # first-order decay with K = 2 /s: e(4 s) ~ e0 exp(-8), feed-forward keeps it there
    assert errors[-1] < 1e-3 * errors[0]
    assert np.all(np.diff(errors[:40]) < 0.0)


def test_null_space_motion_moves_joints_but_not_the_end_effector():
    model = NominalModel(SC2.chaser)
    clik = Clik(model, gain_1_s=2.0, null_gain=50.0, limits=JointLimits(Q_MIN_RAD, Q_MAX_RAD))
    # off the planar start pose, so the joint-limit gradient has a component
    # along the elbow self-motion (in the planar pose it has none)
    q_start = SC2.q0_rad + np.array([0.2, 0.0, 0.6, 0.0, -0.4, 0.0, 0.3])
    r0, q0 = model.end_effector(model.configuration(BASE[0], BASE[1], q_start))
    ref = PoseState(r0, Z, Z, q0, Z, Z)
    q = q_start.copy()
    for _ in range(40):
        j = clik.step(q, ref, BASE, 0.05)
        q = j.q_rad
    assert np.linalg.norm(q - q_start) > 0.05  # the redundancy was used...
    assert _ee_error(model, q, ref) < 1e-4         # ...without disturbing the task
    # and the joint-limit objective decreased
    limits = JointLimits(Q_MIN_RAD, Q_MAX_RAD)
    mid, span = 0.5 * (Q_MIN_RAD + Q_MAX_RAD), Q_MAX_RAD - Q_MIN_RAD
    w = lambda x: np.sum(((x - mid) / span) ** 2)
    assert w(q) < w(q_start)
    assert limits.gradient(q).shape == (7,)


def test_reference_joint_acceleration_matches_the_rate_derivative():
    """q̈_d is analytic; it must agree with differencing q̇_d along the motion."""
    model = NominalModel(SC2.chaser)
    clik = Clik(model, gain_1_s=2.0, null_gain=1.0, limits=JointLimits(Q_MIN_RAD, Q_MAX_RAD),
                substeps=50)
    r0, q0 = _start_pose(model)
    a = np.array([0.002, -0.001, 0.0015])
    dw = np.array([0.001, 0.002, 0.0])

    def ref(t):
        w = dw * t
        return PoseState(r0 + 0.5 * a * t**2, a * t, a, quat.propagate(q0, 0.5 * w, t), w, dw)

    q = SC2.q0_rad.copy()
    for k in range(1, 21):  # settle onto the reference
        q = clik.step(q, ref(0.1 * k), BASE, 0.1).q_rad
    t, h = 2.0, 1e-3
    j0 = clik.step(q, ref(t), BASE, 1e-9)
    j1 = clik.step(j0.q_rad, ref(t + h), BASE, h)
    np.testing.assert_allclose((j1.qd_rad_s - j0.qd_rad_s) / h, j0.qdd_rad_s2, atol=2e-4)
    assert np.linalg.norm(j0.qdd_rad_s2) > 1e-3


def test_clik_rejects_bad_settings():
    model = NominalModel(SC2.chaser)
    with pytest.raises(ValueError, match="CLIK"):
        Clik(model, gain_1_s=0.0, null_gain=0.0, limits=JointLimits(Q_MIN_RAD, Q_MAX_RAD))
    with pytest.raises(ValueError, match="q_max > q_min"):
        JointLimits(Q_MAX_RAD, Q_MIN_RAD)


def test_unreachable_reference_keeps_joint_rates_bounded():
    """A grasp point out of reach (a wild estimate) drives the arm to its
    stretched singularity: the damped J# and the rate limit keep q̇_d sane."""
    model = NominalModel(SC2.chaser)
    clik = Clik(model, gain_1_s=2.0, null_gain=0.0, limits=JointLimits(Q_MIN_RAD, Q_MAX_RAD),
                qd_max_rad_s=0.5)
    r0, q0 = _start_pose(model)
    far = PoseState(r0 + np.array([3.0, 0.0, 0.0]), Z, Z, q0, Z, Z)  # 3 m beyond: reach is 2.16 m
    q, peak = SC2.q0_rad.copy(), 0.0
    for _ in range(400):
        j = clik.step(q, far, BASE, 0.05)
        q = j.q_rad
        assert np.all(np.isfinite(j.qd_rad_s)) and np.all(np.isfinite(j.qdd_rad_s2))
        peak = max(peak, np.max(np.abs(j.qd_rad_s)))
    assert peak <= 0.5 + 1e-12
    J, *_ = model.arm_jacobian(model.configuration(BASE[0], BASE[1], q))
    assert np.linalg.svd(J, compute_uv=False)[-1] < 0.05   # it did reach the singular region


def test_singularity_robust_inverse_is_the_pseudo_inverse_away_from_singularities():
    from proxops.units.guidance.planner import singularity_robust_pinv
    rng = np.random.default_rng(8)
    J = rng.normal(size=(6, 7))
    np.testing.assert_allclose(singularity_robust_pinv(J, 0.05, 0.05), np.linalg.pinv(J), atol=1e-12)
    J[5] = J[4]  # exactly singular
    assert np.max(np.abs(singularity_robust_pinv(J, 0.05, 0.05))) < 1.0 / 0.05
