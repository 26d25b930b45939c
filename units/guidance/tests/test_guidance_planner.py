"""End-effector guidance on a tumbling target with exact estimates."""
import numpy as np
import pytest

from proxops.units.common import arm_model, quaternion as quat
from proxops.units.common.tests.scenario_data import loop_case
from proxops.units.guidance.planner import (EndEffectorGuidance, TargetEstimate, Timeline,
                                            predict_frame_on_target)
from proxops.units.guidance.trajectory import PoseState

SC2 = loop_case("sc2")   # scenarios/sc2_leo.toml

W_TO_T = np.array([0.0, np.radians(2.5), 0.0])  # SC2 tumble, rad/s


def _target_at(t):
    q_O_T = quat.propagate(SC2.q_O_T0, W_TO_T, t)
    r_G, q_G = arm_model.grasp_point_O(SC2.target, SC2.r_T_O0, q_O_T)
    return TargetEstimate(SC2.r_T_O0, np.zeros(3), q_O_T, W_TO_T, r_G, q_G), r_G, q_G


def _run_guidance(dt=0.05, t_point=12.0, t_grasp=20.0, d_pre=0.1):
    g = EndEffectorGuidance(Timeline(0.0, t_point, t_grasp), d_pre)
    z = np.zeros(3)
    r_E0 = np.array([-0.9, 0.0, 0.0])
    g.start(PoseState(r_E0, z, z, quat.from_axis_angle([0, 1, 0], np.pi / 2), z, z))
    refs = []
    for k in range(int(round(t_grasp / dt))):
        est, _, _ = _target_at(k * dt)
        refs.append(((k + 1) * dt, g.update(k * dt, (k + 1) * dt, est)))
    return refs


def test_prediction_of_a_frame_on_the_target_is_the_rigid_motion():
    est, _, _ = _target_at(0.0)
    r_G_T, q_T_G = est.grasp_point_in_T()
    np.testing.assert_allclose(r_G_T, SC2.target.r_G_T, atol=1e-15)
    for dt in (1.0, 7.5):
        p = predict_frame_on_target(est, dt, r_G_T, q_T_G)
        _, r_G, q_G = _target_at(dt)
        np.testing.assert_allclose(p.r_O, r_G, atol=1e-12)
        assert quat.angle_between(p.q_O_X, q_G) < 1e-9


def test_reference_ends_on_the_grasping_point_with_its_motion():
    refs = _run_guidance()
    t_end, ref = refs[-1]
    _, r_G, q_G = _target_at(t_end)
    np.testing.assert_allclose(ref.r_O, r_G, atol=1e-9)
    assert quat.angle_between(ref.q_O_X, q_G) < 1e-9
    v_G = np.cross(W_TO_T, r_G - SC2.r_T_O0)  # the target turns about y_T = y_O
    np.testing.assert_allclose(ref.v_O, v_G, atol=1e-9)   # E moves with G at the grasp


def test_camera_points_at_the_grasping_point_from_t_point():
    for t, ref in _run_guidance():
        if t < 12.0 - 1e-9:
            continue
        _, r_G, q_G = _target_at(t)
        rel_G = quat.rotate(quat.conj(q_G), r_G - ref.r_O)  # G seen from E, in G axes
        assert np.linalg.norm(rel_G[:2]) < 1e-9            # on G's approach (z) axis ...
        assert -1e-12 <= rel_G[2] <= 0.1 + 1e-12           # ... in front, within the stand-off
        assert quat.angle_between(ref.q_O_X, q_G) < 1e-9   # z_E along z_G: boresight through G


def test_reference_is_smooth_across_re_plans():
    refs = _run_guidance()
    dt = 0.05
    for (t0, a), (t1, b) in zip(refs, refs[1:]):
        # consecutive samples agree with the reference's own velocity and acceleration
        predicted = a.r_O + a.v_O * dt + 0.5 * a.a_O * dt**2
        assert np.linalg.norm(b.r_O - predicted) < 2e-5, t1
        assert np.linalg.norm(b.v_O - a.v_O) < 5e-3, t1


def test_timeline_must_be_ordered():
    with pytest.raises(ValueError, match="t_start < t_point < t_grasp"):
        Timeline(0.0, 25.0, 20.0)
