"""The shipped Foxglove layout (docs/foxglove-layout.json) fits the runs: every topic
and field it names is in a run's MCAP, and its User Script, compiled and run on
the recorded messages as Foxglove runs it, gives the scenario's own error
definitions (the [[plots]] expressions the report uses)."""
import importlib.util
import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
JS = Path(__file__).resolve().parent / "js"


def _generator():
    spec = importlib.util.spec_from_file_location("make_foxglove_layout",
                                                  ROOT / "docs" / "make_foxglove_layout.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _schemas(mcap_path):
    """{topic: (message encoding, set of JSON field names or None)}."""
    from mcap.reader import make_reader

    with open(mcap_path, "rb") as f:
        summary = make_reader(f).get_summary()
    out = {}
    for ch in summary.channels.values():
        schema = summary.schemas[ch.schema_id]
        fields = set(json.loads(schema.data)["properties"]) if schema.encoding == "jsonschema" else None
        out[ch.topic] = (ch.message_encoding, fields)
    return out


def test_layout_file_is_what_the_generator_writes():
    gen = _generator()
    assert (ROOT / "docs" / "foxglove-layout.json").read_text() == gen.text()


def test_every_topic_and_field_of_the_layout_is_recorded(short_run):
    gen = _generator()
    layout = json.loads((ROOT / "docs" / "foxglove-layout.json").read_text())
    schemas = _schemas(short_run / "run.mcap")
    for panel_id, cfg in layout["configById"].items():
        mode = cfg.get("imageMode", {})
        for key in ("imageTopic", "calibrationTopic"):
            if key in mode:
                assert schemas[mode[key]][0] == "protobuf", (panel_id, mode[key])
        for topic in mode.get("annotations", {}):
            assert schemas[topic][0] == "protobuf", (panel_id, topic)
        for topic in cfg.get("topics", {}):
            assert topic in schemas, (panel_id, topic)
        for path in cfg.get("paths", []):
            topic, field = path["value"].split(".", 1)
            if topic == gen.ERRORS_TOPIC:
                assert field in gen.ERRORS, path
            else:
                assert field in schemas[topic][1], path
    for topic, field in gen.SCRIPT_FIELDS:
        assert field in schemas[topic][1], (topic, field)
    panels = set(layout["configById"])

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert set(leaves(layout["layout"])) == panels  # every panel placed, none dangling


def test_the_layouts_user_script_computes_the_scenarios_errors(short_run):
    if shutil.which("node") is None or not (JS / "node_modules" / "typescript").is_dir():
        reason = "node and `npm ci` in tests/foxglove/js are needed (.ci/run installs them)"
        if os.environ.get("CI"):
            pytest.fail(reason)
        pytest.skip(reason)
    from proxops.master.expressions import Expression
    from proxops.master.report import SignalSet, load_signals

    gen = _generator()
    proc = subprocess.run(["node", str(JS / "run_user_script.mjs"), str(ROOT / "docs" / "foxglove-layout.json"),
                           str(short_run / "run.mcap"), "proxops_errors"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    outputs = json.loads(proc.stdout)["outputs"]
    signals = SignalSet(load_signals(short_run / "run.mcap"))
    t_control = signals.signals["control"]["t"]
    assert [o["t"] for o in outputs] == list(t_control)  # one output per controller sample
    for name, (_label, text) in gen.ERRORS.items():
        t, v = signals.evaluate(Expression(text, name), name)
        want = np.interp(t_control, t, v)
        # undefined where both say so (a zero reference quaternion before the first
        # fix: NaN here, null from the script)
        got = np.array([np.nan if o[name] is None else o[name] for o in outputs], dtype=float)
        # angles from acos near 1 carry ~sqrt(machine eps) rad of rounding (1e-6 deg),
        # whatever the order of the sums; everything else agrees to rounding
        atol = 2e-6 if name.endswith("_deg") else 1e-12
        assert np.allclose(got, want, rtol=1e-9, atol=atol, equal_nan=True), name
        assert np.isfinite(got).mean() > 0.5, name  # mostly defined
