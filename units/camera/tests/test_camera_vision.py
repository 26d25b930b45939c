"""Pose accuracy of the image pipeline for every marker set, and no wrong
poses when the markers cannot be seen."""
import numpy as np
import pytest

from proxops.units.camera import testing
from proxops.units.camera.tests import scenario_configs as cameras
from proxops.units.camera.model import CameraModel
from proxops.units.camera.vision import Prior
from proxops.units.common import quaternion as quat

DEG = np.pi / 180.0


@pytest.fixture(scope="module")
def sc2_body():
    return CameraModel(cameras.sc2_body())


def _measure(model, poses, t=0.0, prior=None):
    model.reset()
    _, m = model.capture(t, poses, prior)
    return m


# C-T range (m) -> bounds on the worst position error (m) and attitude error
# (deg) over the grid; measured maxima (seed 0): 2.0 m ~1 mm / 0.2 deg,
# 2.5 m 3.3 mm / 0.75 deg, 4.0 m 27 mm / 1.2 deg (a lone +z_T marker seen
# from 3.4 m: 3 predicted sigmas in depth; a frontal marker constrains its
# tilt weakly -- the pipeline's real error, not a test slack)
SC2_BOUNDS = {2.0: (0.008, 1.0), 2.5: (0.010, 1.0), 4.0: (0.035, 2.0)}


def _noisy_prior(model, poses, rng, att_deg=3.0, pos_m=0.01):
    r_true, q_true = model.true_feature_pose(poses)
    q = quat.mul(quat.from_rotvec(rng.normal(size=3) * att_deg * DEG / np.sqrt(3)), q_true)
    return Prior(quat.dcm(q), r_true + rng.normal(size=3) * pos_m / np.sqrt(3))


@pytest.mark.parametrize("range_m", sorted(SC2_BOUNDS))
def test_sc2_aruco_grid_accuracy(sc2_body, range_m):
    """The tumbling target (about y_T) seen from the body camera at C-T range
    range_m. Up to 2.5 m every frame gives a fix from scratch; farther, a
    frontal planar view may be refused as ambiguous (never guessed), and a
    navigation prior 3 deg off then resolves it. All fixes within the bounds."""
    rng = np.random.default_rng(5)
    errors, refused = [], 0
    for k, phi in enumerate(np.deg2rad([-60, -35, -10, 0, 15, 40, 65])):
        R = quat.dcm(quat.from_axis_angle([0, 1, 0], phi))
        offset = np.array([0.0, 0.15 * np.sin(k), 0.1 * np.cos(k)])
        camera_T = R @ np.array([-(range_m - 0.65), 0.0, 0.0]) + offset  # camera 0.65 m ahead of C
        poses = testing.poses_for(sc2_body, camera_T, np.zeros(3))
        m = _measure(sc2_body, poses, t=0.1 * k)
        if not m.valid:
            assert range_m > 2.5 and m.reason.startswith("planar pose ambiguous"), m.reason
            refused += 1
            m = _measure(sc2_body, poses, t=0.1 * k, prior=_noisy_prior(sc2_body, poses, rng))
        assert m.valid, f"range {range_m} m, view {np.rad2deg(phi):.0f} deg: {m.reason}"
        assert m.n_markers >= 1
        assert testing.normalised_error(sc2_body, poses, m) < 4.0  # the predicted sigmas are honest
        errors.append(testing.pose_error(sc2_body, poses, m))
    assert refused <= 2
    dr, dq = np.array(errors).T
    max_dr, max_dq = SC2_BOUNDS[range_m]
    assert dr.max() < max_dr, dr
    assert dq.max() < max_dq * DEG, np.rad2deg(dq)
    assert np.median(dq) < 0.5 * max_dq * DEG


def test_sc2_arm_camera_sees_grapple_markers():
    model = CameraModel(cameras.sc2_arm())
    for d in (0.35, 0.5, 0.8):
        g = model.cfg.r_G_T
        poses = testing.poses_for(model, g + np.array([-d, 0.03, 0.08]), g + np.array([0, 0, 0.08]))
        m = _measure(model, poses)
        assert m.valid, m.reason
        dr, dq = testing.pose_error(model, poses, m)
        assert dr < 0.003 and dq < 1.0 * DEG, (d, dr, np.rad2deg(dq))  # 90 deg wrist lens


@pytest.mark.parametrize("range_m", [3.0, 5.1, 7.0])
def test_sc1_retro_grid_accuracy_without_prior(range_m):
    """Acquisition from scratch (no prior) identifies the ten reflectors."""
    model = CameraModel(cameras.sc1_body())
    face_x = -0.5 * model.cfg.geometry.bus_size_m[0]
    rng = np.random.default_rng(7)
    for k in range(5):
        q_O_T = quat.from_rotvec(rng.uniform(-8, 8, 3) * DEG)
        camera_T = np.array([face_x - range_m, *rng.uniform(-0.3, 0.3, 2)])
        poses = testing.poses_for(model, camera_T, np.array([face_x, 0, 0]), q_O_T)
        m = _measure(model, poses)
        assert m.valid, m.reason
        assert m.n_markers == 10
        dr, dq = testing.pose_error(model, poses, m)
        assert dr < 0.002 * range_m and dq < 0.2 * DEG, (dr, np.rad2deg(dq))


