"""The camera frames that go into run.mcap: their size and their quality.

Quality criterion (docs/master.md, Recording sizes): a logged frame is compared
with the noise-free frame of the same view (the scene the sensor imaged: the
same render without read noise), by PSNR and by SSIM (scikit-image), and must
be no worse on either than the camera's earlier setting, JPEG quality 90 of the
raw frame. Size: a full-resolution (1024 x 1024) frame must fit the budget of a
full SC2 run in 30 MB, 850 frames and ~5 MB of everything else: <= 28 kB.
Detail: on the SC2 frames, the PSNR over the pixels at the scene's edges (where
the markers are found) is within 0.5 dB of quality 90's (measured: -0.4 dB at
worst; on SC1's retro-reflector frames the strong edges lose up to 3.5 dB, which
is not asserted here). The reference (quality 90) is encoded here with OpenCV,
independently of the camera's encoder."""
import os
from dataclasses import replace

import cv2
import numpy as np
import pytest
from skimage.metrics import peak_signal_noise_ratio, structural_similarity

from proxops.units.camera import testing
from proxops.units.camera.tests import scenario_configs as cameras
from proxops.units.camera.model import CameraModel
from proxops.units.common import quaternion as quat

FRAME_BUDGET_BYTES = 28_000


def _frames(tmp_path, preset, camera_T, **changes):
    """(raw frame, noise-free frame, the bytes the camera saved for the log)."""
    model = CameraModel(cameras.PRESETS[preset](save_frames=True, frame_dir=str(tmp_path),
                                                frame_tag="cam", **changes))
    clean_model = CameraModel(cameras.PRESETS[preset](
        optics=replace(model.cfg.optics, read_noise_dn=0.0)))
    p = testing.poses_for(model, np.array(camera_T), np.zeros(3),
                          q_O_T=quat.from_axis_angle([0, 1, 0], 0.3))
    raw, _ = model.capture(0.4, p)
    clean, _ = clean_model.capture(0.4, p)
    (name,) = [f for f in os.listdir(tmp_path) if not f.endswith(".annotations.json")]
    return raw, clean, (tmp_path / name).read_bytes()


def _quality(clean, data):
    """(PSNR, SSIM, PSNR at the edges) of an encoded frame against the scene."""
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    assert img is not None and img.shape == clean.shape and img.dtype == np.uint8
    # the edges: pixels within 2 px of a step of more than 4 DN in the scene
    step = cv2.morphologyEx(clean, cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > 4
    edges = cv2.dilate(step.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    return (peak_signal_noise_ratio(clean, img, data_range=255),
            structural_similarity(clean, img, data_range=255),
            peak_signal_noise_ratio(clean[edges], img[edges], data_range=255))


@pytest.mark.parametrize("preset, camera_T", [
    ("sc2_body", [-2.0, 0.05, 0.02]),   # the approach
    ("sc2_arm", [-0.8, 0.05, 0.02]),    # the markers filling the frame
    ("sc1_body", [-2.0, 0.05, 0.02]),   # retro-reflector spots
])
def test_logged_frame_fits_the_budget_and_is_no_worse_than_jpeg_90(tmp_path, preset, camera_T):
    raw, clean, saved = _frames(tmp_path, preset, camera_T)
    assert raw.shape == (1024, 1024)  # a full-resolution frame
    ok, q90 = cv2.imencode(".jpg", raw, [cv2.IMWRITE_JPEG_QUALITY, 90])
    assert ok
    psnr, ssim, edges = _quality(clean, saved)
    psnr_90, ssim_90, edges_90 = _quality(clean, q90.tobytes())
    assert len(saved) <= FRAME_BUDGET_BYTES, (len(saved), len(q90))
    assert psnr >= psnr_90, (psnr, psnr_90)
    assert ssim >= ssim_90, (ssim, ssim_90)
    if preset.startswith("sc2"):
        assert edges >= edges_90 - 0.5, (edges, edges_90)


def test_frame_png_keeps_the_raw_frame_exactly(tmp_path):
    raw, _, saved = _frames(tmp_path, "sc2_body", [-2.0, 0.05, 0.02], frame_png=True)
    assert saved[:8] == b"\x89PNG\r\n\x1a\n"
    assert np.array_equal(cv2.imdecode(np.frombuffer(saved, np.uint8), cv2.IMREAD_UNCHANGED), raw)
