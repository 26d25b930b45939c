"""Recording a run: MCAP (for Foxglove and the analysis tools) and CSV.

MCAP layout: one channel per instance, topic ``/<instance>``, JSON messages with
a JSON Schema, log time = simulation time in ns. A structured-name vector
``r_C_O[1..3]`` is one array field ``r_C_O``. The file is flushed (a chunk
closed and written) at least once per second of wall time, so a run that is
killed leaves a file readable up to its last flush.

Images, 3-D frames, the scene, imager calibrations and estimated poses go on
their own channels as Foxglove's well-known protobuf messages
(``foxglove.CompressedImage`` with the JPEG/PNG bytes as they are,
``foxglove.FrameTransforms``, ``foxglove.SceneUpdate``, ...), built by
foxglove.py; see docs/foxglove.md.
"""
from __future__ import annotations

import csv
import json
import math
import time
from collections import OrderedDict
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from . import foxglove as fg
from .ticks import TICKS_PER_SECOND

FLUSH_INTERVAL_S = 1.0

_JSON_TYPES = {"real": "number", "int": "integer", "bool": "boolean"}

def _fields(node):
    """Group recorded scalar elements into fields: scalars, and vectors x[1..n]."""
    fields = OrderedDict()
    for name, blk, idx in node.recorded:
        base, k = name, None
        if name.endswith("]") and "[" in name:
            b, i = name[:-1].rsplit("[", 1)
            if i.isdigit():
                base, k = b, int(i)
        fields.setdefault(base, []).append((k, blk, idx))
    compiled = []
    for base, items in fields.items():
        is_vector = items[0][0] is not None
        blk = items[0][1]
        if all(it[1] is blk for it in items):
            compiled.append((base, is_vector, blk, np.array([it[2] for it in items], dtype=np.intp)))
        else:  # elements of one vector split over blocks (mixed types): record separately
            for k, b, i in items:
                compiled.append((f"{base}[{k}]", False, b, np.array([i], dtype=np.intp)))
    return compiled


def _record_scales(node, fields) -> dict:
    """field -> (factors, offsets) to the slot contract's units, for the fields of a
    node whose FMU declares other units (node.record_scale, set by the System)."""
    per_element = getattr(node, "record_scale", None) or {}
    out = {}
    if not per_element:
        return out
    for base, is_vec, blk, idx in fields:
        names = [f"{base}[{k + 1}]" for k in range(len(idx))] if is_vec else [base]
        conv = [per_element.get(n, (1.0, 0.0)) for n in names]
        if any(c != (1.0, 0.0) for c in conv):
            out[base] = (np.array([c[0] for c in conv]), np.array([c[1] for c in conv]))
    return out


def _to_py(kind, values):
    if kind == "real":
        return [float(v) for v in values]
    if kind == "bool":
        return [bool(v) for v in values]
    return [int(v) for v in values]


