"""Things the master does *during* a run besides stepping, as observers called
after every tick: on-line requirement checks, 3-D frames and images for the
MCAP log. All are declared in the scenario; none knows what a spacecraft is.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import foxglove as fg
from .errors import FmuCallError, ScenarioError
from .expressions import Expression
from .report import narrowed_window
from .ticks import TICKS_PER_SECOND, to_ticks


def _value(raw, i, scale) -> float:
    """One value; converted to the contract's unit where the FMU's differs (only
    then: the identity is not applied, so -0.0 stays -0.0)."""
    v = float(raw[i])
    return v if scale is None else v * scale[0] + scale[1]


class CurrentValues:
    """Output values of the running system, addressed like recorded signals
    (contract names, in the contract's units: the System's record_scale).

    ``held``: the values as the log holds them at the master's time t -- an
    instance that has already stepped past t counts with its outputs from before
    that step (the zero-order hold of report.SignalSet); else its latest outputs."""

    def __init__(self, master, held=False):
        self._master = master if held else None
        self._settle = master.settle
        self._index = {}
        for name, node in master.system.nodes.items():
            scale = getattr(node, "record_scale", None) or {}
            before = {id(blk): p for blk, p in zip(node.outputs, node.prev)}
            for elname, blk, idx in node.recorded:
                base, k = elname, None
                if elname.endswith("]") and "[" in elname:
                    b, i = elname[:-1].rsplit("[", 1)
                    if i.isdigit():
                        base, k = b, int(i) - 1
                self._index.setdefault((name, base), []).append(
                    (k, node, blk.raw, before.get(id(blk)), idx, scale.get(elname)))

    def _raw(self, node, now, before):
        if self._master is not None and before is not None and node.t_cur > self._master.t:
            return before
        if node.in_flight is not None:  # a step still computed in its own process
            self._settle(node)
        return now

    def get(self, ref):
        inst, field, idx = ref
        items = self._index.get((inst, field))
        if items is None:
            raise KeyError(f"{inst}.{field}")
        if idx is not None:
            items = [it for it in items if it[0] == idx]
        values = [_value(self._raw(node, now, before), i, sc) for _, node, now, before, i, sc in items]
        if idx is not None:
            return np.array([[values[0]]])
        if items[0][0] is None:
            return np.array([values[0]])
        return np.array([values])

    def values(self, expr: Expression):
        return {ref: self.get(ref) for ref in expr.refs}


@dataclass
class LiveVerdict:
    """What the on-line check of one ``signal`` requirement saw over its window:
    the extreme value (the larger for a ``max`` limit, else the smaller), the
    first failure, and when the ``from_first``/``until_first`` events happened
    (None: not yet). The report takes it as the requirement's result."""
    reduce: str
    value: float | None = None
    t_value: float | None = None
    first_failure: tuple[float, float] | None = None   # (t in s, value)
    opened_s: float | None = None
    closed_s: float | None = None


