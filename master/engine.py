"""The master algorithm: initialise by the FMI state machine, then step every
instance at its own rate on the union schedule of integer ticks.

Exchange semantics (documented for users in docs/master.md):

* Zero-order hold: an input keeps the last value it was given.
* Each instance's outputs are kept twice -- the current values (valid at
  ``t_cur``) and the previous ones (valid at ``t_prev``).
* **Gauss--Seidel** (default): instances due at tick t step in the dependency
  order; one stepping over [t, t+h] reads each source's current outputs if they
  are valid at or before t+h, otherwise the previous ones. So a consumer sees
  what its sources computed earlier in the same tick, but never values from
  beyond the end of its own step.
* **Jacobi**: every instance stepping over [t, t+h] reads source values valid at
  or before t; the order within a tick does not matter.

Two snapshots suffice: a source that stepped at this tick stepped from t, so its
previous values are valid at t.

Concurrent steps: an instance that runs in a process of its own (``isolate``)
is *launched* -- its inputs set and its doStep sent -- and the master goes on
with the other instances; its outputs are collected (:meth:`Master.settle`) at
the first point where the sequential schedule would read them: a consumer's
transfer that takes its current values, its own next step, an observer reading
it, the image import, the end of the tick its step ends at. Nothing else calls
that FMU in between, so it computes exactly what it would have computed
sequentially, and everyone reads it at the same point of the schedule: the
numbers do not depend on when the other process finishes (docs/master.md).
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import numpy as np

from .errors import FmuCallError, FmuTerminated, ProxopsError
from .system import Node, System
from .ticks import TICKS_PER_SECOND, to_seconds


@dataclass
class RunResult:
    stop_ticks: int
    completed: bool
    wall_time_s: float
    warnings: list = field(default_factory=list)
    shown_warnings: list = field(default_factory=list)  # already printed during the run
    error: ProxopsError | None = None
    steps: dict = field(default_factory=dict)  # with timing: time inside each FMU, step counts


class Master:
    def __init__(self, system: System, recorder=None, progress=None, observers=(), timing=False):
        self.system = system
        self.timing = timing
        # wall time per instance inside its FMU calls (set inputs, doStep, get outputs)
        self.fmu_time_s = {name: 0.0 for name in system.nodes}
        self.step_count = {name: 0 for name in system.nodes}
        self.scenario = system.scenario
        self.recorder = recorder
        self.progress = progress
        self.observers = list(observers)  # callables(t_ticks, master) after each tick
        self.warnings = []
        self.shown_warnings = []
        self._nan_warned = set()
        self.t = self.scenario.start_ticks
        self._record_every = self.scenario.record_interval_ticks
        self._in_flight = []  # nodes launched whose outputs are not collected yet

    # -- initialisation -----------------------------------------------------
    def initialize(self):
        sc, sys_ = self.scenario, self.system
        t0, t1 = to_seconds(sc.start_ticks), to_seconds(sc.stop_ticks)
        for name in sys_.order:
            node = sys_.nodes[name]
            node.instance.instantiate()
        sys_.build_buffers(record_all_outputs=self.recorder is not None)
        for name in sys_.order:
            node = sys_.nodes[name]
            inst = node.instance
            inst.setup(t0, t1)
            values = dict(node.spec.parameters)
            values = {node.spec.map.get(k, k): v for k, v in values.items()}
            values.update(node.side_values)   # the run's own values (e.g. its image folder)
            if "seed" in inst.fmu.variables and "seed" not in values and \
                    inst.fmu.variables["seed"].causality == "parameter":
                values["seed"] = sc.instance_seed(name)
            inst.set_start_values(values)
        logged_before_init = {}
        for name in sys_.order:
            logged_before_init[name] = sys_.nodes[name].instance.n_logged
            sys_.nodes[name].instance.enter_initialization()
        # propagate connected outputs to inputs until they settle (bounded)
        for _ in range(max(1, sc.loop_max_iterations)):
            changed = False
            for name in sys_.order:
                node = sys_.nodes[name]
                self._transfer(node, limit=None)
                before = [blk.raw.copy() for blk in node.outputs]
                self._get_outputs(node, init=True)
                changed |= any(not np.array_equal(b, blk.raw) for b, blk in zip(before, node.outputs))
            if not changed:
                break
        # leave initialisation in order, so each instance's time-zero outputs are
        # computed from its sources' time-zero outputs
        for name in sys_.order:
            node = sys_.nodes[name]
            self._transfer(node, limit=None)
            node.instance.exit_initialization()
            self._get_outputs(node)
            node.instance.raise_on_logged_error("initialisation", logged_before_init[name],
                                                to_seconds(sc.start_ticks))
            node.t_cur = node.t_prev = sc.start_ticks
            for p, blk in zip(node.prev, node.outputs):
                p[:] = blk.raw
            node.next_due = sc.start_ticks
        if sys_.loops:
            self._iterate_loops()
        if self.recorder is not None:
            for name in sys_.order:
                self.recorder.record(sys_.nodes[name], sc.start_ticks)
        self._last_record = {name: sc.start_ticks for name in sys_.order}

    # -- data movement ------------------------------------------------------
    def _transfer(self, node: Node, limit):
        """Set the node's inputs from its sources (limit: latest valid tick, None = current)."""
        for blk in node.inputs:
            raw = blk.raw
            for feed in node.feeds[id(blk)]:
                src = feed.src_node
                if limit is None or src.t_cur <= limit:
                    if src.in_flight is not None:
                        self.settle(src)
                    values = feed.src_block.raw
                else:
                    values = feed.src_prev
                v = values[feed.src_index]
                if feed.lookup is not None:  # SSP mapping transformations
                    v = feed.lookup(v)
                if feed.factor is not None:
                    v = v * feed.factor + feed.offset
                raw[feed.dst_index] = v
            node.instance._call("set inputs", blk.set, time_s=node.instance.time_s)

    def _get_outputs(self, node: Node, init=False):
        inst = node.instance
        for blk in node.outputs:
            inst._call("get outputs", blk.get, time_s=inst.time_s)
            # one dot product with zeros is NaN iff some value is NaN or ±Inf: a
            # single cheap call instead of isfinite + all on every step
            if blk.kind == "real" and not init and blk.zeros is not None and \
                    blk.raw.dot(blk.zeros) != 0.0:
                self._non_finite(node, blk)

    def _non_finite(self, node, blk):
        bad = [blk.elements[k].name for k in range(len(blk.elements))
               if not np.isfinite(blk.raw[blk.index[k]])]
        msg = f"output is {blk.raw[blk.index[[e.name for e in blk.elements].index(bad[0])]]}"
        if self.scenario.nan_policy == "error":
            raise FmuCallError(msg, instance=node.name, variable=bad[0], time_s=node.instance.time_s,
                               hint="set nan_policy = \"warn\" in [scenario] to continue")
        key = (node.name, bad[0])
        if key not in self._nan_warned:
            self._nan_warned.add(key)
            self.warnings.append(f"instance '{node.name}', variable '{bad[0]}': {msg} "
                                 f"at t = {node.instance.time_s:.9g} s")

    def _iterate_loops(self):
        """Fixed-point iteration over instances in algebraic loops (opt-in): set
        inputs and re-read outputs, without stepping, until they settle."""
        sc = self.scenario
        members = [n for n in self.system.order if any(n in loop for loop in self.system.loops)]
        for _ in range(sc.loop_max_iterations):
            delta = 0.0
            for name in members:
                node = self.system.nodes[name]
                self._transfer(node, limit=None)
                before = [blk.raw.copy() for blk in node.outputs]
                self._get_outputs(node)
                for b, blk in zip(before, node.outputs):
                    if blk.kind == "real" and len(b):
                        delta = max(delta, float(np.max(np.abs(b - blk.raw))))
                    elif not np.array_equal(b, blk.raw):
                        delta = max(delta, 1.0)
            if delta <= sc.loop_tolerance:
                return
        raise FmuCallError(f"algebraic loop did not converge in {sc.loop_max_iterations} "
                           f"iterations (last change {delta:.3g})", instance=members[0],
                           time_s=to_seconds(self.t))

    # -- stepping -----------------------------------------------------------
    def _concurrent(self, node) -> bool:
        """Whether the node's steps are launched and collected later: its FMU runs in
        a process of its own and no algebraic loop iterates over it."""
        return bool(getattr(node.instance, "isolated", False)) and not self.system.loops

    def step_until(self, stop_ticks: int):
        sc, sys_ = self.scenario, self.system
        order = [sys_.nodes[n] for n in sys_.order]
        concurrent = {id(n) for n in order if self._concurrent(n)}
        jacobi = sc.ordering == "jacobi"
        rec = self.recorder
        every = self._record_every
        last_rec = self._last_record
        observers = self.observers
        loops = bool(sys_.loops)
        timing = self.timing
        clock = _time.perf_counter
        fmu_time, counts = self.fmu_time_s, self.step_count
        in_flight = self._in_flight
        t = self.t
        try:
            while t < stop_ticks:
                for node in order:
                    if node.next_due != t:
                        continue
                    if node.in_flight is not None:
                        self.settle(node)
                    inst = node.instance
                    h = min(inst.step_ticks, stop_ticks - t)
                    end = t + h
                    recording = rec is not None and (every is None or end - last_rec[node.name] >= every
                                                     or end == stop_ticks)
                    if recording:
                        last_rec[node.name] = end
                    if timing:
                        c0 = clock()
                    self._transfer(node, t if jacobi else end)
                    if id(node) in concurrent:
                        for p, blk in zip(node.prev, node.outputs):
                            p[:] = blk.raw
                        inst.begin_step(t / TICKS_PER_SECOND, h / TICKS_PER_SECOND, node.outputs)
                        mark = rec.arrivals if rec is not None else 0
                        node.in_flight = (t, end, rec.reserve() if recording else None, mark)
                        in_flight.append(node)
                    else:
                        inst.do_step(t / TICKS_PER_SECOND, h / TICKS_PER_SECOND)
                        for p, blk in zip(node.prev, node.outputs):
                            p[:] = blk.raw
                        self._get_outputs(node)
                    if timing:
                        fmu_time[node.name] += clock() - c0
                        counts[node.name] += 1
                    node.t_prev, node.t_cur = node.t_cur, end
                    node.next_due = end
                    if recording and node.in_flight is None:
                        rec.record(node, end)
                if loops:
                    self._iterate_loops()
                t = min(node.next_due for node in order)
                self.t = t
                if in_flight:  # outputs current from now on are collected, for observers and the log
                    for node in [n for n in in_flight if n.t_cur <= t]:
                        self.settle(node)
                for obs in observers:
                    obs(t, self)
                if self.progress is not None:
                    self.progress(t)
            self.settle_all()
        except ProxopsError:
            self.settle_all(quiet=True)  # what the others computed is kept, as sequentially
            raise

    def settle(self, node):
        """Collect the outputs of the node's launched step (waiting for its process
        if it is not done), check them and record them in the slot kept for them."""
        start, end, slot, mark = node.in_flight
        node.in_flight = None
        self._in_flight.remove(node)
        c0 = _time.perf_counter() if self.timing else 0.0
        try:
            node.instance.finish_step()
            self._get_outputs(node)
        except ProxopsError:
            # as if it had failed at its launch: the run reached the start of that step,
            # and the log keeps what was recorded before it
            self.t = min(self.t, start)
            if self.recorder is not None:
                self.recorder.discard_from(mark)
            raise
        if self.timing:
            self.fmu_time_s[node.name] += _time.perf_counter() - c0
        if slot is not None:
            self.recorder.record(node, end, slot=slot)

    def in_flight_since(self):
        """The earliest start tick of a launched step not yet collected (None: none):
        the recorder writes nothing from there on until it is (a failure found at
        collection must leave the log a sequential run would)."""
        return min((n.in_flight[0] for n in self._in_flight), default=None)

    def settle_all(self, quiet=False):
        for node in list(self._in_flight):
            try:
                self.settle(node)
            except ProxopsError:
                if not quiet:  # quiet: after another failure, which is the one reported
                    raise

    def terminate(self):
        for name in self.system.order:
            self.system.nodes[name].instance.terminate()