class Recorder:
    """Writes the run's log.

    Messages reach the file in log-time order although they are produced out of
    it: an instance with a 1 s step records its outputs stamped at the *end* of
    its step, before the faster ones catch up, and images are imported in
    batches after they were taken. Messages wait in a buffer until the master's
    time, less ``lag_ticks`` (the oldest stamp anything may still bring: the
    image import interval plus the longest step), has passed them -- see
    :meth:`advance` -- and are then written sorted by (log time, arrival). A
    message older than what was already written is still written, and counted in
    ``late_messages``.
    """

    def __init__(self, out_dir, formats=("mcap",), metadata=None, lag_ticks=0, ordered=False):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.formats = tuple(formats)
        self._channels = {}  # instance name -> (channel id, compiled fields)
        self._json_fields = {}
        self._csv = {}
        self._writer = None
        self._last_flush = time.monotonic()
        self._extra_channels = {}  # topic -> channel id (Foxglove messages)
        self._schemas = {}  # schema name -> schema id
        self.mcap_path = self.out_dir / "run.mcap"
        self.lag_ticks = int(lag_ticks)
        self._pending = []  # (log time, arrival number, channel id, data)
        self._arrival = 0
        # messages up to here may be written. None: the Recorder is used on its own and
        # writes what it gets; ``ordered`` (the master calls advance() after each tick):
        # nothing is written before the first advance(), however long initialisation
        # and the first step take -- a slow instance's first record is stamped ahead
        self._watermark = -1 if ordered else None
        self._written_to = -1
        self.late_messages = 0
        if "mcap" in self.formats:
            self._stream = open(self.mcap_path, "wb")
            self._writer = Writer(self._stream, chunk_size=256 * 1024,
                                  compression=CompressionType.ZSTD)
            self._writer.start(profile="", library="proxops")
            if metadata:
                self._writer.add_metadata("scenario", {k: str(v) for k, v in metadata.items()})
        self.closed = False

    # -- signals ------------------------------------------------------------
    def _channel(self, node):
        entry = self._channels.get(node.name)
        if entry is None:
            fields = _fields(node)
            cid = None
            if self._writer is not None:
                props = {"t": {"type": "number", "description": "simulation time [s]"}}
                for base, is_vec, blk, idx in fields:
                    jt = _JSON_TYPES[blk.kind]
                    props[base] = {"type": "array", "items": {"type": jt}} if is_vec else {"type": jt}
                schema = {"title": f"proxops.{node.name}", "type": "object", "properties": props}
                sid = self._writer.register_schema(f"proxops.{node.name}", "jsonschema",
                                                   json.dumps(schema).encode())
                # a mapped FMU is recorded under its slot's names; its own names stay here
                meta = {f"fmu_name:{k}": v for k, v in getattr(node, "channel_metadata", {}).items()}
                cid = self._writer.register_channel(f"/{node.name}", "json", sid, metadata=meta)
            if "csv" in self.formats:
                f = open(self.out_dir / f"{node.name}.csv", "w", newline="")
                w = csv.writer(f)
                header = ["t"]
                for base, is_vec, blk, idx in fields:
                    header += [f"{base}[{k + 1}]" for k in range(len(idx))] if is_vec else [base]
                w.writerow(header)
                self._csv[node.name] = (f, w)
            entry = self._channels[node.name] = (cid, fields)
            scale = _record_scales(node, fields)
            self._json_fields[node.name] = [(f',"{base}":', is_vec, blk, idx, scale.get(base))
                                            for base, is_vec, blk, idx in fields]
        return entry

    def reserve(self) -> int:
        """A place in the arrival order for a record made later (an instance whose
        step is collected after others recorded: engine.Master.settle), so that
        messages of equal log time keep the order of a sequential run."""
        self._arrival += 1
        return self._arrival - 1

    @property
    def arrivals(self) -> int:
        """How many messages have arrived (or have their place reserved) so far."""
        return self._arrival

    def discard_from(self, arrival: int):
        """Forget the messages not yet written that arrived at or after ``arrival``
        (a concurrent step that failed: what came after its launch is not what a
        sequential run would have logged)."""
        self._pending = [m for m in self._pending if m[1] < arrival]

    def record(self, node, t_ticks: int, slot: int | None = None):
        if not node.recorded:
            return  # nothing recorded for this instance ([record] instances, record = [])
        cid, fields = self._channel(node)
        t_s = t_ticks / TICKS_PER_SECOND
        if cid is not None:
            # JSON written by hand from pre-built key prefixes: json.dumps of a fresh dict
            # per message was most of the recording cost. repr() of a float is valid
            # JSON for finite values; NaN/Inf are written as null.
            parts = ['{"t":', repr(t_s)]
            for prefix, is_vec, blk, idx, scale in self._json_fields[node.name]:
                parts.append(prefix)
                # a mapped FMU in other units than its slot's is recorded in the slot's
                vals = (blk.raw[idx] if scale is None else blk.raw[idx] * scale[0] + scale[1]).tolist()
                if blk.kind == "real":
                    text = ",".join(repr(v) if math.isfinite(v) else "null" for v in vals)
                elif blk.kind == "bool":
                    text = ",".join("true" if v else "false" for v in vals)
                else:
                    text = ",".join(str(int(v)) for v in vals)
                parts.append(f"[{text}]" if is_vec else text)
            parts.append("}")
            if slot is None:
                slot = self.reserve()
            self._pending.append((t_ticks, slot, cid, "".join(parts).encode()))
        if node.name in self._csv:
            row = [repr(t_s)]
            for (base, is_vec, blk, idx), jf in zip(fields, self._json_fields[node.name]):
                raw = blk.raw[idx] if jf[4] is None else blk.raw[idx] * jf[4][0] + jf[4][1]
                row += [repr(v) for v in _to_py(blk.kind, raw)]
            self._csv[node.name][1].writerow(row)
        if self._watermark is None:
            self._maybe_flush()  # no advance() calls to flush from

    # -- images, frames and other Foxglove messages ---------------------------
    def message(self, topic: str, t_ticks: int, msg):
        """Queue one Foxglove SDK message (foxglove.messages.*) on ``topic``, encoded
        now; the channel and its protobuf schema are registered on first use."""
        if self._writer is None:
            return
        cid = self._extra_channels.get(topic)
        if cid is None:
            schema = msg.get_schema()
            sid = self._schemas.get(schema.name)
            if sid is None:
                sid = self._schemas[schema.name] = self._writer.register_schema(
                    schema.name, schema.encoding, schema.data)
            cid = self._extra_channels[topic] = self._writer.register_channel(
                topic, schema.encoding, sid)
        self._pending.append((t_ticks, self._arrival, cid, msg.encode()))
        self._arrival += 1
        if self._watermark is None:
            self._maybe_flush()  # no advance() calls to flush from

    def image(self, topic: str, t_ticks: int, data: bytes, fmt: str, frame_id: str):
        if self._writer is not None:
            self.message(topic, t_ticks, fg.compressed_image(t_ticks, frame_id, data, fmt))

    def transforms(self, t_ticks: int, frames):
        """frames: iterable of (parent, child, xyz, quaternion wxyz)."""
        if self._writer is not None:
            self.message("/tf", t_ticks, fg.frame_transforms(t_ticks, frames))

    # -- lifetime -------------------------------------------------------------
    def advance(self, t_ticks: int, master=None):
        """The master reached ``t_ticks``: nothing stamped before ``t_ticks -
        lag_ticks`` can still arrive. (An observer: called after every tick.) While
        a concurrent step is out (engine.Master.settle), nothing from its start on
        is written: should it fail, the log is cut back to its launch."""
        self._watermark = t_ticks - self.lag_ticks
        since = master.in_flight_since() if master is not None else None
        if since is not None:
            self._watermark = min(self._watermark, since - 1)
        self._maybe_flush()

    def _write_pending(self, upto=None):
        if self._writer is None or not self._pending:
            return
        if upto is None:
            ready, self._pending = self._pending, []
        else:
            ready = [m for m in self._pending if m[0] <= upto]
            if not ready:
                return
            self._pending = [m for m in self._pending if m[0] > upto]
        ready.sort(key=lambda m: (m[0], m[1]))
        add = self._writer.add_message
        if ready[0][0] < self._written_to:
            self.late_messages += sum(1 for m in ready if m[0] < self._written_to)
        for t, _, cid, data in ready:
            add(cid, log_time=t, data=data, publish_time=t)
        self._written_to = max(self._written_to, ready[-1][0])

    def _maybe_flush(self):
        now = time.monotonic()
        if now - self._last_flush >= FLUSH_INTERVAL_S:
            self.flush()
            self._last_flush = now

    def flush(self):
        """Write what is certain to be in order and close a chunk, so a killed run
        leaves a file readable up to here."""
        if self._writer is not None:
            # without advance() (the Recorder used on its own) write everything
            self._write_pending(None if self._watermark is None else self._watermark)
            self._writer.flush()
        for f, _ in self._csv.values():
            f.flush()

    def close(self):
        if self.closed:
            return
        self.closed = True
        if self._writer is not None:
            try:
                self._write_pending()
                self._writer.finish()
            finally:
                self._stream.close()
        for f, _ in self._csv.values():
            f.close()

