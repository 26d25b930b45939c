"""Camera model: timing/latency, invalid outputs, frames for the log."""
import os

import cv2
import pytest
import numpy as np

from proxops.units.camera import testing
from proxops.units.camera.tests import scenario_configs as cameras
from proxops.units.camera.model import CameraModel, log_jpeg
from proxops.units.common import quaternion as quat


def _poses(model):
    return testing.poses_for(model, np.array([-2.0, 0.05, 0.02]), np.zeros(3),
                             q_O_T=quat.from_axis_angle([0, 1, 0], 0.3))


def test_latency_delays_publication_and_stamps_image_time():
    model = CameraModel(cameras.sc2_body(latency_s=0.3))
    p = _poses(model)
    out = [model.step(0.2 * k, p, 0.2 * (k + 1)) for k in range(4)]
    assert not out[0]["valid"] and out[0]["t_image"] == -1.0  # image at 0.0 due at 0.3 > 0.2
    assert out[1]["valid"] and out[1]["t_image"] == 0.0
    assert out[3]["t_image"] == 0.4
    r_true, q_true = model.true_feature_pose(p)
    assert np.linalg.norm(out[3]["r_F_S"] - r_true) < 0.01


def test_invalid_frame_outputs_no_pose():
    model = CameraModel(cameras.sc2_body())
    p = testing.poses_for(model, np.array([-2.0, 0.0, 0.0]), np.array([-2.0, 0.0, 3.0]))  # looking away
    out = model.step(0.0, p, 0.2)
    assert out["valid"] is False and out["n_markers"] == 0
    assert np.array_equal(out["r_F_S"], np.zeros(3)) and np.array_equal(out["q_S_F"], quat.IDENTITY)
    assert out["t_image"] == 0.0


def test_frames_are_saved_with_documented_names(tmp_path):
    model = CameraModel(cameras.sc2_body(save_frames=True, frame_dir=str(tmp_path), frame_tag="cs",
                                         debug_overlay=True))
    model.step(0.5, _poses(model), 0.7)
    files = sorted(os.listdir(tmp_path))
    assert files == ["cs_0000500000000.jpg"]
    img = cv2.imread(str(tmp_path / files[0]), cv2.IMREAD_COLOR)
    assert img.shape == (1024, 1024, 3)
    assert np.any(img[..., 0] != img[..., 2])  # the overlay is in colour


def test_plain_frame_written_by_a_worker_is_there_when_the_step_returns(tmp_path):
    """Without the overlay the frame is encoded in a worker thread while the
    markers are detected: its file exists when step() returns and holds the
    log JPEG (model.log_jpeg) of the image the pipeline measured."""
    model = CameraModel(cameras.sc2_body(save_frames=True, frame_dir=str(tmp_path), frame_tag="cs"))
    out = model.step(0.5, _poses(model), 0.7)
    assert out["valid"] and sorted(os.listdir(tmp_path)) == ["cs_0000500000000.annotations.json",
                                                             "cs_0000500000000.jpg"]
    expected = log_jpeg(model.last_image, model.cfg.optics.read_noise_dn)
    assert (tmp_path / "cs_0000500000000.jpg").read_bytes() == expected


def test_a_frame_that_cannot_be_written_stops_the_step(tmp_path):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("")
    model = CameraModel(cameras.sc2_body(save_frames=True, frame_dir=str(blocker), frame_tag="cs"))
    with pytest.raises(OSError):
        model.step(0.5, _poses(model), 0.7)


def test_mount_offset_is_applied():
    """Moving the camera on its host moves the measured pose the same way."""
    base = CameraModel(cameras.sc2_body())
    shifted = CameraModel(cameras.sc2_body(r_S_B=base.cfg.r_S_B + np.array([0.0, 0.0, 0.1])))
    p = testing.poses_for(base, np.array([-2.0, 0.05, 0.02]), np.zeros(3))
    r0, _ = base.true_feature_pose(p)
    r1, _ = shifted.true_feature_pose(p)
    # +0.1 m along z_C is -0.1 m along x_S (x_S = -z_C for the default mount)
    assert np.allclose(r1 - r0, [0.1, 0.0, 0.0], atol=1e-12)
    m1 = shifted.step(0.0, p, 0.2)
    assert m1["valid"] and np.linalg.norm(m1["r_F_S"] - r1) < 0.01