def run(system: System, recorder=None, progress=None, observers=(), timing=False) -> RunResult:
    """Initialise and run to the stop time. Errors stop the run; what was recorded
    stays readable (the recorder is closed in every case)."""
    master = Master(system, recorder, progress, observers, timing=timing)
    wall0 = _time.perf_counter()
    error = None
    phases = {}
    try:
        master.initialize()
        phases["init_s"] = _time.perf_counter() - wall0
        for obs in observers:  # e.g. the initial 3-D frames and the scene
            begin = getattr(obs, "start", None)
            if begin is not None:
                begin(master)
        master.step_until(system.scenario.stop_ticks)
        phases["stepping_s"] = _time.perf_counter() - wall0 - phases["init_s"]
        master.terminate()
    except FmuTerminated as exc:  # the FMU ended the simulation: a clean end, with a warning
        master.warnings.append(str(exc))
        master.terminate()
    except ProxopsError as exc:
        error = exc
    finally:
        for obs in observers:  # e.g. the last images into the log
            finish = getattr(obs, "finish", None)
            if finish is not None:
                finish(master)
        if recorder is not None:
            recorder.close()
        system.close()
    result = RunResult(stop_ticks=master.t, completed=error is None,
                       wall_time_s=_time.perf_counter() - wall0,
                       warnings=master.warnings + system.warnings,
                       shown_warnings=list(master.shown_warnings), error=error)
    if timing:
        result.steps = {"fmu_time_s": dict(master.fmu_time_s), "steps": dict(master.step_count),
                        **phases}
    return result
