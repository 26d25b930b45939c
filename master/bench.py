"""``proxops bench master``: the master's own cost per macro step.

Two C FMUs (the demo decay feeding the demo gain, FMI 2.0, 1 ms steps) run for
N macro steps three ways in the same process:

1. a minimal hand-written FMPy loop (doStep, getReal, setReal, doStep, getReal
   through FMPy's public FMU2Slave methods) -- the baseline;
2. the proxops master with recording off;
3. the proxops master recording every step to MCAP.

It prints µs per macro step, the ratios to the baseline and the machine it ran
on. Figures are measurements, never asserted in tests.
"""
from __future__ import annotations

import json
import os
import platform
import tempfile
import time
from pathlib import Path

from . import demo
from .errors import ProxopsError


def _machine() -> dict:
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "platform": platform.platform(),
            "load_average_1min": os.getloadavg()[0]}  # other jobs inflate the wall times


def _fmpy_loop(decay, gain, n_steps: int, h: float) -> float:
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    fmus = []
    for path in (decay, gain):
        md = read_model_description(str(path))
        d = extract(str(path))
        f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=path.stem)
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        vr = {v.name: v.valueReference for v in md.modelVariables}
        fmus.append((f, vr))
    (a, va), (b, vb) = fmus
    ya, ub, yb = [va["y"]], [vb["u"]], [vb["y"]]
    t = 0.0
    t0 = time.perf_counter()
    for k in range(n_steps):
        t = k * h
        a.doStep(t, h)
        y = a.getReal(ya)
        b.setReal(ub, y)
        b.doStep(t, h)
        b.getReal(yb)
    elapsed = time.perf_counter() - t0
    for f, _ in fmus:
        f.terminate()
        f.freeInstance()
    return elapsed / n_steps * 1e6


def _cpu_s(pids=()) -> float:
    """CPU time of this process and of the given children (isolated FMUs' hosts,
    read from /proc): the cost of isolation without the wait for a core, which
    dominates wall times on a loaded machine."""
    total = time.process_time()
    tick = os.sysconf("SC_CLK_TCK")
    for pid in pids:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick  # utime, stime
        except (OSError, IndexError, ValueError):
            pass
    return total


def _master(decay, gain, n_steps: int, h: float, record: bool, isolated=(), cpu=False):
    from .engine import Master
    from .recorder import Recorder
    from .scenario import from_dict
    from .system import System

    with tempfile.TemporaryDirectory() as tmp:
        data = {"scenario": {"name": "bench", "stop_time": n_steps * h},
                "instance": {"a": {"fmu": str(decay), "step": h, "isolate": "a" in isolated},
                             "b": {"fmu": str(gain), "step": h, "isolate": "b" in isolated}},
                "connections": ["a.y -> b.u"]}
        sc = from_dict(data, Path(tmp) / "bench.toml")
        system = System(sc)
        rec = Recorder(tmp) if record else None
        master = Master(system, recorder=rec)
        master.initialize()
        hosts = [n.instance._proc.pid for n in system.nodes.values()
                 if getattr(n.instance, "isolated", False)]
        c0, t0 = _cpu_s(hosts), time.perf_counter()
        master.step_until(sc.stop_ticks)
        elapsed, used = time.perf_counter() - t0, _cpu_s(hosts) - c0
        master.terminate()
        if rec:
            rec.close()
        system.close()
    if cpu:
        return elapsed / n_steps * 1e6, used / n_steps * 1e6
    return elapsed / n_steps * 1e6


