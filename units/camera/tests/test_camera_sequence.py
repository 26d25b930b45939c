"""A run of frames, as in a scenario: the SC2 target tumbling a full turn
about y_T in front of the body camera (every face without a panel comes into
view), the camera tracking with its own last fix as the matching prior."""
import numpy as np

from proxops.units.camera import testing
from proxops.units.camera.tests import scenario_configs as cameras
from proxops.units.camera.geometry import Poses
from proxops.units.camera.model import CameraModel
from proxops.units.common import quaternion as quat

DEG = np.pi / 180.0


def test_sc2_body_camera_tracks_a_full_tumble():
    model = CameraModel(cameras.sc2_body())
    rate, dt = 2.5 * DEG, 2.0  # 2.5 deg/s (paper §2.4); a frame every 2 s keeps the test short
    faces_used, errors = set(), []
    for k in range(73):  # 144 s: 360 deg
        t = dt * k
        p = Poses(np.array([-2.5, 0.0, 0.0]), quat.IDENTITY.copy(), np.zeros(3),
                  quat.from_axis_angle([0, 1, 0], rate * t))
        out = model.step(t, p, t + dt)
        m = model.last_measurement
        assert out["valid"] and m.valid, f"t = {t} s: {m.reason}"
        assert out["t_image"] == t
        errors.append((*testing.pose_error(model, p, m), testing.normalised_error(model, p, m)))
        found = model.pipeline.detect(model.last_image)
        faces_used |= {i for i in found if i < 4}
    dr, dq, nrm = np.array(errors).T
    assert faces_used == {0, 1, 2, 3}  # -x, +x, -z, +z all seen
    assert dr.max() < 0.02 and dq.max() < 1.0 * DEG, (dr.max(), np.rad2deg(dq.max()))
    assert np.median(dr) < 0.004 and np.median(dq) < 0.3 * DEG
    assert nrm.max() < 5.0  # the predicted sigmas hold, allowing for bias-dominated tails


def _grasp_frame(model):
    """G in T: the arm cameras' feature frame is the grasping frame in both
    scenarios (camera_as r_F_T = r_G_T, q_T_F = q_T_G)."""
    return model.cfg.r_G_T, model.cfg.q_T_F


def test_sc2_arm_camera_on_the_final_approach():
    """End-effector on the approach axis of G, closing from 0.35 m to 2 cm
    with the scenario's 90 deg wrist lens (barrel distortion k1 = -0.08): a fix
    all the way in, sub-millimetre; both markers until the last ~8 cm, where
    the 20 cm one leaves the distorted view and the 5 cm one carries the fix."""
    model = CameraModel(cameras.sc2_arm())
    r_G_T, q_T_G = _grasp_frame(model)
    for k, d in enumerate(np.linspace(0.35, 0.02, 12)):
        q_O_T = quat.from_axis_angle([0, 1, 0], 2.5 * DEG * k)
        q_O_G = quat.mul(q_O_T, q_T_G)
        r_E_O = quat.rotate(q_O_T, r_G_T) - quat.dcm(q_O_G)[:, 2] * d
        p = Poses(r_E_O, q_O_G, np.zeros(3), q_O_T)
        model.step(1.0 * k, p, 1.0 * k + 1.0)
        m = model.last_measurement
        assert m.valid, (d, m.reason)
        assert m.n_markers == 2 or d < 0.09
        dr, dq = testing.pose_error(model, p, m)
        assert dr < 0.001 and dq < 0.3 * DEG, (d, dr, np.rad2deg(dq))


def test_sc2_arm_camera_with_a_narrow_lens_loses_the_markers_near_the_end():
    """The same approach with the body camera's 50 deg lens: fixes down to
    0.2 m, none closer (the reason the wrist camera gets 90 deg)."""
    from proxops.units.camera import render as rd
    model = CameraModel(cameras.sc2_arm(camera=rd.PinholeCamera(fov_x_rad=np.deg2rad(50.0))))
    r_G_T, q_T_G = _grasp_frame(model)
    for d, expect in ((0.3, True), (0.2, True), (0.1, False), (0.05, False)):
        q_O_G = q_T_G
        r_E_O = np.asarray(r_G_T) - quat.dcm(q_O_G)[:, 2] * d
        model.reset()
        _, m = model.capture(0.0, Poses(r_E_O, q_O_G, np.zeros(3), quat.IDENTITY.copy()))
        assert m.valid == expect, (d, m.reason)


def test_sc1_arm_camera_on_the_final_approach():
    """SC1: the three circles beside the grasping point, end-effector closing
    from 0.54 m (paper §2.3) on G's approach axis, target held within 1 deg:
    fixes down to 0.2 m within the bench's 95th percentiles (~2 mm, ~1 deg at
    0.6 m), none wrong closer in."""
    model = CameraModel(cameras.sc1_arm())
    r_G_T, q_T_G = _grasp_frame(model)
    rng = np.random.default_rng(2)
    for k, d in enumerate(np.linspace(0.54, 0.05, 12)):
        q_O_T = quat.from_rotvec(rng.uniform(-1.0, 1.0, 3) * DEG)
        q_O_G = quat.mul(q_O_T, q_T_G)
        r_E_O = quat.rotate(q_O_T, r_G_T) - quat.dcm(q_O_G)[:, 2] * d
        p = Poses(r_E_O, q_O_G, np.zeros(3), q_O_T)
        model.step(1.0 * k, p, 1.0 * k + 1.0)
        m = model.last_measurement
        if d >= 0.2:
            assert m.valid and m.n_markers == 3, (d, m.reason)
        if m.valid:
            dr, dq = testing.pose_error(model, p, m)
            assert dr < 0.004 and dq < 1.2 * DEG, (d, dr, np.rad2deg(dq))
