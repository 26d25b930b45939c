"""Cost and identity of the GNC units on recorded inputs (a bench helper, not a test).

    python -m proxops.units.guidance.tests.gnc_replay record CALLS.pkl sc2-leo --stop-time 20
    python -m proxops.units.guidance.tests.gnc_replay replay CALLS.pkl [--units guidance,control]
                                                         [--repeat 3] [--profile UNIT]

``record`` runs a scenario in this process (``proxops run`` with its arguments)
and keeps every setup/initial/step call of the guidance, navigation and control
slaves: the parameters, the inputs and the outputs. ``replay`` drives a fresh
slave of each unit through the same calls with the code as it is now, compares
every output with the recorded one bit for bit and prints the thread CPU time
per step (best of ``--repeat``; CPU time, not wall time, so that the other jobs
of a loaded machine count less). Record once before an optimisation, replay
after it: "mismatches 0" is the unit's part of the proof that a run's numbers
did not move (``proxops diff`` of two runs is the whole proof).
"""
from __future__ import annotations

import argparse
import copy
import cProfile
import os
import pickle
import pstats
import sys
import time
import types

import numpy as np

SLOTS = ("guidance", "navigation", "control")


def _slave_classes() -> dict:
    from proxops.units.control.slave import ControlSlave
    from proxops.units.guidance.slave import GuidanceSlave
    from proxops.units.navigation.slave import NavigationSlave
    return {"guidance": GuidanceSlave, "navigation": NavigationSlave, "control": ControlSlave}


def _copy(values: dict) -> dict:
    return {k: (np.array(v, copy=True) if isinstance(v, np.ndarray) else copy.deepcopy(v))
            for k, v in values.items()}


def record(path: str, run_args: list[str]) -> int:
    """Run ``proxops run RUN_ARGS`` in this process, keeping the GNC slaves' calls."""
    from proxops.master.cli import main

    calls = {slot: [] for slot in SLOTS}

    def wrap(cls):
        setup, initial, step = cls.setup, cls.initial, cls.step
        log = calls[cls.slot]

        def setup_(self, p):
            log.append(("setup", copy.deepcopy(vars(p))))
            return setup(self, p)

        def initial_(self, t, u):
            u_in = _copy(u)
            out = initial(self, t, u)
            log.append(("initial", t, u_in, _copy(out)))
            return out

        def step_(self, t, dt, u):
            u_in = _copy(u)
            out = step(self, t, dt, u)
            log.append(("step", t, dt, u_in, _copy(out)))
            return out

        cls.setup, cls.initial, cls.step = setup_, initial_, step_

    for cls in _slave_classes().values():
        wrap(cls)
    code = main(["run", *run_args, "--no-isolate"])
    with open(path, "wb") as f:
        pickle.dump(calls, f)
    print(f"{path}: " + ", ".join(f"{s} {sum(c[0] == 'step' for c in calls[s])} steps" for s in SLOTS))
    return code


def _same(a: dict, b: dict) -> bool:
    if a.keys() != b.keys():
        return False
    for k in a:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        if x.shape != y.shape:
            return False
        if x.dtype.kind == "f" or y.dtype.kind == "f":
            if x.astype(float).tobytes() != y.astype(float).tobytes():
                return False
        elif not np.array_equal(x, y):
            return False
    return True


def replay(slot: str, calls: list, profile: cProfile.Profile | None = None):
    """(steps, CPU seconds in step(), mismatching calls, first mismatch)."""
    slave = object.__new__(_slave_classes()[slot])   # no FMI plumbing: the model alone
    slave.warn = slave.info = lambda msg: None
    slave.instance_name = slot
    n, cpu, bad, first = 0, 0.0, 0, None
    for call in calls:
        if call[0] == "setup":
            slave.setup(types.SimpleNamespace(**copy.deepcopy(call[1])))
            continue
        if call[0] == "initial":
            out, want, where = slave.initial(call[1], _copy(call[2])), call[3], ("initial", call[1])
        else:
            u = _copy(call[3])
            if profile:
                profile.enable()
            c0 = time.thread_time()
            out = slave.step(call[1], call[2], u)
            cpu += time.thread_time() - c0
            if profile:
                profile.disable()
            n += 1
            want, where = call[4], ("step", call[1])
        if not _same(out, want):
            bad += 1
            if first is None:
                first = (*where, [k for k in out if not _same({k: out[k]}, {k: want.get(k)})][:4])
    return n, cpu, bad, first


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="gnc_replay", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record", help="run a scenario and keep the GNC slaves' calls")
    r.add_argument("path")
    r.add_argument("run_args", nargs=argparse.REMAINDER, help="arguments of proxops run")
    p = sub.add_parser("replay", help="replay recorded calls: identity and CPU per step")
    p.add_argument("path")
    p.add_argument("--units", default=",".join(SLOTS))
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--profile", metavar="UNIT", help="print a cProfile of one more replay of UNIT")
    a = ap.parse_args(argv)
    if a.cmd == "record":
        code = record(a.path, a.run_args)
        sys.stdout.flush()
        os._exit(code)  # as the proxops entry point: no interpreter teardown of the FMU libraries
    with open(a.path, "rb") as f:
        calls = pickle.load(f)
    failed = False
    for slot in a.units.split(","):
        runs = [replay(slot, calls[slot]) for _ in range(max(1, a.repeat))]
        n, _, bad, first = runs[0]
        us = min(run[1] for run in runs) / max(n, 1) * 1e6
        print(f"{slot:10s} {n} steps  {us:8.1f} us/step CPU (best of {len(runs)})  "
              f"mismatches {bad}{'' if first is None else f' (first: {first})'}")
        failed |= bad > 0
    if a.profile:
        prof = cProfile.Profile()
        replay(a.profile, calls[a.profile], prof)
        pstats.Stats(prof).sort_stats("cumulative").print_stats(40)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