def _libcosim(decay, gain, n_steps: int, h: float) -> float:
    """libcosim (Open Simulation Platform) through libcosimpy, same two FMUs."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=int(round(h * 1e9)))
    a = ex.add_local_slave(CosimLocalSlave(fmu_path=str(decay), instance_name="a"))
    b = ex.add_local_slave(CosimLocalSlave(fmu_path=str(gain), instance_name="b"))
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(a)}
    ex.connect_real_variables(a, vr["y"], b, vr["u"])
    ex.step(1)
    t0 = time.perf_counter()
    ex.step(n_steps)
    return (time.perf_counter() - t0) / n_steps * 1e6


def _ecos(decay, gain, n_steps: int, h: float) -> float:
    """ecos (Vico) through ecospy, same two FMUs."""
    from ecospy import EcosSimulation, EcosSimulationStructure

    ss = EcosSimulationStructure()
    ss.add_model("a", str(decay))
    ss.add_model("b", str(gain))
    ss.make_real_connection("a::y", "b::u")
    with EcosSimulation(structure=ss, step_size=h) as sim:
        sim.init()
        sim.step(1)
        t0 = time.perf_counter()
        sim.step(n_steps)
        elapsed = time.perf_counter() - t0
        sim.terminate()
    return elapsed / n_steps * 1e6


def _simulate_fmu_single(decay, n_steps: int, h: float) -> tuple[float, float]:
    """One FMU: FMPy's simulate_fmu vs the proxops master, µs per step each."""
    from fmpy import simulate_fmu

    t0 = time.perf_counter()
    simulate_fmu(str(decay), stop_time=n_steps * h, step_size=h, output_interval=h,
                 output=["y"], fmi_type="CoSimulation")
    fmpy_us = (time.perf_counter() - t0) / n_steps * 1e6
    from .engine import Master
    from .recorder import Recorder
    from .scenario import from_dict
    from .system import System
    with tempfile.TemporaryDirectory() as tmp:
        sc = from_dict({"scenario": {"name": "one", "stop_time": n_steps * h},
                        "instance": {"a": {"fmu": str(decay), "step": h}}}, Path(tmp) / "one.toml")
        system = System(sc)
        rec = Recorder(tmp, formats=("csv",))  # simulate_fmu also keeps every output sample
        t0 = time.perf_counter()
        m = Master(system, recorder=rec)
        m.initialize()
        m.step_until(sc.stop_ticks)
        m.terminate()
        rec.close()
        ours = (time.perf_counter() - t0) / n_steps * 1e6
        system.close()
    return fmpy_us, ours


def _try(fn, *args):
    try:
        return fn(*args), None
    except Exception as exc:  # another tool missing or failing is reported, not fatal
        return None, f"{type(exc).__name__}: {exc}"


def bench_master(n_steps: int = 100_000) -> dict:
    h = 0.001
    others, notes = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        decay = demo.build("decay", "2.0", out_dir=tmp)
        gain = demo.build("gain", "2.0", out_dir=tmp)
        raw = min(_fmpy_loop(decay, gain, n_steps, h) for _ in range(3))
        plain = min(_master(decay, gain, n_steps, h, False) for _ in range(3))
        recorded = min(_master(decay, gain, n_steps, h, True) for _ in range(2))
        # isolate = true: one round trip to the FMU's host process per step and instance
        n_iso = min(n_steps, 20_000)
        iso = {k: min((_master(decay, gain, n_iso, h, False, names, cpu=True) for _ in range(2)),
                      key=lambda wc: wc[0])
               for k, names in (("none", ()), ("one", ("a",)), ("both", ("a", "b")))}
        for name, fn in (("libcosimpy", _libcosim), ("ecospy", _ecos)):
            value, err = _try(fn, decay, gain, n_steps, h)
            if value is None:
                notes[name] = err
            else:
                others[name] = value
        single, err = _try(_simulate_fmu_single, decay, min(n_steps, 20_000), h)
        if err:
            notes["fmpy_simulate_fmu"] = err
    res = {"benchmark": "master overhead, two C FMUs (FMI 2.0), 1 ms macro steps",
           "macro_steps": n_steps, "machine": _machine(),
           "us_per_step": {"fmpy_hand_loop": raw, "proxops_no_recording": plain,
                           "proxops_recording_every_step": recorded,
                           "proxops_one_instance_isolated": iso["one"][0],
                           "proxops_both_instances_isolated": iso["both"][0],
                           **{f"{k}_no_recording": v for k, v in others.items()}},
           "ratio_to_fmpy_loop": {"no_recording": plain / raw, "recording": recorded / raw,
                                  **{k: v / raw for k, v in others.items()}},
           # per step and isolated instance, both FMUs isolated against none
           "isolation_us_per_instance_step": (iso["both"][0] - iso["none"][0]) / 2,
           "isolation_cpu_us_per_instance_step": (iso["both"][1] - iso["none"][1]) / 2,
           "cpu_us_per_step": {"proxops_no_recording": iso["none"][1],
                               "proxops_one_instance_isolated": iso["one"][1],
                               "proxops_both_instances_isolated": iso["both"][1]},
           "unavailable": notes,
           "note": "best of repeated runs in one process; other masters run once"}
    if single:
        res["single_fmu_us_per_step"] = {"fmpy_simulate_fmu": single[0],
                                         "proxops_recording_csv": single[1]}
    return res


