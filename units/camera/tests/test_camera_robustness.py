"""Random views (near, far, oblique, behind, rolled, partly out of view; with
and without a noisy prior) for every marker set: the pipeline never raises,
and every fix it gives is right within its own predicted sigmas."""
import numpy as np
import pytest

from proxops.units.camera import testing
from proxops.units.camera.tests import scenario_configs as cameras
from proxops.units.camera.model import CameraModel
from proxops.units.camera.vision import Prior
from proxops.units.common import quaternion as quat

DEG = np.pi / 180.0


def _random_view(model, rng, body: bool):
    half_x = 0.5 * model.cfg.geometry.bus_size_m[0]
    base = np.zeros(3) if body else model.cfg.r_G_T
    dist = rng.uniform(0.1, 8.0) if body else rng.uniform(0.05, 1.5)
    direction = rng.normal(size=3)
    if rng.uniform() < 0.6:  # mostly from the chaser's side
        direction = np.array([-1.0, 0.0, 0.0]) + 0.5 * rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    camera_T = base + direction * (dist + (half_x if body else 0.0))
    look_T = base + rng.normal(size=3) * (0.3 if body else 0.1)
    return testing.poses_for(model, camera_T, look_T, quat.from_rotvec(rng.normal(size=3)),
                             up_T=rng.normal(size=3))


@pytest.mark.parametrize("preset", ["sc2_body", "sc2_arm", "sc1_body", "sc1_arm"])
def test_random_views_never_give_a_wrong_fix(preset):
    model = CameraModel(cameras.PRESETS[preset]())
    rng = np.random.default_rng(2024)
    n_valid = 0
    for k in range(40):
        poses = _random_view(model, rng, body=preset.endswith("body"))
        prior = None
        if rng.uniform() < 0.3:
            r_true, q_true = model.true_feature_pose(poses)
            prior = Prior(quat.dcm(quat.mul(quat.from_rotvec(rng.normal(size=3) * 3 * DEG), q_true)),
                          r_true + rng.normal(size=3) * 0.01)
        model.reset()
        _, m = model.capture(0.1 * k, poses, prior)
        if m.valid:
            n_valid += 1
            dr, dq = testing.pose_error(model, poses, m)
            assert testing.normalised_error(model, poses, m) < 6.0, (k, dr, np.rad2deg(dq), m.n_markers)
            assert dq < 10.0 * DEG
    assert n_valid >= 10  # the views are not all hopeless: the check has teeth
