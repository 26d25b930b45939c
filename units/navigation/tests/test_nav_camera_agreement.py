"""The filters' camera measurement models (Eq. 9, Eq. 11) agree with the camera
units' own truth geometry (units/camera/geometry.py) on random poses: the same
frames, mountings and feature offsets, so the wiring camera -> navigation holds."""
import numpy as np
import pytest

from proxops.units.camera.geometry import Poses
from proxops.units.camera_ideal.model import IdealCameraConfig, IdealCameraModel
from proxops.units.common import quaternion as quat
from proxops.units.common.frames import R_H_O, q_O_H
from proxops.units.navigation.ge_filter import GEConfig, GEFilter, GEState
from proxops.units.navigation.tests.scenario_params import nav_parameters
from proxops.units.navigation.tc_filter import TCConfig, TCFilter, TCState


def random_pose(rng, spread_m):
    return rng.normal(0, spread_m, 3), quat.normalize(rng.normal(size=4))


def same_rotation(q_a, q_b):
    return quat.angle_between(q_a, q_b) < 1e-10


@pytest.mark.parametrize("seed", range(5))
def test_body_camera_model_matches_the_camera_unit(seed):
    rng = np.random.default_rng(seed)
    p = nav_parameters()
    cam = IdealCameraModel(IdealCameraConfig(r_S_B=p.cs_r_S_B, q_B_S=p.cs_q_B_S,
                                             r_F_T=p.cs_r_F_T, q_T_F=p.cs_q_T_F))
    (r_C_O, q_O_C), (r_T_O, q_O_T) = random_pose(rng, 3.0), random_pose(rng, 0.5)
    r_F_S_cam, q_S_F_cam = cam.true_feature_pose(Poses(r_C_O, q_O_C, r_T_O, q_O_T))
    tc = TCFilter(TCConfig(mean_motion_rad_s=1e-3, r_S_C=p.cs_r_S_B, q_C_S=p.cs_q_B_S,
                           r_F_T=p.cs_r_F_T, q_T_F=p.cs_q_T_F))
    x = TCState(R_H_O @ (r_C_O - r_T_O), np.zeros(3), quat.mul(quat.conj(q_O_C), q_O_T), np.zeros(3))
    r_F_S, q_S_F = tc.predicted_measurement(x, quat.mul(quat.conj(q_O_C), q_O_H))
    assert np.allclose(r_F_S, r_F_S_cam, atol=1e-12)
    assert same_rotation(q_S_F, q_S_F_cam)


@pytest.mark.parametrize("seed", range(5))
def test_arm_camera_model_matches_the_camera_unit(seed):
    rng = np.random.default_rng(100 + seed)
    p = nav_parameters()
    cam = IdealCameraModel(IdealCameraConfig(r_S_B=p.as_r_S_B, q_B_S=p.as_q_B_S,
                                             r_F_T=p.as_r_F_T, q_T_F=p.as_q_T_F))
    (r_E_O, q_O_E), (r_T_O, q_O_T) = random_pose(rng, 1.0), random_pose(rng, 0.5)
    r_F_S_cam, q_S_F_cam = cam.true_feature_pose(Poses(r_E_O, q_O_E, r_T_O, q_O_T))
    ge = GEFilter(GEConfig(r_G_T=p.r_G_T, q_T_G=p.q_T_G, r_S_E=p.as_r_S_B, q_E_S=p.as_q_B_S,
                           r_F_T=p.as_r_F_T, q_T_F=p.as_q_T_F))
    r_G_O = r_T_O + quat.rotate(q_O_T, p.r_G_T)
    q_O_G = quat.mul(q_O_T, p.q_T_G)
    x = GEState(quat.rotate(quat.conj(q_O_E), r_G_O - r_E_O), np.zeros(3),
                quat.mul(quat.conj(q_O_E), q_O_G), np.zeros(3))
    r_F_S, q_S_F = ge.predicted_camera(x)
    assert np.allclose(r_F_S, r_F_S_cam, atol=1e-12)
    assert same_rotation(q_S_F, q_S_F_cam)


def test_arm_camera_feature_offset_from_the_grasp_point():
    """A feature frame 3 cm beside G (marker next to the fixture) is handled."""
    rng = np.random.default_rng(7)
    p = nav_parameters()
    r_F_T = np.asarray(p.r_G_T) + [0.0, 0.03, 0.01]
    q_T_F = quat.mul(p.q_T_G, quat.from_axis_angle([0, 0, 1], 0.3))
    cam = IdealCameraModel(IdealCameraConfig(r_S_B=p.as_r_S_B, q_B_S=p.as_q_B_S, r_F_T=r_F_T, q_T_F=q_T_F))
    (r_E_O, q_O_E), (r_T_O, q_O_T) = random_pose(rng, 1.0), random_pose(rng, 0.5)
    r_F_S_cam, q_S_F_cam = cam.true_feature_pose(Poses(r_E_O, q_O_E, r_T_O, q_O_T))
    ge = GEFilter(GEConfig(r_G_T=p.r_G_T, q_T_G=p.q_T_G, r_S_E=p.as_r_S_B, q_E_S=p.as_q_B_S,
                           r_F_T=r_F_T, q_T_F=q_T_F))
    r_G_O = r_T_O + quat.rotate(q_O_T, p.r_G_T)
    x = GEState(quat.rotate(quat.conj(q_O_E), r_G_O - r_E_O), np.zeros(3),
                quat.mul(quat.conj(q_O_E), quat.mul(q_O_T, p.q_T_G)), np.zeros(3))
    r_F_S, q_S_F = ge.predicted_camera(x)
    assert np.allclose(r_F_S, r_F_S_cam, atol=1e-12)
    assert same_rotation(q_S_F, q_S_F_cam)