def bench_scenario(ref, repeat=3, stop_time=None, sets=(), replaces=(), isolated=()) -> dict:
    """Real-time factor of a scenario and where its wall time goes (median of runs)."""
    import statistics

    from .runner import run_scenario
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeat):
            summary, result = run_scenario(ref, out_dir=Path(tmp) / f"r{k}", timing=True,
                                           overrides={"stop_time": stop_time, "sets": list(sets),
                                                      "replaces": list(replaces),
                                                      "isolated": list(isolated)})
            if result.error is not None:
                raise result.error
            runs.append(summary)
        identical = None
        if repeat >= 2:  # the same scenario and seed twice: the same log, message for message
            from .diff import diff_runs
            identical = diff_runs(Path(tmp) / "r0", Path(tmp) / "r1").same
    tm = [r["timing"] for r in runs]
    med = statistics.median
    names = list(tm[0]["fmu_time_s"])
    stepping = med(t["stepping_s"] for t in tm)
    return {"benchmark": f"scenario {runs[0]['scenario']}", "machine": _machine(),
            "runs": repeat, "sim_time_s": runs[0]["sim_time_s"],
            "wall_time_s": med(r["wall_time_s"] for r in runs),
            "real_time_factor": med(t["real_time_factor"] for t in tm),
            "init_s": med(t["init_s"] for t in tm), "stepping_s": stepping,
            "fmu_time_s": {n: med(t["fmu_time_s"][n] for t in tm) for n in names},
            "steps": dict(tm[0].get("steps", {})),
            "master_and_recording_s": med(t["master_and_recording_s"] for t in tm),
            "master_share_of_stepping": med(t["master_and_recording_s"] / t["stepping_s"] for t in tm),
            "repeat_identical": identical,
            "overrides": {"sets": list(sets), "replaces": list(replaces), "stop_time": stop_time,
                          "isolated": list(isolated)}}


def bench_scaling(ref_fast: str, quick: bool = False, stops=None, intervals=None,
                  n_runs: int = 4) -> dict:
    """How one run's cost grows with simulated time and with the recording rate,
    and a campaign's throughput with 1 and 2 local workers (one scenario)."""
    import shutil

    from . import campaign
    from . import scenario as scenario_mod
    from .engine import run
    from .recorder import Recorder
    from .runner import find_scenario, run_scenario
    from .system import System

    out: dict = {"scenario": scenario_mod.load(find_scenario(ref_fast)).name}
    stops = stops or ([10.0, 20.0, 40.0] if quick else [20.0, 40.0, 85.0])
    intervals = intervals or ([0.1, 0.01] if quick else [1.0, 0.1, 0.01])
    with tempfile.TemporaryDirectory() as tmp:
        rows = []
        for stop in stops:
            s, r = run_scenario(ref_fast, out_dir=Path(tmp) / f"t{stop}", timing=True,
                                overrides={"stop_time": stop})
            rows.append({"sim_time_s": stop, "wall_time_s": s["wall_time_s"],
                         "stepping_s": s["timing"]["stepping_s"]})
        out["cost_vs_sim_time"] = rows
        rows = []
        for interval in intervals:
            sc = scenario_mod.load(find_scenario(ref_fast), {"stop_time": stops[0]})
            sc.record_interval_ticks = int(round(interval * 1e9))
            res = run(System(sc), recorder=Recorder(Path(tmp) / f"r{interval}"), timing=True)
            rows.append({"record_interval_s": interval, "sim_time_s": stops[0],
                         "wall_time_s": res.wall_time_s,
                         "mcap_bytes": (Path(tmp) / f"r{interval}" / "run.mcap").stat().st_size})
        out["cost_vs_recording_interval"] = rows
        throughput = {}
        for workers in (1, 2):
            d = Path(tmp) / f"mc{workers}"
            specs = [campaign.RunSpec(k, f"run_{k}", {"sets": [], "replaces": [], "seed": k},
                                      str(d / f"run_{k}")) for k in range(n_runs)]
            t0 = time.perf_counter()
            results = campaign.run_all(find_scenario(ref_fast).resolve(), specs, workers=workers,
                                       stop_time=stops[0], progress=False)
            wall = time.perf_counter() - t0
            throughput[workers] = {"runs": n_runs, "wall_time_s": wall,
                                   "runs_per_hour": 3600.0 * n_runs / wall,
                                   "failed": sum(not r["ok"] for r in results.values())}
            shutil.rmtree(d, ignore_errors=True)
        out["campaign_throughput"] = throughput
        out["scaling_efficiency_2_workers"] = (throughput[2]["runs_per_hour"]
                                               / (2 * throughput[1]["runs_per_hour"]))
    return out