def test_sc1_circles_with_prior_and_never_wrong_without():
    """Three circles: P3P seeds refined on the ellipse edges; with a (3 deg,
    1 cm off) prediction and without one, every frame gives a fix within the
    bench's 95th percentiles (~2 mm, ~1 deg at 0.6 m)."""
    model = CameraModel(cameras.sc1_arm())
    g = model.cfg.r_G_T
    plate_T = model.marker_set.points_T().mean(axis=0)
    rng = np.random.default_rng(3)
    n_valid_free = 0
    for k in range(8):
        d = 0.3 + 0.05 * k  # SC1: the end-effector starts 0.54 m from the grasping point
        camera_T = plate_T + np.array([-d - (plate_T[0] - g[0]), *rng.uniform(-0.03, 0.03, 2)])
        poses = testing.poses_for(model, camera_T, plate_T, quat.from_rotvec(rng.uniform(-1, 1, 3) * DEG))
        r_true, q_true = model.true_feature_pose(poses)
        q_prior = quat.mul(q_true, quat.from_rotvec(rng.normal(size=3) * 3 * DEG / np.sqrt(3)))
        prior = Prior(quat.dcm(q_prior), r_true + rng.normal(size=3) * 0.01 / np.sqrt(3))
        m = _measure(model, poses, prior=prior)
        assert m.valid, (d, m.reason)
        dr, dq = testing.pose_error(model, poses, m)
        assert dr < 0.004 * d and dq < 1.2 * DEG, (d, dr, np.rad2deg(dq))
        m_free = _measure(model, poses)
        if m_free.valid:
            n_valid_free += 1
            dr, dq = testing.pose_error(model, poses, m_free)
            assert dr < 0.004 * d and dq < 1.2 * DEG, (d, dr, np.rad2deg(dq))
    assert n_valid_free >= 6  # the edge refinement settles P3P's ambiguity by itself


def test_target_out_of_view_gives_invalid(sc2_body):
    poses = testing.poses_for(sc2_body, np.array([-3.0, 0, 0]), np.array([-3.0, 0, 5.0]))  # looking away
    m = _measure(sc2_body, poses)
    assert not m.valid and m.n_markers == 0
    far = testing.poses_for(sc2_body, np.array([-3.0, 0, 0]), np.zeros(3), r_T_O=(0.0, 0.0, 0.0))
    far = far.__class__(far.r_B_O, far.q_O_B, np.array([0.0, 40.0, 0.0]), far.q_O_T)  # target moved off-axis
    assert not _measure(sc2_body, far).valid


def test_back_facing_markers_are_not_detected(sc2_body):
    """Seen from +x_T, the -x_T face (ids 0 and 4) is a back face: only the +x_T
    marker (id 1) can be found, and the pose is still right."""
    # oblique (~20 deg) view: a frontal lone marker leaves its tilt, and so F
    # one metre behind it, poorly determined
    poses = testing.poses_for(sc2_body, np.array([2.3, 0.8, 0.3]), np.zeros(3))
    image, m = sc2_body.capture(0.0, poses)
    found = sc2_body.pipeline.detect(image)
    assert set(found) == {1}
    assert m.valid and m.n_markers == 1
    dr, dq = testing.pose_error(sc2_body, poses, m)
    assert dr < 0.02 and dq < 1.0 * DEG, (dr, np.rad2deg(dq))


def test_sc1_reflectors_turned_away_give_invalid():
    model = CameraModel(cameras.sc1_body())
    poses = testing.poses_for(model, np.array([5.0, 0.2, 0.1]), np.zeros(3))  # looking at +x_T
    m = _measure(model, poses)
    assert not m.valid


