"""Images reach the log through a per-run side channel the master owns (the camera
contract's image_folder String parameter), never through the environment."""
import os

import pytest
from mcap.reader import make_reader

from proxops.master.errors import ScenarioError
from proxops.master.runner import run_scenario

IMAGES = '[[images]]\ninstance = "cam"\nframe_id = "CS"\n'
CAMERA = {"unit": "camera", "step": 0.2, "parameters": {"save_frames": True}}


def _images(mcap):
    with open(mcap, "rb") as f:
        return [(m.log_time, m.data) for _, ch, m in make_reader(f).iter_messages()
                if ch.topic == "/cam/image"]


@pytest.fixture
def camera_run(scenario_file):
    def run(out, images=True, name="cam"):
        path = scenario_file({"cam": CAMERA}, stop_time=0.4, name=name,
                             extra=IMAGES if images else "")
        summary, result = run_scenario(path, out_dir=out)
        assert result.completed, summary
        return summary
    return run


def test_each_run_gets_its_own_folder_and_nothing_leaks_into_the_next(tmp_path, camera_run,
                                                                       monkeypatch):
    monkeypatch.chdir(tmp_path)
    first, second = tmp_path / "one", tmp_path / "two"
    camera_run(first)
    camera_run(second)
    a, b = _images(first / "run.mcap"), _images(second / "run.mcap")
    # an image at the start of each 0.2 s step: 0 and 0.2 s; the same bytes in both runs
    assert [t for t, _ in a] == [0, 200_000_000] and a == b
    assert all(data for _, data in a)
    assert not (first / "frames").exists() and not (second / "frames").exists()  # all imported
    assert "PROXOPS_FRAME_DIR" not in os.environ
    # a later run in the same process that records no images writes none into an earlier
    # run's folder: its camera, without a folder from the master, keeps its own default
    before = {run: sorted(p.name for p in run.iterdir()) for run in (first, second)}
    camera_run(tmp_path / "three", images=False, name="noimg")
    assert {run: sorted(p.name for p in run.iterdir()) for run in (first, second)} == before
    # the unit's stand-alone ./frames: two images (each with its annotations)
    assert len([f for f in (tmp_path / "frames").iterdir() if f.suffix == ".jpg"]) == 2


def test_images_of_an_instance_without_the_side_channel_are_one_line(tmp_path, demo_fmus,
                                                                     scenario_file):
    path = scenario_file({"cam": {"fmu": str(demo_fmus("gain", "2.0")), "step": 0.1}},
                         extra=IMAGES, name="foreign")
    with pytest.raises(ScenarioError) as err:
        run_scenario(path, out_dir=tmp_path / "out")
    message = str(err.value)
    assert "[[images]]" in message and "cam" in message and "image_folder side channel" in message
    assert "\n" not in message