def declared_benches() -> dict:
    """Scenarios of the catalog that declare ``[analysis.bench]``: {ref: settings}.

    The master names no scenario and no unit: each scenario says which variants
    of itself to time (``variants = {name = [--replace items]}``), how often
    (``repeat``), how far with ``--quick`` (``quick_stop_time``), and whether it
    is the one for the scaling (``scaling = true``) and campaign
    (``campaign = true``) figures (docs/master.md)."""
    from . import scenario as scenario_mod
    from .runner import list_scenarios

    out = {}
    for path in list_scenarios():
        try:
            sc = scenario_mod.load(path)
        except Exception:  # a scenario that does not load is not benchmarked here
            continue
        spec = sc.extra.get("analysis", {}).get("bench")
        if spec is not None:
            out[sc.name] = dict(_bench_settings(spec, path), path=str(path))
    return out


def _bench_settings(spec, path) -> dict:
    from .errors import ScenarioError
    if not isinstance(spec, dict):
        raise ScenarioError("[analysis.bench] must be a table", file=path)
    variants = spec.get("variants", {})
    if not isinstance(variants, dict) or not all(
            isinstance(v, list) and all(isinstance(x, str) for x in v) for v in variants.values()):
        raise ScenarioError("[analysis.bench] variants must map a name to a list of "
                            "--replace items (\"inst=unit\")", file=path)
    return {"variants": variants, "repeat": int(spec.get("repeat", 3)),
            "quick_stop_time": spec.get("quick_stop_time"), "scaling": bool(spec.get("scaling")),
            "campaign": bool(spec.get("campaign")),
            "goals": _goals_settings(spec.get("goals", {}), variants, path)}


_GOAL_KEYS = {"real_time_factor", "master_share", "campaign"}
_CAMPAIGN_GOAL_KEYS = {"runs", "workers", "minutes", "measured_runs"}


def _goals_settings(goals, variants, path) -> dict:
    """``[analysis.bench.goals]``: what `bench all` holds the measurements against
    (docs/master.md, Performance)."""
    from .errors import ScenarioError

    def bad(msg):
        return ScenarioError(f"[analysis.bench.goals] {msg}", file=path)

    def number(value, what):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise bad(f"{what} must be a number > 0, got {value!r}")
        return float(value)

    if not isinstance(goals, dict):
        raise bad("must be a table")
    unknown = sorted(set(goals) - _GOAL_KEYS)
    if unknown:
        raise bad(f"unknown key {unknown[0]!r} (known: {', '.join(sorted(_GOAL_KEYS))})")
    out = {}
    rtf = goals.get("real_time_factor", {})
    if not isinstance(rtf, dict) or any(v not in variants for v in rtf):
        raise bad("real_time_factor must map a declared variant "
                  f"({', '.join(variants) or 'none declared'}) to its least real-time factor")
    out["real_time_factor"] = {v: number(x, f"real_time_factor.{v}") for v, x in rtf.items()}
    if "master_share" in goals:
        out["master_share"] = number(goals["master_share"], "master_share")
    if "campaign" in goals:
        c = goals["campaign"]
        if not isinstance(c, dict) or set(c) - _CAMPAIGN_GOAL_KEYS or "minutes" not in c:
            raise bad("campaign must be { runs = N, workers = K, minutes = M[, measured_runs = n] }")
        runs, workers = int(c.get("runs", 100)), int(c.get("workers", 2))
        out["campaign"] = {"runs": runs, "workers": workers, "minutes": number(c["minutes"], "campaign.minutes"),
                           "measured_runs": int(c.get("measured_runs", 2 * workers))}
    return out


def _pick(declared: dict, flag: str) -> str:
    paths = [t["path"] for t in declared.values() if t[flag]]
    if not paths:
        raise SystemExit(f"error: no scenario declares [analysis.bench] {flag} = true; "
                         f"name one on the command line")
    return paths[0]