@pytest.mark.parametrize("preset", ["sc2_body", "sc1_body", "sc1_arm"])
def test_occluded_target_gives_no_pose_and_partial_occlusion_no_wrong_pose(preset):
    """An occluder (the arm, say) in front of the features: covering all of
    them gives valid = false; covering a part gives a right pose or none."""
    model = CameraModel(cameras.PRESETS[preset]())
    face_x = -0.5 * model.cfg.geometry.bus_size_m[0]
    if preset == "sc1_arm":
        centre = model.marker_set.points_T().mean(axis=0)
        camera_T, look_T, bounds = centre + np.array([-0.5, 0.02, 0.01]), centre, (0.005, 2.0 * DEG)
    else:
        camera_T, look_T = np.array([face_x - 1.35, 0.2, 0.1]), np.array([face_x, 0.0, 0.0])  # SC2: C-T 2.5 m
        bounds = (0.03, 3.0 * DEG) if preset == "sc2_body" else (0.005, 0.5 * DEG)
    poses = testing.poses_for(model, camera_T, look_T)
    r_true, q_true = model.true_feature_pose(poses)
    prior = Prior(quat.dcm(q_true), r_true) if preset == "sc1_arm" else None
    image, m = model.capture(0.0, poses, prior)
    assert m.valid
    ys, xs = np.nonzero(image > 20)
    hidden = image.copy()
    hidden[ys.min():ys.max() + 1, xs.min():xs.max() + 1] = 0  # an occluder as dark as space
    assert not model.pipeline.measure(hidden, prior).valid
    rng = np.random.default_rng(11)
    n_valid = 0
    for _ in range(12):
        partial = image.copy()
        h, w = rng.integers(80, 400, 2)
        y0, x0 = rng.integers(ys.min(), ys.max()), rng.integers(xs.min(), xs.max())
        partial[y0:y0 + h, x0:x0 + w] = rng.integers(0, 60)  # occluder of some grey level
        mp = model.pipeline.measure(partial, prior)
        if mp.valid:
            # what is left may be weak (the lone 5 cm marker face-on: degrees of
            # tilt error), but then its predicted sigma says so; a flipped or
            # mismatched pose would be many sigmas off
            n_valid += 1
            assert testing.normalised_error(model, poses, mp) < 4.0
            if mp.n_markers >= 2 or preset != "sc2_body":
                dr, dq = testing.pose_error(model, poses, mp)
                assert dr < bounds[0] and dq < bounds[1], (dr, np.rad2deg(dq))
    assert n_valid >= 1


def test_lens_distortion_is_undistorted_by_the_pipeline():
    """Barrel distortion (k1 = -0.15) in the image, known to the pipeline:
    the pose is as good as without distortion, near the edge of the view too."""
    from proxops.units.camera import render as rd
    cam = rd.PinholeCamera(dist_coeffs=np.array([-0.15, 0.02, 0.0, 0.0, 0.0]))
    model = CameraModel(cameras.sc2_body(camera=cam))
    for look in ([-0.5, 0.0, 0.0], [-0.5, 0.45, 0.4]):  # centred, then target near the corner
        poses = testing.poses_for(model, np.array([-1.9, 0.15, 0.1]), np.array(look))
        m = _measure(model, poses)
        assert m.valid, m.reason
        dr, dq = testing.pose_error(model, poses, m)
        assert dr < 0.005 and dq < 0.5 * DEG, (look, dr, np.rad2deg(dq))


@pytest.mark.parametrize("preset", ["sc1_body", "sc1_arm", "sc2_body"])
def test_a_bad_prior_does_not_make_a_wrong_pose(preset):
    """A prediction 25 deg and 15 cm off (a diverged filter): the fix is
    still right (acquisition takes over, circle identity is by size) or
    refused -- never the prior's mistake."""
    model = CameraModel(cameras.PRESETS[preset]())
    face_x = -0.5 * model.cfg.geometry.bus_size_m[0]
    if preset == "sc1_arm":
        centre = model.marker_set.points_T().mean(axis=0)
        poses = testing.poses_for(model, centre + np.array([-0.45, 0.02, 0.01]), centre)
    else:
        poses = testing.poses_for(model, np.array([face_x - 2.0, 0.2, 0.1]), np.array([face_x, 0.0, 0.0]))
    r_true, q_true = model.true_feature_pose(poses)
    bad = Prior(quat.dcm(quat.mul(quat.from_axis_angle([1, 1, 0], 25 * DEG), q_true)),
                r_true + np.array([0.15, -0.1, 0.05]))
    m = _measure(model, poses, prior=bad)
    if preset != "sc2_body":
        assert m.valid, m.reason
        dr, dq = testing.pose_error(model, poses, m)
        assert dr < 0.005 and dq < 0.5 * DEG, (dr, np.rad2deg(dq))
    if m.valid:
        # SC2 seen face-on from 2 m: the mirror ambiguity is decided by the
        # prior, the tilt is weakly observable (~2 deg sigma, and said so)
        assert testing.normalised_error(model, poses, m) < 4.0


def test_non_square_sensor():
    """A 1280 x 800 sensor (fov_x over the width): same geometry, still right."""
    from proxops.units.camera import render as rd
    model = CameraModel(cameras.sc2_body(camera=rd.PinholeCamera(width_px=1280, height_px=800)))
    poses = testing.poses_for(model, np.array([-1.9, 0.2, -0.1]), np.array([-0.5, 0.0, 0.0]),
                              q_O_T=quat.from_axis_angle([0, 1, 0], 0.3))
    image, m = model.capture(0.0, poses)
    assert image.shape == (800, 1280)
    assert m.valid, m.reason
    dr, dq = testing.pose_error(model, poses, m)
    assert dr < 0.005 and dq < 0.5 * DEG, (dr, np.rad2deg(dq))
