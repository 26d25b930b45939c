"""The camera frames that go into run.mcap: today's JPEG quality (90), with
optimised Huffman tables. The decoded pixels are exactly those of plain quality
90, so the log loses nothing against the earlier setting, in fewer bytes."""
import os

import cv2
import numpy as np

from proxops.units.camera import testing
from proxops.units.camera.tests import scenario_configs as cameras
from proxops.units.camera.model import CameraModel
from proxops.units.common import quaternion as quat


def test_saved_frames_decode_to_the_quality_90_pixels_in_fewer_bytes(tmp_path):
    model = CameraModel(cameras.sc2_body(save_frames=True, frame_dir=str(tmp_path), frame_tag="cs"))
    p = testing.poses_for(model, np.array([-2.0, 0.05, 0.02]), np.zeros(3),
                          q_O_T=quat.from_axis_angle([0, 1, 0], 0.3))
    image, _ = model.capture(0.4, p)
    model.step(0.4, p, 0.6)
    (name,) = os.listdir(tmp_path)
    saved = (tmp_path / name).read_bytes()
    ok, plain = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, 90])
    assert ok
    decoded = cv2.imdecode(np.frombuffer(saved, np.uint8), cv2.IMREAD_UNCHANGED)
    assert np.array_equal(decoded, cv2.imdecode(plain, cv2.IMREAD_UNCHANGED))
    assert len(saved) < 0.95 * len(plain)