def bench_campaign(ref: str | None = None, n_runs: int = 20, workers=(1, 2), variants=None,
                   stop_time=None) -> dict:
    """Runs per hour of an n-run Monte Carlo campaign of ``ref`` (its own
    dispersions, campaign seed 1) with 1 and 2 local workers, for each variant
    (name -> --replace items; default: the scenario's ``[analysis.bench]
    variants``, else the scenario as written). The scaling efficiency is runs/h
    with 2 workers over twice runs/h with 1."""
    from . import campaign
    from . import scenario as scenario_mod
    from .runner import find_scenario

    if ref is None:
        ref = _pick(declared_benches(), "campaign")
    path = find_scenario(ref).resolve()
    sc = scenario_mod.load(path)
    if variants is None:
        spec = sc.extra.get("analysis", {}).get("bench")
        variants = (_bench_settings(spec, path)["variants"] if spec is not None else {}) \
            or {"as_written": []}
    out: dict = {"machine": _machine(), "scenario": ref, "runs": n_runs, "stop_time_s": stop_time,
                 "variants": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for variant, replaces in variants.items():
            rows = {}
            for w in workers:
                d = Path(tmp) / f"{variant}_{w}"
                specs = campaign.monte_carlo_runs(sc, n_runs, 1, d)
                for spec in specs:
                    spec.overrides["replaces"] = list(spec.overrides.get("replaces", [])) + list(replaces)
                t0 = time.perf_counter()
                results = campaign.run_all(path, specs, workers=w, stop_time=stop_time, progress=False)
                wall = time.perf_counter() - t0
                rows[w] = {"wall_time_s": wall, "runs_per_hour": 3600.0 * n_runs / wall,
                           "failed": sum(not r["ok"] for r in results.values())}
            if 1 in rows and 2 in rows:
                rows["scaling_efficiency_2_workers"] = rows[2]["runs_per_hour"] / (2 * rows[1]["runs_per_hour"])
            out["variants"][variant] = rows
    return out


def _print_campaign(res: dict) -> None:
    print(f"campaign benchmark: {res['runs']}-run Monte Carlo of {res['scenario']}"
          + (f", runs cut at {res['stop_time_s']} s" if res["stop_time_s"] else ""))
    _print_machine(res["machine"])
    for variant, rows in res["variants"].items():
        for w, r in rows.items():
            if isinstance(w, int):
                print(f"  {variant:<13} {w} worker(s): {r['runs_per_hour']:6.0f} runs/h "
                      f"(wall {r['wall_time_s']:.0f} s, {r['failed']} failed)")
        if "scaling_efficiency_2_workers" in rows:
            print(f"  {variant:<13} scaling efficiency with 2 workers: "
                  f"{rows['scaling_efficiency_2_workers']:.2f}")


def campaign_estimate(path, runs: int, workers: int, measured_runs: int, stop_time=None) -> dict:
    """How long a ``runs``-run Monte Carlo of the scenario takes with ``workers``
    local workers: ``measured_runs`` of its runs (its dispersions, campaign seed 1)
    timed, and scaled linearly to ``runs`` (and, for runs cut at ``stop_time``, to
    the scenario's stop time)."""
    from . import campaign
    from . import scenario as scenario_mod
    from .ticks import to_seconds

    sc = scenario_mod.load(path)
    full_s = to_seconds(sc.stop_ticks - sc.start_ticks)
    with tempfile.TemporaryDirectory() as tmp:
        specs = campaign.monte_carlo_runs(sc, measured_runs, 1, Path(tmp))
        t0 = time.perf_counter()
        results = campaign.run_all(path, specs, workers=workers, stop_time=stop_time, progress=False)
        wall = time.perf_counter() - t0
    scale = full_s / stop_time if stop_time else 1.0
    return {"runs": runs, "workers": workers, "measured_runs": measured_runs,
            "stop_time_s": stop_time, "wall_time_s": wall,
            "run_wall_time_s": sorted(r["wall_time_s"] for r in results.values()),
            "failed": sum(not r["ok"] for r in results.values()),
            "estimate_minutes": wall * runs / measured_runs * scale / 60.0,
            "scaled_from_stop_time": stop_time is not None}


def _top_units(r: dict, n: int = 3) -> str:
    """The largest shares of stepping in a scenario measurement: the reason for a miss."""
    top = sorted(r["fmu_time_s"].items(), key=lambda kv: -kv[1])[:n]
    return "top of the profile: " + ", ".join(
        f"{name} {100 * sec / r['stepping_s']:.0f} %" for name, sec in top)


def goals_table(res: dict, declared: dict) -> list[dict]:
    """Each goal a scenario declares ([analysis.bench.goals]) against what
    ``res`` (bench_all's measurements) holds: figure, measured, goal, met, and
    for a miss its measured reason. A figure that was not measured is a miss
    saying so."""
    rows = []

    def row(figure, measured, goal, met, reason=""):
        rows.append({"figure": figure, "measured": measured, "goal": goal, "met": bool(met),
                     "reason": "" if met else reason})

    for ref, t in declared.items():
        goals = t.get("goals", {})
        for variant, least in goals.get("real_time_factor", {}).items():
            r = res["scenarios"].get(f"{ref} {variant}")
            if r is None:
                row(f"{ref} {variant}: real-time factor", "not measured", f">= {least:g}", False,
                    res.get("failed", {}).get(f"{ref} {variant}", "no measurement of this variant"))
                continue
            rtf = r["real_time_factor"]
            row(f"{ref} {variant}: real-time factor", f"{rtf:.2f}", f">= {least:g}", rtf >= least,
                f"stepping {r['stepping_s']:.1f} s for {r['sim_time_s']:.0f} s simulated; "
                + _top_units(r))
        first = next(iter(t["variants"]), None)
        r = res["scenarios"].get(f"{ref} {first}") if first is not None else None
        if "master_share" in goals:
            most = goals["master_share"]
            if r is None:
                row(f"{ref}: master + recording share of stepping", "not measured",
                    f"<= {100 * most:g} %", False, "no measurement of the scenario")
            else:
                share = r["master_share_of_stepping"]
                row(f"{ref} {first}: master + recording share of stepping", f"{100 * share:.1f} %",
                    f"<= {100 * most:g} %", share <= most,
                    f"master + recording {r['master_and_recording_s']:.2f} s of "
                    f"{r['stepping_s']:.1f} s stepping")
        if "campaign" in goals:
            c, m = goals["campaign"], res.get("campaigns", {}).get(ref)
            figure = f"{ref}: {c['runs']}-run Monte Carlo, {c['workers']} local workers"
            if m is None:
                row(figure, "not measured", f"<= {c['minutes']:g} min", False,
                    res.get("failed", {}).get(f"{ref} campaign", "no campaign measured"))
            else:
                est = m["estimate_minutes"]
                how = (f"{m['measured_runs']} runs timed ({m['wall_time_s']:.0f} s), scaled"
                       + (f" from runs cut at {m['stop_time_s']:g} s" if m["scaled_from_stop_time"] else ""))
                reason = f"{how}; {m['failed']} failed" + (f"; a run: {_top_units(r)}" if r else "")
                row(figure, f"{est:.1f} min", f"<= {c['minutes']:g} min",
                    est <= c["minutes"] and m["failed"] == 0, reason)
        for variant in t["variants"]:
            r = res["scenarios"].get(f"{ref} {variant}")
            if r is not None and r.get("repeat_identical") is not None:
                row(f"{ref} {variant}: the same run twice", "identical MCAP" if r["repeat_identical"]
                    else "logs differ", "identical (proxops diff)", r["repeat_identical"],
                    "two runs of the same scenario and seed wrote different logs")
    return rows


def format_goals(rows: list[dict], markdown: bool = False) -> str:
    """The goals table as text for the terminal, or as a Markdown table."""
    head = ("figure", "measured", "goal", "met", "reason of a miss")
    cells = [(r["figure"], r["measured"], r["goal"], "met" if r["met"] else "MISS", r["reason"])
             for r in rows]
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
        lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in cells]
        return "\n".join(lines)
    widths = [max(len(str(x)) for x in col) for col in zip(head, *cells)][:4]
    lines = []
    for row in [head, *cells]:
        lines.append("  ".join(str(c).ljust(w) for c, w in zip(row, widths)) + "  " + str(row[4]))
    return "\n".join(line.rstrip() for line in lines)