class OnlineChecks:
    """Evaluates ``[[requirements]]`` that have a ``signal`` at every tick of the run,
    with the values the master holds then, over their window (``window``,
    ``from_first``, ``until_first``, as the report reads them); warns the first
    time each one fails, and keeps the extreme value (``verdicts``), which the
    report uses instead of re-reading the log. A requirement whose signals a unit
    lacks is left to the report (it says "not available")."""

    def __init__(self, specs, warn=print):
        self.specs = [s for s in specs if "signal" in s and s.get("online", True)]
        where = [f"[[requirements]] {s.get('name')}" for s in self.specs]
        self.exprs = [Expression(s["signal"], w) for s, w in zip(self.specs, where)]
        self.events = [{k: Expression(s[k], w) for k in ("from_first", "until_first") if k in s}
                       for s, w in zip(self.specs, where)]
        self.verdicts = {s["name"]: LiveVerdict("min" if "min" in s and "max" not in s else "max")
                         for s in self.specs}
        self.warn = warn
        self._values = None

    def start(self, master):
        self(master.t, master)   # the initial state is part of the window, as in the log

    def _now(self, expr) -> float:
        return float(np.ravel(expr.evaluate(self._values.values(expr)))[0])

    def __call__(self, t_ticks, master):
        if not self.specs:
            return
        if self._values is None:
            self._values = CurrentValues(master, held=True)
        t_s = t_ticks / TICKS_PER_SECOND
        for spec, expr, events in zip(self.specs, self.exprs, self.events):
            verdict = self.verdicts.get(spec["name"])
            if verdict is None:
                continue
            try:
                self._check(t_s, spec, expr, events, verdict, master)
            except KeyError:   # a signal no unit of this run gives: the report says so
                del self.verdicts[spec["name"]]

    def _check(self, t_s, spec, expr, events, verdict, master):
        if "from_first" in events and verdict.opened_s is None and self._now(events["from_first"]) > 0.5:
            verdict.opened_s = t_s
        if "until_first" in events and verdict.closed_s is None and self._now(events["until_first"]) > 0.5:
            verdict.closed_s = t_s
        lo, hi = narrowed_window(spec, {"from_first": verdict.opened_s,
                                        "until_first": verdict.closed_s})
        if not lo <= t_s <= hi:
            return
        v = self._now(expr)
        if np.isnan(v):
            return
        if verdict.value is None or (v > verdict.value if verdict.reduce == "max" else v < verdict.value):
            verdict.value, verdict.t_value = v, t_s
        bad = ("max" in spec and v > spec["max"]) or ("min" in spec and v < spec["min"])
        if bad and verdict.first_failure is None:
            verdict.first_failure = (t_s, v)
            msg = f"requirement '{spec['name']}' fails at t = {t_s:.3f} s (value {v:.4g})"
            master.warnings.append(msg)
            master.shown_warnings.append(msg)
            self.warn(f"warning: {msg}")


class TransformPublisher:
    """Writes ``[[transforms]]`` (parent, child, translation, rotation signals) as
    foxglove.FrameTransforms on /tf, so Foxglove's 3-D panel shows the bodies.

    The frames are written on the record grid (start + k * interval, the times the
    signals are recorded at), starting with the initial state; ``extra`` are more
    sources of frames (callables of the current values, e.g. the scene's
    kinematic chains and sensor mounts), merged into the same message."""

    def __init__(self, specs, recorder, interval_s=0.1, extra=()):
        self.specs = specs
        self.recorder = recorder
        self.every = to_ticks(interval_s)
        self.extra = list(extra)
        self._next = None
        self._values = None
        self._exprs = [(s["parent"], s["child"], Expression(s["translation"], "[[transforms]]"),
                        Expression(s["rotation"], "[[transforms]]")) for s in specs]

    def start(self, master):
        self._publish(master.t, master)

    def _usable(self, master):
        """Transforms whose signals the running units give: one reading an optional
        port its unit lacks is left out; one naming a signal nobody records is refused."""
        missing = getattr(master.system, "unavailable", {})
        keep = []
        for parent, child, tr, rot in self._exprs:
            refs = [(i, f) for i, f, _ in tr.refs + rot.refs]
            if any(ref in missing for ref in refs):
                continue
            for inst, fld in refs:
                if (inst, fld) not in self._values._index:
                    raise ScenarioError(f"[[transforms]] {child}: '{inst}.{fld}' is not a recorded "
                                        "output", file=master.system.scenario.path, instance=inst,
                                        variable=fld)
            keep.append((parent, child, tr, rot))
        self._exprs = keep

    def __call__(self, t_ticks, master):
        if self._next is None or t_ticks < self._next:
            return
        self._publish(t_ticks, master)

    def _publish(self, t_ticks, master):
        if not (self.specs or self.extra) or self.recorder is None:
            return
        if self._next is None:
            self._grid0 = t_ticks
        k = (t_ticks - self._grid0) // self.every + 1
        self._next = self._grid0 + k * self.every
        if self._values is None:
            self._values = CurrentValues(master)
            self._usable(master)
        frames = []
        for parent, child, tr, rot in self._exprs:
            r = np.ravel(tr.evaluate(self._values.values(tr)))
            q = np.ravel(rot.evaluate(self._values.values(rot)))
            frames.append((parent, child, r, q))
        for source in self.extra:
            frames.extend(source(self._values))
        self.recorder.transforms(t_ticks, frames)


