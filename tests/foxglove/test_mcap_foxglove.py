"""The run's MCAP as Foxglove reads it: every Foxglove message checked against
Foxglove's official protobuf schemas, the 3-D scene consistent with the frames,
and the whole file read by an independent reader (the TypeScript @mcap/core).

The official schemas come from ``foxglove-schemas-protobuf``, a different package
from the SDK (``foxglove-sdk``) that wrote the messages, so a message that does
not match Foxglove's definition fails here.
"""
import importlib
import json
import os
import shutil
import subprocess
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
import pytest
from google.protobuf import descriptor_pb2

from .conftest import SHORT_STOP_S

JS = Path(__file__).resolve().parent / "js"
STAMPED = {"foxglove.CompressedImage", "foxglove.CameraCalibration", "foxglove.PoseInFrame"}
IMAGE_PX = 1024


def _official(name):
    short = name.split(".", 1)[1]
    return getattr(importlib.import_module(f"foxglove_schemas_protobuf.{short}_pb2"), short)


def _raw_messages(path):
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        reader = make_reader(f)
        yield from reader.iter_messages(log_time_order=True)


@pytest.fixture(scope="module")
def decoded(short_run):
    """[(topic, log_time, schema name, official protobuf message)] of the Foxglove channels."""
    out = []
    checked_schemas = set()
    for schema, channel, message in _raw_messages(short_run / "run.mcap"):
        if channel.message_encoding == "json":
            assert schema.encoding == "jsonschema", channel.topic
            continue
        assert channel.message_encoding == "protobuf" and schema.encoding == "protobuf", channel.topic
        assert schema.name.startswith("foxglove."), schema.name
        cls = _official(schema.name)
        if schema.id not in checked_schemas:
            # the schema stored in the file is Foxglove's definition of that type
            fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
            stored = {f"{fd.package}.{m.name}": m for fd in fds.file for m in fd.message_type}
            official = descriptor_pb2.DescriptorProto()
            cls.DESCRIPTOR.CopyToProto(official)
            assert [(f.name, f.number, f.type, f.label) for f in stored[schema.name].field] == \
                   [(f.name, f.number, f.type, f.label) for f in official.field], schema.name
            checked_schemas.add(schema.id)
        msg = cls.FromString(message.data)
        # nothing the official definition does not know, and nothing lost: the
        # official encoder writes the same bytes back
        assert msg.SerializeToString(deterministic=True) == message.data, channel.topic
        out.append((channel.topic, message.log_time, schema.name, msg))
    return out


def _stamp_ns(ts):
    return ts.seconds * 10**9 + ts.nanos


def _quat(q):
    return np.array([q.w, q.x, q.y, q.z])


def test_every_foxglove_message_is_valid(decoded):
    by_type = Counter(name for _, _, name, _ in decoded)
    assert set(by_type) == {"foxglove.CompressedImage", "foxglove.FrameTransforms",
                            "foxglove.CameraCalibration", "foxglove.SceneUpdate",
                            "foxglove.PoseInFrame", "foxglove.ImageAnnotations"}, by_type
    frames = set()
    for topic, t, name, msg in decoded:
        if name in STAMPED:
            assert _stamp_ns(msg.timestamp) == t, topic
        if name == "foxglove.FrameTransforms":
            for tr in msg.transforms:
                assert _stamp_ns(tr.timestamp) == t
                assert np.linalg.norm(_quat(tr.rotation)) == pytest.approx(1.0, abs=1e-9)
                frames |= {tr.parent_frame_id, tr.child_frame_id}
        elif name == "foxglove.CompressedImage":
            import cv2

            assert msg.format == "jpeg" and msg.data[:3] == b"\xff\xd8\xff"  # raw JPEG bytes
            img = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_UNCHANGED)
            assert img is not None and img.shape[:2] == (1024, 1024)
        elif name == "foxglove.PoseInFrame":
            assert np.linalg.norm(_quat(msg.pose.orientation)) == pytest.approx(1.0, abs=1e-9)
    # every calibration names an image frame, with a consistent pinhole (K inside P)
    images = {m.frame_id for _, _, n, m in decoded if n == "foxglove.CompressedImage"}
    for _, _, name, msg in decoded:
        if name == "foxglove.CameraCalibration":
            assert msg.frame_id in images and msg.frame_id in frames
            assert msg.distortion_model == "plumb_bob" and len(msg.D) == 5
            k, p = np.reshape(msg.K, (3, 3)), np.reshape(msg.P, (3, 4))
            assert np.array_equal(p[:, :3], k) and k[0, 0] > 0 and k[0, 0] == k[1, 1]
            assert (msg.width, msg.height) == (1024, 1024)
            assert k[0, 2] == pytest.approx((msg.width - 1) / 2)