def test_motion_blur_smears_a_moving_target():
    sharp = CameraModel(cameras.sc2_body())
    blurred = CameraModel(cameras.sc2_body(optics=cameras.sc2_body().optics.__class__(exposure_s=0.05)))
    for k, y in enumerate([0.0, 0.2]):  # 1 m/s across the view
        p = testing.poses_for(sharp, np.array([-2.0, y, 0.0]), np.array([0.0, y, 0.0]))
        p = p.__class__(p.r_B_O, p.q_O_B, np.array([0.0, -y, 0.0]), p.q_O_T)
        a, _ = sharp.capture(0.2 * k, p)
        b, _ = blurred.capture(0.2 * k, p)
    edges_sharp = np.abs(np.diff(a.astype(float), axis=1)).max()
    edges_blur = np.abs(np.diff(b.astype(float), axis=1)).max()
    assert edges_blur < 0.8 * edges_sharp


def test_calibration_error_biases_the_range_as_expected():
    """Image formed with a 1 % longer focal length than the pipeline assumes:
    the target looks 1 % larger, so the measured range is 1 % short."""
    p = testing.poses_for(CameraModel(cameras.sc2_body()), np.array([-2.0, 0.1, 0.05]), np.zeros(3),
                          q_O_T=quat.from_axis_angle([0, 1, 0], 0.4))
    nominal = CameraModel(cameras.sc2_body()).step(0.0, p, 0.2)
    biased = CameraModel(cameras.sc2_body(calib_focal_error=0.01)).step(0.0, p, 0.2)
    assert nominal["valid"] and biased["valid"]
    ratio = np.linalg.norm(biased["r_F_S"]) / np.linalg.norm(nominal["r_F_S"])
    assert ratio == pytest.approx(1.0 / 1.01, abs=2e-3)


def test_a_failing_frame_is_lost_not_fatal(monkeypatch):
    """An exception inside the image processing loses that frame (valid =
    false, reason recorded) instead of stopping the unit."""
    import cv2 as _cv2
    model = CameraModel(cameras.sc2_body())
    p = _poses(model)

    def broken(*args, **kwargs):
        raise _cv2.error("synthetic failure")
    monkeypatch.setattr(model.pipeline, "features", broken)
    out = model.step(0.0, p, 0.2)
    assert out["valid"] is False and out["t_image"] == 0.0
    assert model.failures and "synthetic failure" in model.failures[0][1]
    monkeypatch.undo()
    assert model.step(0.2, p, 0.4)["valid"]


def test_annotations_of_a_fix_put_its_reprojected_markers_on_its_detections(tmp_path):
    """The annotations written next to a frame: the features the fix used
    (circles) and its model points reprojected with the measured pose, in
    Foxglove's pixel convention (origin at the top-left corner: OpenCV + 0.5)."""
    import json

    model = CameraModel(cameras.sc2_body(save_frames=True, frame_dir=str(tmp_path), frame_tag="cs"))
    p = _poses(model)
    model.step(0.5, p, 0.7)
    m = model.last_measurement
    doc = json.loads((tmp_path / "cs_0000500000000.annotations.json").read_text())
    circles = np.array([[c["position"]["x"], c["position"]["y"]] for c in doc["circles"]])
    assert m.valid and np.allclose(circles, m.image_pts + 0.5, atol=0.005)
    (reproj,) = doc["points"]
    uv = np.array([[q["x"], q["y"]] for q in reproj["points"]])
    # an independent reprojection: the truth pose through the true lens, in OpenCV
    r_true, q_true = model.true_feature_pose(p)
    truth, _ = cv2.projectPoints(m.object_pts_F.reshape(-1, 1, 3), cv2.Rodrigues(quat.dcm(q_true))[0],
                                 r_true.reshape(3, 1), model.true_camera.K, model.true_camera.dist_coeffs)
    assert np.max(np.linalg.norm(uv - (truth.reshape(-1, 2) + 0.5), axis=1)) < 1.0  # the fix is good
    rms = np.sqrt(np.mean(np.sum((uv - circles) ** 2, axis=1)))
    assert rms == pytest.approx(m.reproj_err_px, abs=0.01)
    assert doc["texts"][0]["text"].startswith(f"fix: {m.n_markers} markers")
