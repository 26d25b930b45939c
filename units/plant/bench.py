"""Plant benchmark: time per internal sub-step and per communication step
(100 Hz, 1 ms sub-steps) of a scenario's plant, next to one pinocchio ``aba``
call from Python on its chaser + arm model, as ratios.

    proxops bench plant [--scenario sc2-leo] [--repeat 5]

The plant takes the spacecraft data the scenario gives it (composed by the
master); environment switches at the plant's defaults, then the nominal ones.

Timings are CPU time of this process (``time.process_time``, so other load on
a shared machine does not count), the minimum over repeats. The plant's own
figures run in C loops (no Python per call); the FMU figure goes through
FMPy's FMI 2 ``doStep`` as a master would.
"""
from __future__ import annotations

import argparse
import ctypes as ct
import time

import numpy as np
import pinocchio as pin

from proxops.units.common import arm_model as am
from proxops.units.common.scenario_data import from_scenario
from proxops.units.plant import build, variables
from proxops.units.plant.cmodel import BUILD_DIR, DRIVE_STATES, ORBIT_STATES, DebugPlant, chaser_body, load_library

_dp = ct.POINTER(ct.c_double)


def _per_call(fn, n: int) -> float:
    t0 = time.process_time()
    fn(n)
    return (time.process_time() - t0) / n


def _round_robin(jobs: dict, repeat: int) -> dict:
    """Seconds per call of every job, min over `repeat` interleaved rounds (a
    shared machine slows all jobs of one round alike, so ratios stay fair)."""
    best = {name: np.inf for name in jobs}
    for _ in range(repeat):
        for name, (fn, n) in jobs.items():
            best[name] = min(best[name], _per_call(fn, n))
    return best


def _pinocchio_job(params: dict):
    model = am.build_model(chaser_body(params))
    data = model.createData()
    rng = np.random.default_rng(0)
    q = am.pin_configuration(params["r_C_O0"], params["q_O_C0"], params["q0"])
    v, tau = rng.normal(size=model.nv), rng.normal(size=model.nv)

    def run(n):
        for _ in range(n):
            pin.aba(model, data, q, v, tau)
    return run, 5000


def _plant_jobs(lib, params: dict, integrator: int, tag: str) -> tuple[dict, DebugPlant]:
    plant = DebugPlant(lib, **params, integrator=integrator)
    plant.initialize()
    nq, nv, nb = plant.dims()
    x = plant.state()
    q, v = np.ascontiguousarray(x[:nq]), np.ascontiguousarray(x[nq:nq + nv])
    tau, vdot, xdot = np.zeros(nv), np.zeros(nv), np.zeros(nq + nv + 1 + ORBIT_STATES + DRIVE_STATES)
    ptr = lambda a: a.ctypes.data_as(_dp)  # noqa: E731
    jobs = {
        f"sub_step_{tag}": (lambda n: lib.dbg_integrate(plant.h, n, 0.001), 1000),
        f"comm_step_{tag}": (lambda n: lib.dbg_run(plant.h, n, 0.01), 100),
    }
    if tag == "bs3":
        jobs.update({
            "aba": (lambda n: lib.dbg_aba_repeat(plant.h, n, ptr(q), ptr(v), ptr(tau), ptr(vdot)), 5000),
            "derivative": (lambda n: lib.dbg_derivatives(plant.h, n, ptr(xdot)), 5000),
            "outputs": (lambda n: lib.dbg_outputs(plant.h, n), 1000),
        })
    return jobs, plant


def fmu_comm_step(params: dict, repeat: int) -> float:
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    path = build.build(BUILD_DIR)[0]
    md = read_model_description(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    _set_parameters(fmu, md, params)
    fmu.exitInitializationMode()
    clock = {"t": 0.0}

    def run(n):
        for _ in range(n):
            fmu.doStep(clock["t"], 0.01)
            clock["t"] += 0.01
    best = min(_per_call(run, 100) for _ in range(repeat))
    fmu.terminate()
    fmu.freeInstance()
    return best


def _set_parameters(fmu, md, params: dict) -> None:
    """Scenario parameters (names, vectors as lists) through FMI 2 by scalar name."""
    var = {v.name: v for v in md.modelVariables}
    for name, value in params.items():
        values = np.atleast_1d(value)
        names = [name] if name in var else [f"{name}[{k + 1}]" for k in range(len(values))]
        for scalar, x in zip(names, values):
            v = var[scalar]
            if v.type == "Real":
                fmu.setReal([v.valueReference], [float(x)])
            elif v.type == "Integer":
                fmu.setInteger([v.valueReference], [int(x)])
            else:
                fmu.setBoolean([v.valueReference], [bool(x)])


def main(argv=None, compose=None) -> dict:
    ap = argparse.ArgumentParser(prog="proxops bench plant", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="sc2-leo", help="the plant's spacecraft data are this scenario's")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args(argv)
    params = {k: v for k, v in from_scenario(compose, args.scenario, "plant").items()
              if k in variables.SYSTEM_PARAMETERS}
    lib = load_library()
    jobs = {"pinocchio_aba": _pinocchio_job(params)}
    jobs_bs3, plant = _plant_jobs(lib, params, 1, "bs3")
    jobs_rk4, _ = _plant_jobs(lib, params, 0, "rk4")
    jobs.update(jobs_bs3)
    jobs.update(jobs_rk4)
    # the nominal scenarios' environment: J2, Sun and Moon, SRP, drag
    nominal_env = dict(j2=True, third_body=True, srp=True, drag=True)
    env = DebugPlant(lib, **params, **nominal_env)
    env.initialize()
    jobs["comm_step_env"] = (lambda n: lib.dbg_run(env.h, n, 0.01), 100)
    # and with the harmonic drives (14 more states, same 1 ms sub-steps)
    drives = DebugPlant(lib, **params, **nominal_env, drive_model=1)
    drives.initialize()
    jobs["comm_step_drives"] = (lambda n: lib.dbg_run(drives.h, n, 0.01), 100)
    t = _round_robin(jobs, args.repeat)
    t["fmu_comm_step"] = fmu_comm_step(params, args.repeat)
    aba = t["pinocchio_aba"]
    nq, nv, nb = plant.dims()
    print(f"{args.scenario}: pinocchio aba (13-DoF chaser + arm, one Python call): {aba * 1e6:7.2f} us = 1.00")
    print(f"plant tree: {nb} bodies, {nv} velocities (chaser, arm, slosh, target, panels)")
    rows = [("plant kinematics + ABA (C)", "aba"),
            ("plant state derivative (C)", "derivative"),
            ("sub-step 1 ms, Bogacki-Shampine (default)", "sub_step_bs3"),
            ("sub-step 1 ms, RK4", "sub_step_rk4"),
            ("outputs (frames, IMU, diagnostics, clearance)", "outputs"),
            ("communication step 10 ms, BS3 (C)", "comm_step_bs3"),
            ("  the same with J2, Sun/Moon, SRP, drag on", "comm_step_env"),
            ("  and with the harmonic drives (drive_model 1)", "comm_step_drives"),
            ("communication step 10 ms, RK4 (C)", "comm_step_rk4"),
            ("communication step 10 ms, FMU doStep via FMPy", "fmu_comm_step")]
    for label, key in rows:
        print(f"{label:50s}{t[key] * 1e6:9.2f} us = {t[key] / aba:6.2f} x aba")
    return t