def test_each_image_has_its_annotations_and_the_fix_reprojects_onto_the_detections(decoded):
    images = {(topic.rsplit("/", 1)[0], t) for topic, t, n, _ in decoded if n == "foxglove.CompressedImage"}
    notes = [(topic, t, m) for topic, t, n, m in decoded if n == "foxglove.ImageAnnotations"]
    # one annotation message per image, next to it (/<camera>/annotations), at its time
    assert {(topic.rsplit("/", 1)[0], t) for topic, t, _ in notes} == images
    assert len(notes) == len(images) and all(topic.endswith("/annotations") for topic, _, _ in notes)
    fixes = 0
    for topic, t, msg in notes:
        parts = list(msg.circles) + list(msg.points) + list(msg.texts)
        assert all(_stamp_ns(a.timestamp) == t for a in parts), topic
        assert len(msg.texts) == 1
        detected = np.array([[c.position.x, c.position.y] for c in msg.circles]).reshape(-1, 2)
        assert np.all((detected >= 0) & (detected <= IMAGE_PX)), topic
        if not msg.points:  # no fix: said so, nothing reprojected
            assert msg.texts[0].text.startswith("no fix"), msg.texts[0].text
            continue
        fixes += 1
        (reproj,) = msg.points
        uv = np.array([[p.x, p.y] for p in reproj.points])
        # the fix's model points land on the features it used, one each; their RMS
        # distance is the reprojection error the text gives (SC2's ArUco corners:
        # the fix's RMS is this reprojection), within the pipeline's 2 px limit
        assert len(uv) == len(detected) > 0
        rms = float(np.sqrt(np.mean(np.sum((uv - detected) ** 2, axis=1))))
        assert rms == pytest.approx(float(msg.texts[0].text.rsplit(" ", 2)[-2]), abs=0.02), topic
        assert rms <= 2.0 + 0.02, topic
    assert fixes > 0


def test_scene_is_one_entity_set_attached_to_frames(decoded):
    tf_frames = set()
    for _, _, name, msg in decoded:
        if name == "foxglove.FrameTransforms":
            tf_frames |= {tr.child_frame_id for tr in msg.transforms}
    updates = [(t, m) for _, t, n, m in decoded if n == "foxglove.SceneUpdate"]
    assert len(updates) >= 2  # at the start, then refreshed
    ids0 = [e.id for e in updates[0][1].entities]
    assert len(ids0) == len(set(ids0))
    kinds = Counter()
    for t, upd in updates:
        ids = {e.id for e in upd.entities}
        # the same entities every time (the trails join once they have two points)
        assert set(ids0) <= ids and all(i.startswith("trail ") for i in ids - set(ids0))
        for e in upd.entities:
            assert e.frame_locked and (e.frame_id in tf_frames or e.frame_id == "O"), e.frame_id
            kinds.update(cubes=len(e.cubes), cylinders=len(e.cylinders), spheres=len(e.spheres),
                         lines=len(e.lines))
    last = {e.id: e for e in updates[-1][1].entities}
    # the bodies, arm links, the two camera frusta and the EE guidance path
    assert {"frame C", "frame T", "frame G", "frame G_est", "frame CS", "frame AS",
            "trail EE guidance path"} <= set(last)
    assert all(len(last[f"frame arm_{k}"].spheres) == 1 for k in range(1, 8))  # the joints
    assert sum(len(last[f"frame arm_{k}"].cylinders) for k in range(1, 8)) == 5  # li l1 l2 lf lo
    assert len(last["trail EE guidance path"].lines[0].points) >= SHORT_STOP_S / 0.2