IMAGE_FOLDER = "image_folder"   # the side channel of proxops.contract.SIDE_CHANNELS


def give_image_folder(specs, system, folder: Path) -> list[str]:
    """Name ``folder`` (the run's own) to every ``[[images]]`` instance through its
    contract's image_folder side channel; returns the instances that write images
    (one whose unit lacks the optional channel writes none: an info line says so)."""
    writers = []
    for spec in specs:
        inst = spec["instance"]
        if system.set_side_channel(inst, IMAGE_FOLDER, str(folder), "[[images]]"):
            writers.append(inst)
        else:
            system._note(f"[[images]] {inst}: its unit writes no images; none recorded")
    return writers


ANNOTATIONS_SUFFIX = ".annotations.json"


class ImageImporter:
    """Moves the images FMUs wrote into their image folder
    (``<dir>/<instance>_<t_ns>.<ext>``) into the MCAP as foxglove.CompressedImage,
    topic ``/<instance>/image``, and the annotations written next to them
    (``<instance>_<t_ns>.annotations.json``: foxglove.ImageAnnotations in JSON
    without timestamps, see foxglove.image_annotations) as that message on
    ``/<instance>/annotations``, stamped with the image's time (the message has no
    frame: an image panel pairs it with the image by time)."""

    def __init__(self, specs, recorder, frame_dir: Path, interval_s=1.0, keep_files=False):
        self.by_instance = {s["instance"]: s for s in specs}
        self.recorder = recorder
        self.dir = Path(frame_dir)
        self.every = to_ticks(interval_s)
        self._next = 0
        self.keep = keep_files

    def finish(self, master):
        self(master.t, master, final=True)

    def __call__(self, t_ticks, master, final=False):
        if not self.by_instance or self.recorder is None or (t_ticks < self._next and not final):
            return
        self._next = t_ticks + self.every
        if not self.dir.is_dir():
            return
        # a writer's images from its latest step wait for the next import: that step
        # may still be computed in the writer's own process (engine.Master.settle), so
        # an import takes the same images whether steps run concurrently or not
        nodes = master.system.nodes
        latest = {inst: nodes[inst].t_prev for inst in self.by_instance if inst in nodes}
        found = []
        for p in self.dir.iterdir():
            note = p.name.endswith(ANNOTATIONS_SUFFIX)
            stem, _, t_ns = (p.name[:-len(ANNOTATIONS_SUFFIX)] if note else p.stem).rpartition("_")
            if stem in self.by_instance and t_ns.isdigit() and \
                    (final or int(t_ns) < latest.get(stem, t_ticks + 1)):
                found.append((int(t_ns), stem, note, p))
        for t_ns, inst, note, p in sorted(found):
            spec = self.by_instance[inst]
            if note:
                self._annotations(p, t_ns, inst)
            else:
                fmt = "jpeg" if p.suffix.lower() in (".jpg", ".jpeg") else p.suffix.lstrip(".").lower()
                self.recorder.image(spec.get("topic", f"/{inst}/image"), t_ns, p.read_bytes(), fmt,
                                    spec.get("frame_id", inst))
            if not self.keep:
                os.remove(p)

    def _annotations(self, path, t_ns, inst):
        try:
            msg = fg.image_annotations(t_ns, json.loads(path.read_text()))
        except ValueError as exc:  # json's errors are ValueErrors too
            raise FmuCallError(f"its image annotations cannot be read: {exc}", file=path.name,
                               instance=inst, time_s=t_ns / TICKS_PER_SECOND) from None
        self.recorder.message(f"/{inst}/annotations", t_ns, msg)
