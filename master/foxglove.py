"""Foxglove's well-known message types, built from plain numbers, encoded as protobuf.

The messages and their protobuf schemas come from the Foxglove SDK
(``foxglove-sdk``, module ``foxglove.messages``): each message object has
``encode()`` (protobuf bytes) and ``get_schema()`` (name ``foxglove.<Type>``,
encoding ``protobuf``, a serialised FileDescriptorSet), which is exactly what an
MCAP schema record holds. This module only turns the master's numbers (time in
ticks, vectors, quaternions in w-x-y-z order as everywhere in proxops) into those
objects; it knows no spacecraft.

Quaternions: proxops writes ``q = [w, x, y, z]``; Foxglove's Quaternion has named
fields, so the order cannot be mixed up once it is built here.
"""
from __future__ import annotations

import math

from .ticks import TICKS_PER_SECOND

_messages = None


def messages():
    """The ``foxglove.messages`` module, imported on first use (0.3 s)."""
    global _messages
    if _messages is None:
        import foxglove.messages as m

        _messages = m
    return _messages


def timestamp(t_ticks: int):
    # ticks are nanoseconds (ticks.py); Foxglove stamps are sec + nsec
    return messages().Timestamp(t_ticks // TICKS_PER_SECOND, t_ticks % TICKS_PER_SECOND)


def vector3(v):
    return messages().Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def point3(v):
    return messages().Point3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def quaternion(q_wxyz):
    return messages().Quaternion(w=float(q_wxyz[0]), x=float(q_wxyz[1]),
                                 y=float(q_wxyz[2]), z=float(q_wxyz[3]))


def pose(r, q_wxyz):
    return messages().Pose(position=vector3(r), orientation=quaternion(q_wxyz))


def color(rgba):
    r, g, b, a = (list(rgba) + [1.0])[:4] if len(rgba) == 3 else rgba
    return messages().Color(r=float(r), g=float(g), b=float(b), a=float(a))


def compressed_image(t_ticks: int, frame_id: str, data: bytes, fmt: str):
    """The file's bytes as they are (JPEG or PNG), no re-encoding."""
    return messages().CompressedImage(timestamp=timestamp(t_ticks), frame_id=frame_id,
                                      data=bytes(data), format=fmt)


_POINTS_TYPES = ("POINTS", "LINE_LOOP", "LINE_STRIP", "LINE_LIST")


def image_annotations(t_ticks: int, doc):
    """foxglove.ImageAnnotations from the JSON form of that message without
    timestamps (``{"circles": [...], "points": [...], "texts": [...]}``, field
    names as Foxglove's; pixels from the top-left corner of the image), every
    annotation stamped ``t_ticks`` (its image's time). A wrong field raises
    ValueError naming it, e.g. ``circles[2].position.x: expected a number``."""
    m = messages()
    stamp = timestamp(t_ticks)

    def num(d, key, where, default=None):
        v = d.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"{where}.{key}: expected a number, got {v!r}")
        return float(v)

    def obj(d, key, where, required=True):
        v = d.get(key)
        if v is None and not required:
            return None
        if not isinstance(v, dict):
            raise ValueError(f"{where}.{key}: expected an object, got {v!r}")
        return v

    def point(d, where):
        return m.Point2(x=num(d, "x", where), y=num(d, "y", where))

    def rgba(d, key, where):
        c = obj(d, key, where, required=False)
        if c is None:
            return None
        w = f"{where}.{key}"
        return m.Color(r=num(c, "r", w), g=num(c, "g", w), b=num(c, "b", w), a=num(c, "a", w, 1.0))

    def items(key):
        v = doc.get(key, [])
        if not isinstance(v, list):
            raise ValueError(f"{key}: expected a list, got {type(v).__name__}")
        for k, d in enumerate(v):
            if not isinstance(d, dict):
                raise ValueError(f"{key}[{k}]: expected an object, got {d!r}")
            yield f"{key}[{k}]", d

    if not isinstance(doc, dict):
        raise ValueError(f"expected an object with circles, points, texts, got {type(doc).__name__}")
    unknown = set(doc) - {"circles", "points", "texts"}
    if unknown:
        raise ValueError(f"unknown key {sorted(unknown)[0]!r} (circles, points, texts)")
    circles = [m.CircleAnnotation(timestamp=stamp, position=point(obj(d, "position", w), f"{w}.position"),
                                  diameter=num(d, "diameter", w), thickness=num(d, "thickness", w, 1.0),
                                  fill_color=rgba(d, "fill_color", w),
                                  outline_color=rgba(d, "outline_color", w))
               for w, d in items("circles")]
    points = []
    for w, d in items("points"):
        kind = d.get("type", "POINTS")
        if kind not in _POINTS_TYPES:
            raise ValueError(f"{w}.type: expected one of {', '.join(_POINTS_TYPES)}, got {kind!r}")
        pts = d.get("points")
        if not isinstance(pts, list):
            raise ValueError(f"{w}.points: expected a list of {{x, y}}, got {pts!r}")
        points.append(m.PointsAnnotation(
            timestamp=stamp,
            type=getattr(m.PointsAnnotationType, kind.title().replace("_", "")),
            points=[point(q if isinstance(q, dict) else {}, f"{w}.points[{k}]") for k, q in enumerate(pts)],
            outline_color=rgba(d, "outline_color", w), fill_color=rgba(d, "fill_color", w),
            thickness=num(d, "thickness", w, 1.0)))
    texts = []
    for w, d in items("texts"):
        if not isinstance(d.get("text"), str):
            raise ValueError(f"{w}.text: expected a string, got {d.get('text')!r}")
        texts.append(m.TextAnnotation(timestamp=stamp, position=point(obj(d, "position", w), f"{w}.position"),
                                      text=d["text"], font_size=num(d, "font_size", w, 12.0),
                                      text_color=rgba(d, "text_color", w),
                                      background_color=rgba(d, "background_color", w)))
    return m.ImageAnnotations(circles=circles, points=points, texts=texts)