def bench_all(quick: bool = False, declared: dict | None = None, goals_only: bool = False) -> dict:
    """Every figure of the performance issue, in one table and one JSON: the
    master's overhead, each ``[analysis.bench]`` scenario's variants, the scaling
    of the scenario marked ``scaling = true`` and the units' own benchmarks
    (``goals_only``: only what the goals table needs, the scenarios and the
    campaign estimates)."""
    import contextlib
    import datetime
    import io

    declared = declared_benches() if declared is None else declared
    res = {"machine": _machine(), "quick": quick,
           "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}
    if not goals_only:
        res["master"] = bench_master(20_000 if quick else 100_000)
    res["scenarios"] = {}
    for ref, t in declared.items():
        repeat = 1 if quick else t["repeat"]
        stop = t["quick_stop_time"] if quick else None
        for variant, replaces in t["variants"].items():
            try:
                res["scenarios"][f"{ref} {variant}"] = bench_scenario(t["path"], repeat, stop,
                                                                      replaces=replaces)
            except ProxopsError as exc:  # a variant that does not run is a miss saying why
                res.setdefault("failed", {})[f"{ref} {variant}"] = str(exc)
    res["campaigns"] = {}
    for ref, t in declared.items():
        c = t.get("goals", {}).get("campaign")
        if c is not None:
            try:
                res["campaigns"][ref] = campaign_estimate(
                    t["path"], c["runs"], c["workers"], c["measured_runs"],
                    stop_time=t["quick_stop_time"] if quick else None)
            except ProxopsError as exc:
                res.setdefault("failed", {})[f"{ref} campaign"] = str(exc)
    if goals_only:
        res["goals"] = goals_table(res, declared)
        res["load_average_end"] = os.getloadavg()[0]
        return res
    scaling = [t["path"] for t in declared.values() if t["scaling"]]
    if scaling:
        res["scaling"] = bench_scaling(scaling[0], quick)
    # every benchmark a unit provides (entry point group proxops.bench), with
    # that benchmark's own default settings
    from importlib.metadata import entry_points
    for ep in sorted(entry_points(group="proxops.bench"), key=lambda e: e.name):
        buf = io.StringIO()
        try:
            with contextlib.redirect_stdout(buf):
                value = _call_unit_benchmark(ep, [])
            res[f"unit_{ep.name}"] = {"printed": buf.getvalue(), "value": value}
        except (Exception, SystemExit) as exc:  # a unit benchmark that cannot run here is reported
            res[f"unit_{ep.name}"] = {"error": f"{type(exc).__name__}: {exc}"}
    res["goals"] = goals_table(res, declared)
    res["load_average_end"] = os.getloadavg()[0]
    return res


def _print_machine(m: dict) -> None:
    print(f"machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}, "
          f"load {m['load_average_1min']:.1f}")


def _write_json(path, res: dict) -> None:
    Path(path).write_text(json.dumps(res, indent=2, default=str))


def _print_all(res: dict) -> None:
    _print_machine(res["machine"])
    ms = res.get("master")
    if ms is not None:
        _print_master_overhead(ms)
    print("\nreal-time factors (median):")
    for key, r in res["scenarios"].items():
        share = 100 * r["master_share_of_stepping"]
        print(f"  {key:<24} RTF {r['real_time_factor']:6.2f}  ({r['sim_time_s']:.0f} s in "
              f"{r['wall_time_s']:.1f} s; master+record {share:.1f} % of stepping)")
        top = sorted(r["fmu_time_s"].items(), key=lambda kv: -kv[1])[:5]
        print("    " + ", ".join(f"{n} {s:.1f} s" for n, s in top))
    sc = res.get("scaling")
    if sc is not None:
        _print_scaling(sc)
    elif ms is not None:
        print("\nscaling: no scenario declares [analysis.bench] scaling = true")
    for name in sorted(k for k in res if k.startswith("unit_")):
        r = res[name]
        print(f"\n{name}:")
        print("  " + (r.get("printed", "").strip().replace("\n", "\n  ") or r.get("error", "")))
    if res.get("goals"):
        print("\ngoals ([analysis.bench.goals] of the scenarios):")
        print("  " + format_goals(res["goals"]).replace("\n", "\n  "))


def _print_master_overhead(ms: dict) -> None:
    print("\nmaster overhead per macro step (two C FMUs):")
    for k, v in ms["us_per_step"].items():
        print(f"  {k:<34} {v:8.2f} µs")
    for k, v in ms["ratio_to_fmpy_loop"].items():
        print(f"  ratio {k:<28} {v:8.3f}")
    print(f"  isolation per step and isolated instance {ms['isolation_us_per_instance_step']:8.2f} µs "
          f"wall, {ms['isolation_cpu_us_per_instance_step']:.2f} µs CPU")
    for k, v in ms.get("unavailable", {}).items():
        print(f"  {k}: not measured ({v}; pip install -e '.[bench]')")


def markdown_report(res: dict) -> str:
    """`bench all --markdown`: the goals table, the machine, the date and each
    scenario's profile, as Markdown for docs/master.md."""
    m = res["machine"]
    lines = [f"Measured {res.get('date', '?')} on {m['cpu']}, {m['cores']} cores, Python "
             f"{m['python']}; load average {m['load_average_1min']:.1f} at the start"
             + (f", {res['load_average_end']:.1f} at the end" if "load_average_end" in res else "")
             + (" (`--quick`: shortened runs)" if res.get("quick") else "") + ".", "",
             format_goals(res.get("goals", []), markdown=True), "",
             "| scenario | real-time factor | simulated / wall | stepping: the largest shares |",
             "| --- | --- | --- | --- |"]
    for key, r in res["scenarios"].items():
        top = sorted(r["fmu_time_s"].items(), key=lambda kv: -kv[1])[:6]
        steps = r.get("steps", {})
        shares = ", ".join(f"{n} {100 * sec / r['stepping_s']:.0f} %"
                           + (f" ({1e3 * sec / steps[n]:.2f} ms/step)" if steps.get(n) else "")
                           for n, sec in top)
        shares += f", master+record {100 * r['master_share_of_stepping']:.1f} %"
        lines.append(f"| {key} | {r['real_time_factor']:.2f} | {r['sim_time_s']:.0f} s / "
                     f"{r['wall_time_s']:.1f} s | {shares} |")
    return "\n".join(lines) + "\n"


def _print_scaling(sc: dict) -> None:
    print(f"\nscaling ({sc['scenario']}):")
    for row in sc["cost_vs_sim_time"]:
        print(f"  {row['sim_time_s']:6.0f} s simulated: {row['wall_time_s']:6.2f} s wall "
              f"({row['wall_time_s'] / row['sim_time_s'] * 1000:.0f} ms per simulated s)")
    for row in sc["cost_vs_recording_interval"]:
        print(f"  record every {row['record_interval_s']:5.2f} s: {row['wall_time_s']:6.2f} s wall, "
              f"{row['mcap_bytes'] / 1e6:.1f} MB")
    for w, t in sc["campaign_throughput"].items():
        print(f"  campaign, {w} worker(s): {t['runs_per_hour']:.0f} runs/h ({t['runs']} runs, "
              f"{t['failed']} failed)")
    print(f"  scaling efficiency with 2 workers: {sc['scaling_efficiency_2_workers']:.2f}")


def compose_scenario(ref: str) -> dict:
    """A scenario (name or file) composed and expanded, for a unit's benchmark:
    units read their scenario data through this, never the files themselves."""
    from .compose import compose_file
    from .runner import find_scenario
    return compose_file(find_scenario(ref))


def _call_unit_benchmark(ep, argv: list):
    return ep.load()(argv, compose=compose_scenario)


def _unit_benchmark(name, rest) -> int:
    from importlib.metadata import entry_points
    eps = {ep.name: ep for ep in entry_points(group="proxops.bench")}
    if name not in eps:
        raise SystemExit(f"error: no benchmark '{name}' (known: master, scenario, "
                         f"{', '.join(sorted(eps))})")
    out = _call_unit_benchmark(eps[name], list(rest))
    return out if isinstance(out, int) else 0


def main(what: str, name: str | None = None, *, runs: int = 20, steps: int = 100_000,
         repeat: int = 3, stop_time: float | None = None, sets=(), replaces=(), isolated=(),
         json_path=None, quick: bool = False, goals_only: bool = False, markdown=None) -> int:
    """`proxops bench WHAT [NAME]`: run one benchmark, print it, write ``json_path``
    (and for `all`, ``markdown``) if given. ``replaces`` for `campaign`: one
    variant with those replacements instead of the scenario's declared ones."""
    if what == "master":
        res = bench_master(steps)
    elif what == "all":
        res = bench_all(quick=quick, goals_only=goals_only)
        _print_all(res)
        if json_path:
            _write_json(json_path, res)
        if markdown:
            Path(markdown).write_text(markdown_report(res))
        return 0
    elif what == "campaign":
        res = bench_campaign(name, runs, stop_time=stop_time,
                             variants={"replaced": list(replaces)} if replaces else None)
        _print_campaign(res)
        if json_path:
            _write_json(json_path, res)
        return 0
    elif what == "scenario":
        if not name:
            raise SystemExit("error: proxops bench scenario NAME")
        res = bench_scenario(name, repeat, stop_time, list(sets), list(replaces), list(isolated))
        print(f"{res['benchmark']}: {res['sim_time_s']:.1f} s simulated, median of {res['runs']} runs")
        _print_machine(res["machine"])
        print(f"  real-time factor {res['real_time_factor']:.2f} (wall {res['wall_time_s']:.2f} s, "
              f"init {res['init_s']:.2f} s)")
        for n, sec in sorted(res["fmu_time_s"].items(), key=lambda kv: -kv[1]):
            print(f"    {n:<16} {sec:8.2f} s  {100 * sec / res['stepping_s']:5.1f} % of stepping")
        print(f"    {'master+record':<16} {res['master_and_recording_s']:8.2f} s  "
              f"{100 * res['master_share_of_stepping']:5.1f} % of stepping")
        if json_path:
            _write_json(json_path, res)
        return 0
    else:
        return _unit_benchmark(what, [])
    print(f"{res['benchmark']}; {res['macro_steps']} macro steps")
    _print_machine(res["machine"])
    for k, v in res["us_per_step"].items():
        print(f"  {k:<32} {v:8.2f} µs/step")
    for k, v in res["ratio_to_fmpy_loop"].items():
        print(f"  ratio {k:<26} {v:8.3f}")
    for k, v in res.get("single_fmu_us_per_step", {}).items():
        print(f"  one FMU, {k:<23} {v:8.2f} µs/step")
    for k, v in res["cpu_us_per_step"].items():
        print(f"  CPU (all processes) {k:<32} {v:8.2f} µs/step")
    print(f"  isolation per step and isolated instance (one round trip to its host process): "
          f"{res['isolation_us_per_instance_step']:.1f} µs wall, "
          f"{res['isolation_cpu_us_per_instance_step']:.1f} µs CPU")
    for k, v in res["unavailable"].items():
        print(f"  {k}: not measured ({v})")
    if json_path:
        _write_json(json_path, res)
    return 0