def test_tf_on_the_record_grid_and_the_arm_chain_reaches_the_plants_end_effector(decoded):
    from proxops.master.scene import FrameTree

    tfs = [(t, m) for topic, t, _, m in decoded if topic == "/tf"]
    assert [t for t, _ in tfs] == [k * 10**8 for k in range(len(tfs))]  # 0, 0.1, 0.2, ... s
    assert len(tfs) == round(SHORT_STOP_S / 0.1) + 1
    tree = FrameTree()
    for _, msg in tfs:
        tree.update((tr.parent_frame_id, tr.child_frame_id,
                     [tr.translation.x, tr.translation.y, tr.translation.z], _quat(tr.rotation))
                    for tr in msg.transforms)
        # the scene's chain (declared lengths, recorded joint angles) against the
        # plant's own end-effector pose: the drawn arm is the simulated arm
        r_fk, q_fk = tree.pose("arm_tool")
        r_e, q_e = tree.pose("E")
        assert np.linalg.norm(r_fk - r_e) < 1e-9
        assert abs(abs(q_fk @ q_e) - 1.0) < 1e-12
        # the body camera's frame sits where the camera's parameters put it
        r_cs, _ = tree.pose("CS", root="C")
        assert np.allclose(r_cs, [0.65, 0.3, 0.0])


def _node_modules_or_skip():
    if not (JS / "node_modules" / "@mcap" / "core").is_dir() or shutil.which("node") is None:
        reason = ("the independent reader needs node and `npm ci` in tests/foxglove/js "
                  "(.ci/run installs them)")
        if os.environ.get("CI"):
            pytest.fail(reason)
        pytest.skip(reason)


def test_an_independent_reader_reads_every_message(short_run, decoded):
    _node_modules_or_skip()
    proc = subprocess.run(["node", str(JS / "read_mcap.mjs"), str(short_run / "run.mcap")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    counts = Counter(ch.topic for _, ch, _ in _raw_messages(short_run / "run.mcap"))
    assert report["total"] == sum(counts.values())
    assert {k: v["count"] for k, v in report["topics"].items()} == dict(counts)
    assert report["outOfOrder"] == 0
    fox = defaultdict(list)
    for topic, _, name, msg in decoded:
        fox[topic].append(msg)
    for topic, entry in report["topics"].items():
        if entry["messageEncoding"] != "protobuf":
            continue
        assert "stampMismatch" not in entry, topic
        first, sample = fox[topic][0], entry["sample"]
        if entry["schema"] == "foxglove.CompressedImage":
            assert sample == {"format": "jpeg", "frameId": first.frame_id, "bytes": len(first.data),
                              "head": [255, 216, 255]}
        elif entry["schema"] == "foxglove.FrameTransforms":
            assert sample["children"] == [tr.child_frame_id for tr in first.transforms]
        elif entry["schema"] == "foxglove.SceneUpdate":
            assert sample["ids"] == [e.id for e in first.entities]
        elif entry["schema"] == "foxglove.CameraCalibration":
            assert sample["K"] == list(first.K)
        elif entry["schema"] == "foxglove.PoseInFrame":
            assert sample["position"]["x"] == first.pose.position.x
        elif entry["schema"] == "foxglove.ImageAnnotations":
            assert sample == {"circles": [[c.position.x, c.position.y] for c in first.circles],
                              "points": [len(p.points) for p in first.points],
                              "texts": [t.text for t in first.texts]}