def _rotation(q_wxyz):
    """q as given; a zero (or non-finite) quaternion -- an output that has no value
    yet, e.g. a reference before its first fix -- is written as the identity, so
    every rotation on /tf is one."""
    q = [float(v) for v in q_wxyz]
    n = math.sqrt(sum(v * v for v in q))
    return q if n > 0 and math.isfinite(n) else [1.0, 0.0, 0.0, 0.0]


def frame_transforms(t_ticks: int, frames):
    """frames: iterable of (parent, child, translation xyz, quaternion wxyz); a
    quaternion without a value yet is written as the identity (_rotation)."""
    m = messages()
    stamp = timestamp(t_ticks)
    return m.FrameTransforms(transforms=[
        m.FrameTransform(timestamp=stamp, parent_frame_id=p, child_frame_id=c,
                         translation=vector3(r), rotation=quaternion(_rotation(q)))
        for p, c, r, q in frames])


def pose_in_frame(t_ticks: int, frame_id: str, r, q_wxyz):
    return messages().PoseInFrame(timestamp=timestamp(t_ticks), frame_id=frame_id,
                                  pose=pose(r, q_wxyz))


def pinhole_calibration(t_ticks: int, frame_id: str, width: int, height: int,
                        fov_x_rad: float, distortion=(0.0,) * 5):
    """foxglove.CameraCalibration of an ideal pinhole given by its horizontal field
    of view: f = (w/2) / tan(fov_x/2), principal point at the centre of the pixel
    grid ((w-1)/2, (h-1)/2, pixel centres at integers as in OpenCV), square pixels.
    distortion: OpenCV's k1 k2 p1 p2 k3, Foxglove's "plumb_bob" model."""
    f = 0.5 * width / math.tan(0.5 * fov_x_rad)
    cx, cy = 0.5 * (width - 1), 0.5 * (height - 1)
    d = [float(x) for x in distortion]
    return messages().CameraCalibration(
        timestamp=timestamp(t_ticks), frame_id=frame_id, width=int(width), height=int(height),
        distortion_model="plumb_bob", D=d,
        K=[f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0],
        R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        P=[f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0])


def pinhole_intrinsics(width: int, height: int, fov_x_rad: float):
    """(f, cx, cy) in pixels, the same numbers as pinhole_calibration."""
    return 0.5 * width / math.tan(0.5 * fov_x_rad), 0.5 * (width - 1), 0.5 * (height - 1)


def read_messages(mcap_path, topics=None):
    """Yield (topic, log_time ticks, decoded message) of the protobuf channels of
    an MCAP (the Foxglove messages); JSON channels are skipped. Decoding uses the
    schema stored in the file (mcap-protobuf-support), so any protobuf MCAP reads."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    factory, decoders = DecoderFactory(), {}
    with open(mcap_path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(topics=topics,
                                                                     log_time_order=True):
            if channel.message_encoding != "protobuf":
                continue
            decode = decoders.get(channel.id)
            if decode is None:
                decode = decoders[channel.id] = factory.decoder_for("protobuf", schema)
            yield channel.topic, message.log_time, decode(message.data)
