"""report.html shows the scene: camera frames with the overlays, a 3-D snapshot and
an animation, drawn from run.mcap; checked in a real browser (headless Chromium).

The browser test saves a full-page screenshot to test-artifacts/report_sc2.png
(or $PROXOPS_TEST_ARTIFACTS/report_sc2.png).
"""
import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

JS = Path(__file__).resolve().parent / "js"
ARTIFACTS = Path(os.environ.get("PROXOPS_TEST_ARTIFACTS",
                                Path(__file__).resolve().parents[2] / "test-artifacts"))
CAMERAS = ("camera_cs", "camera_as")


def _need(what, ok):
    if ok:
        return
    reason = f"{what} (.ci/run installs it)"
    if os.environ.get("CI"):
        pytest.fail(reason)
    pytest.skip(reason)


def test_the_report_has_camera_frames_a_snapshot_and_an_animation(short_run):
    from PIL import Image

    media = short_run / "media"
    html = (short_run / "report.html").read_text()
    assert "<h2>Scene</h2>" in html
    for cam in CAMERAS:
        shots = sorted(media.glob(f"{cam}_*.jpg"))
        assert len(shots) == 3, shots  # start, mid, the grasp (here: the end of the short run)
        for p in shots:
            with Image.open(p) as im:
                assert im.size == (512, 512)
                assert np.asarray(im.convert("L")).std() > 5.0  # a scene, not a blank frame
    with Image.open(media / "snapshot.png") as im:
        assert im.size == (640, 480)
        # coloured bodies drawn, not an empty axes box
        rgb = np.asarray(im.convert("RGB")).reshape(-1, 3).astype(int)
        assert np.mean(np.ptp(rgb, axis=1) > 60) > 0.01
    with Image.open(media / "approach.gif") as gif:
        assert gif.is_animated and gif.n_frames >= 10
        first = np.asarray(gif.convert("RGB"))
        gif.seek(gif.n_frames - 1)
        assert np.any(np.asarray(gif.convert("RGB")) != first)  # something moves


def test_the_overlays_project_truth_and_estimates_into_the_body_camera(short_run):
    from proxops.master.report_media import Recording, image_frame

    rec = Recording(short_run / "run.mcap")
    t = rec.end_ns
    img, t_img, notes = image_frame(rec, "/camera_cs/image", t, ["F_cs_est", "G", "G_est"], 0.2,
                                    outline=("T_cs_est", "T"))
    assert notes == [] and img.shape[:2] == (1024, 1024)
    # the target as the camera's own fix places it, against the truth: the fix is
    # good to millimetres, so the outlined target sits on the true one
    from proxops.master.scene import FrameTree  # noqa: F401  (poses below come from the tree)

    later = rec.tree(t_img + 2 * 10**8)
    r_est, _ = later.pose("T_cs_est", root="CS")
    r_true, _ = rec.tree(t_img).pose("T", root="CS")
    assert np.linalg.norm(r_est - r_true) < 0.05
    # the grasp point and its estimate project inside the image, within a few
    # pixels of each other (the navigation knows G to about a centimetre)
    import cv2

    K, D, w, h = rec.calibrations["CS"]
    tree = rec.tree(t_img)
    uv = [cv2.projectPoints(tree.pose(f, root="CS")[0].reshape(1, 3), np.zeros(3), np.zeros(3), K, D)[0]
          .ravel() for f in ("G", "G_est")]
    assert all(0 <= u[0] < w and 0 <= u[1] < h for u in uv)
    assert np.linalg.norm(uv[0] - uv[1]) < 20.0


def test_report_loads_in_a_real_browser(short_run):
    _need("headless Chromium (Debian package chromium)", shutil.which("chromium") is not None)
    _need("puppeteer-core (npm ci in tests/foxglove/js)",
          (JS / "node_modules" / "puppeteer-core").is_dir() and shutil.which("node") is not None)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    shot = ARTIFACTS / "report_sc2.png"
    proc = subprocess.run(["node", str(JS / "check_page.mjs"), str(short_run / "report.html"), str(shot),
                           shutil.which("chromium")], capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr[-2000:]
    page = json.loads(proc.stdout.strip().splitlines()[-1])
    assert page["consoleErrors"] == [] and page["pageErrors"] == [] and page["failed"] == []
    images = page["images"]
    plots = len(list((short_run / "plots").glob("*.png")))
    assert len(images) == plots + 3 * len(CAMERAS) + 2  # plots, camera frames, snapshot, GIF
    bad = [i for i in images if not (i["complete"] and i["naturalWidth"] > 0 and i["naturalHeight"] > 0)]
    assert bad == []
    assert [i["type"] for i in images].count("data:image/gif") == 1
    assert page["gifFrames"] and all(n is None or n > 1 for n in page["gifFrames"])
    assert shot.stat().st_size > 10_000
