"""Image annotations written next to a frame reach the log as
foxglove.ImageAnnotations at the image's time; a wrong annotation file is one
line naming the file, the instance and the field."""
import json
from types import SimpleNamespace

import pytest

from proxops.master.errors import ProxopsError
from proxops.master.live import ImageImporter


class _Recorder:
    def __init__(self):
        self.messages, self.images = [], []

    def message(self, topic, t_ticks, msg):
        self.messages.append((topic, t_ticks, msg))

    def image(self, topic, t_ticks, data, fmt, frame_id):
        self.images.append((topic, t_ticks, fmt, frame_id))


def _import(tmp_path, doc):
    (tmp_path / "cam_0000400000000.jpg").write_bytes(b"\xff\xd8\xff\xd9")
    (tmp_path / "cam_0000400000000.annotations.json").write_text(json.dumps(doc))
    rec = _Recorder()
    importer = ImageImporter([{"instance": "cam", "frame_id": "CAM"}], rec, tmp_path)
    importer.finish(SimpleNamespace(t=10**9, system=SimpleNamespace(nodes={})))
    return rec


def test_annotations_are_stamped_with_their_images_time(tmp_path):
    from foxglove_schemas_protobuf.ImageAnnotations_pb2 import ImageAnnotations

    doc = {"circles": [{"position": {"x": 10.5, "y": 20.5}, "diameter": 14.0, "thickness": 2.0,
                        "outline_color": {"r": 0.1, "g": 1.0, "b": 0.2, "a": 1.0}}],
           "points": [{"type": "LINE_LOOP", "points": [{"x": 1, "y": 2}, {"x": 3, "y": 4}, {"x": 5, "y": 1}]}],
           "texts": [{"position": {"x": 12.0, "y": 36.0}, "text": "fix", "font_size": 24.0}]}
    rec = _import(tmp_path, doc)
    assert rec.images == [("/cam/image", 400_000_000, "jpeg", "CAM")]
    ((topic, t, msg),) = rec.messages
    assert (topic, t) == ("/cam/annotations", 400_000_000)
    official = ImageAnnotations.FromString(msg.encode())  # Foxglove's own definition
    assert official.SerializeToString(deterministic=True) == msg.encode()
    (c,) = official.circles
    assert (c.position.x, c.position.y, c.diameter, c.thickness) == (10.5, 20.5, 14.0, 2.0)
    assert c.timestamp.seconds * 10**9 + c.timestamp.nanos == 400_000_000
    (p,) = official.points
    assert p.type == p.LINE_LOOP and [(q.x, q.y) for q in p.points] == [(1, 2), (3, 4), (5, 1)]
    assert official.texts[0].text == "fix"
    assert list(tmp_path.iterdir()) == []  # both files moved into the log


@pytest.mark.parametrize("doc, field", [
    ({"circles": [{"position": {"x": "a", "y": 2.0}, "diameter": 3.0}]}, "circles[0].position.x"),
    ({"points": [{"type": "POLYGON", "points": []}]}, "points[0].type"),
    ({"texts": [{"position": {"x": 1.0, "y": 2.0}}]}, "texts[0].text"),
    ({"labels": []}, "labels"),
])
def test_a_wrong_annotation_file_is_one_line_naming_file_instance_and_field(tmp_path, doc, field):
    with pytest.raises(ProxopsError) as err:
        _import(tmp_path, doc)
    text = str(err.value)
    assert "\n" not in text
    assert "cam_0000400000000.annotations.json" in text and "instance 'cam'" in text and field in text


def test_an_unreadable_annotation_file_is_one_line(tmp_path):
    (tmp_path / "cam_0000400000000.annotations.json").write_text("{not json")
    importer = ImageImporter([{"instance": "cam"}], _Recorder(), tmp_path)
    with pytest.raises(ProxopsError) as err:
        importer.finish(SimpleNamespace(t=10**9, system=SimpleNamespace(nodes={})))
    assert "\n" not in str(err.value) and "instance 'cam'" in str(err.value)
