"""The run log's signal layout, read back: one JSON channel per instance.

The master's recorder writes each instance's recorded outputs on topic
``/<instance>`` as JSON messages (``t`` in s plus one field per port, a vector
as an array; layout in docs/master.md, Recording). This reader is shared by
the master's report and by tools of the units (e.g. navigation's
errors_from_log), so that neither side imports the other.
"""
from __future__ import annotations

import json

import numpy as np


def load_signals(mcap_path) -> dict:
    """{instance: {"t": (n,), field: (n,) or (n, k)}} from the per-instance channels."""
    from mcap.reader import make_reader

    rows: dict = {}

    def collect(channel, message):
        topic = channel.topic
        if channel.message_encoding == "json" and topic.count("/") == 1 and topic != "/tf":
            rows.setdefault(topic[1:], []).append(json.loads(message.data))

    try:
        with open(mcap_path, "rb") as f:
            for _schema, channel, message in make_reader(f).iter_messages():
                collect(channel, message)
    except Exception:
        # an MCAP still being written (or cut by a crash) has no summary section:
        # read it as a stream up to its last complete chunk
        rows.clear()
        from mcap.records import Channel, Message
        from mcap.stream_reader import StreamReader
        channels = {}
        with open(mcap_path, "rb") as f:
            try:
                for record in StreamReader(f, skip_magic=False).records:
                    if isinstance(record, Channel):
                        channels[record.id] = record
                    elif isinstance(record, Message) and record.channel_id in channels:
                        collect(channels[record.channel_id], record)
            except Exception:
                pass  # the truncated tail after the last flush
    signals = {}
    for inst, msgs in rows.items():
        fields = {"t": np.array([m["t"] for m in msgs])}
        for key in msgs[0]:
            if key == "t":
                continue
            fields[key] = np.array([m.get(key) for m in msgs], dtype=float)
        signals[inst] = fields
    return signals
