"""The ``proxops`` command line.

Exit codes: 0 success; 1 the run or check failed (message printed); 2 bad usage
or bad input found before time zero (an FMU that cannot be loaded counts as bad
input); 130/143 the run was stopped by SIGINT/SIGTERM (see docs/master.md,
"Faults and what you get"). Errors are one line, never a traceback
(set PROXOPS_DEBUG=1 to see one).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from .errors import ProxopsError


def _add_overrides(p):
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="INST.VAR=VALUE",
                   help="set a parameter or start value (value in TOML syntax: 1.5, [1,2,3], true)")
    p.add_argument("--replace", dest="replaces", action="append", default=[],
                   metavar="INST=FMU|UNIT", help="use another FMU (path) or unit for an instance")
    p.add_argument("--map", dest="maps", action="append", default=[], metavar="INST=MAPPING.toml",
                   help="name mapping for a replaced FMU whose variable names differ")
    p.add_argument("--stop-time", type=float, default=None, metavar="S", help="override stop time")
    p.add_argument("--seed", type=int, default=None, help="override the scenario seed")


def _overrides(args):
    return dict(sets=args.sets, replaces=args.replaces, maps=args.maps, stop_time=args.stop_time,
                seed=args.seed, isolate=not getattr(args, "no_isolate", False),
                isolated=getattr(args, "isolated", []))


def cmd_run(args):
    if args.isolate:
        return _run_isolated(args)
    crash_file = os.environ.get("PROXOPS_CRASH_FILE")
    if crash_file:  # set by an isolating parent: where the Python stack goes on a crash
        import faulthandler

        from . import fmu
        from .lifecycle import CallNote
        faulthandler.enable(file=open(crash_file, "w"), all_threads=False)
        fmu.CALL_NOTE = CallNote(crash_file + ".where")
    from .runner import run_scenario
    post = None
    if not args.no_report:
        try:
            from .report import postprocess as post
        except ImportError:
            post = None
        if post is not None and args.metrics_only:
            import functools
            post = functools.partial(post, pictures=False)
    if args.timeout is not None and not args.timeout > 0:
        raise ProxopsError(f"--timeout must be > 0 s, got {args.timeout}")
    if args.call_timeout is not None and not args.call_timeout > 0:
        raise ProxopsError(f"--call-timeout must be > 0 s, got {args.call_timeout}")
    summary, result = run_scenario(args.scenario, out_dir=args.out, overrides=_overrides(args),
                                   progress=not args.quiet, post=post, timing=args.timing,
                                   timeout_s=args.timeout, call_timeout_s=args.call_timeout)
    out = args.out or os.path.join("runs", summary["scenario"])
    for w in result.warnings:
        if w not in result.shown_warnings:  # on-line checks printed theirs as they failed
            print(f"warning: {w}", file=sys.stderr)
    if summary.get("report_error"):
        print(f"warning: report: {summary['report_error']}", file=sys.stderr)
    if result.error is not None:
        print(f"error: {result.error}", file=sys.stderr)
        print(f"the output recorded up to t = {summary['sim_time_s']:.3f} s is in {out}",
              file=sys.stderr)
        _print_requirements(summary)
        from .errors import FmuLoadError, ScenarioError
        if isinstance(result.error, (FmuLoadError, ScenarioError)):
            return 2  # an FMU that cannot be loaded or instantiated: bad input, nothing stepped
        return getattr(result.error, "exit_code", 1)
    print(f"{summary['scenario']}: {summary['sim_time_s']:.3f} s simulated in "
          f"{summary['wall_time_s']:.2f} s wall -> {out}")
    if args.timing:
        tm = summary["timing"]
        wall = summary["wall_time_s"]
        print(f"  real-time factor {tm['real_time_factor']:.2f}; wall time by instance:")
        for name, sec in sorted(tm["fmu_time_s"].items(), key=lambda kv: -kv[1]):
            print(f"    {name:<16} {sec:8.2f} s  {100 * sec / wall:5.1f} %  ({tm['steps'][name]} steps)")
        m = tm["master_and_recording_s"]
        print(f"    {'master+record':<16} {m:8.2f} s  {100 * m / wall:5.1f} %  (stepping loop)")
        if tm.get("init_s") is not None:
            print(f"    {'initialisation':<16} {tm['init_s']:8.2f} s  {100 * tm['init_s'] / wall:5.1f} %")
    failed = _print_requirements(summary)
    for label, reasons in summary.get("not_available", {}).items():
        print(f"  {label}: {reasons[0]}")
    return 1 if failed and args.strict else 0


_CALLS = {"do_step": "doStep", "_step3": "doStep", "get": "get outputs", "set": "set inputs",
          "_transfer": "set inputs", "_get_outputs": "get outputs", "instantiate": "instantiate",
          "enter_initialization": "enterInitializationMode",
          "exit_initialization": "exitInitializationMode", "terminate": "terminate", "free": "free"}


def _run_isolated(args) -> int:
    """``run --isolate``: the run in a child process, so that a crash inside an FMU's
    code (a segfault) ends the child, not this process -- which then finishes the
    child's MCAP, writes its summary and prints one line."""
    import signal
    import subprocess
    import tempfile

    from . import scenario as scenario_mod
    from .campaign import _die_with_parent
    from .recover import recover
    from .runner import find_scenario
    sc = scenario_mod.load(find_scenario(args.scenario), _overrides(args))  # refusals: exit 2
    out = os.path.abspath(args.out or os.path.join("runs", sc.name))
    argv = [a for a in args._argv if a != "--isolate"] + ["--out", out]
    fd, crash_file = tempfile.mkstemp(prefix="proxops-crash-", suffix=".txt")
    os.close(fd)
    try:
        child = subprocess.Popen([sys.executable, "-m", "proxops.master.cli", *argv],
                                 env={**os.environ, "PROXOPS_CRASH_FILE": crash_file},
                                 preexec_fn=_die_with_parent)
        # Ctrl-C reaches the child with the terminal's process group; SIGTERM sent to
        # this process is passed on. The child stops cleanly and writes its summary.
        forward = lambda signum, _f: child.send_signal(signum)  # noqa: E731
        old = {s: signal.signal(s, forward) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            code = child.wait()
        finally:
            for s, h in old.items():
                signal.signal(s, h)
        if code >= 0:
            return code
        from .lifecycle import RunTemp
        RunTemp.sweep_stale(Path(tempfile.gettempdir()))  # the dead child's extracted FMUs
        name = signal.Signals(-code).name
        why = _crash_reason(crash_file, name)
        mcap = Path(out) / "run.mcap"
        res = recover(mcap, why=why) if mcap.exists() else {"last_s": None}
        if not mcap.exists():
            reach = ""
        elif res.get("last_s") is None:
            reach = "; run.mcap finished (nothing had been flushed to it yet)"
        else:
            reach = f"; run.mcap finished, holding the run up to t = {res['last_s']:.3f} s"
        print(f"error: {why}{reach}", file=sys.stderr)
        return 1
    finally:
        os.unlink(crash_file)
        Path(crash_file + ".where").unlink(missing_ok=True)


def _crash_reason(crash_file: str, signame: str) -> str:
    """Why the run process died, naming the instance, the call and the time it was
    in: the call from its Python stack (faulthandler), the instance and the time
    from the call note it kept (lifecycle.CallNote) -- used only when the stack
    shows the crash inside an FMU call, where the note is current."""
    import re

    from .lifecycle import CallNote
    frames = re.findall(r'File "([^"]+)", line \d+ in (\w+)', Path(crash_file).read_text())
    call = next((_CALLS[f] for _, f in frames if f in _CALLS), None)
    where = None
    if call is not None and Path(crash_file + ".where").exists():
        where = CallNote(crash_file + ".where", create=False).read()
    if where is None:
        inside = f", in {call}" if call else ""
        return f"the run process died with {signame} (a crash inside an FMU's code{inside})"
    instance, noted_call, t = where
    return str(ProxopsError(f"the run process died with {signame} (a crash inside the FMU's "
                            "code)", instance=instance, call=noted_call, time_s=t))


_MARKS = {"pass": "PASS", "fail": "FAIL"}


def _print_requirements(summary) -> list:
    """Print each verdict; returns the requirements that did not pass."""
    not_passed = []
    for r in summary.get("requirements", []):
        status = r.get("status") or ("pass" if r.get("passed") else "fail")
        mark = _MARKS.get(status, status.upper())
        if status == "pass" or status == "fail":
            print(f"  [{mark}] {r['name']}: {r.get('value')} (limit {r.get('limit')})")
        else:  # not evaluated / not available: say why, never a value that was not computed
            print(f"  [{mark}] {r['name']}: {r.get('reason', '')}")
        if status != "pass":
            not_passed.append(r)
    return not_passed


def cmd_list(args):
    from . import catalog
    from .runner import list_scenarios
    print("scenarios:")
    for p in list_scenarios():
        print(f"  {p.stem.replace('_', '-'):<22} {p.name}")
    print("units:")
    for u in sorted(catalog.all_units(), key=lambda u: (u.get("slot", ""), u["name"])):
        print(f"  {u['name']:<22} slot {u.get('slot', '-'):<16} {u.get('summary', '')}")
    return 0


def cmd_build(args):
    from . import catalog
    results = catalog.build_all(force=args.force, only=args.only or None)
    for name, paths in sorted(results.items()):
        for p in paths if isinstance(paths, (list, tuple)) else [paths]:
            print(f"  {name:<22} {p}")
    return 0


def cmd_check(args):
    from . import catalog
    from .conformance import check_fmu
    contract = None
    if args.slot:
        contract = catalog.contract_path(args.slot)
        if contract is None:
            raise ProxopsError(f"no contract for slot '{args.slot}'",
                               hint="`proxops list` shows the slots")
    if args.scenario and not args.slot:
        raise ProxopsError("--scenario needs --slot: the slot whose instance the FMU replaces")
    report = check_fmu(args.fmu, slot_contract=contract, mapping=args.mapping,
                       dynamic=not args.static_only, strict=args.strict, timeout_s=args.timeout)
    if args.scenario:
        # wired into the scenario and run for its first seconds (what `run --replace` does)
        from .conformance.in_scenario import check_in_scenario
        report.checks_run.append("scenario")
        report.add(check_in_scenario(args.fmu, args.slot, args.scenario, args.mapping,
                                     run_s=args.scenario_time))
    print(report.to_json() if args.json else report.format_table())
    return 0 if report.passed else 1


def cmd_info(args):
    from .fmu import describe
    print("\n".join(describe(args.fmu)))
    return 0


def cmd_export_ssp(args):
    from . import scenario as scenario_mod
    from .runner import find_scenario
    from .ssp import export_ssp
    sc = scenario_mod.load(find_scenario(args.scenario), _overrides(args))
    out = export_ssp(sc, args.out)
    print(f"{sc.name} -> {out}")
    return 0


def cmd_recover(args):
    from .recover import recover
    res = recover(args.mcap)
    if res["complete_before"]:
        print(f"{args.mcap}: already complete (it has its summary section); nothing to do")
        return 0
    last = res["last_s"]
    reach = "no message" if last is None else f"up to t = {last:.3f} s"
    print(f"{args.mcap}: recovered {res['messages']} messages, {reach}; summary.json updated "
          "(completed: false)")
    return 0


def _campaign_common(p):
    p.add_argument("scenario")
    p.add_argument("--out", default=None, help="campaign folder (default runs/<scenario>-mc or -eb)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: cores)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run on this Dask cluster instead of local processes")
    p.add_argument("--resume", action="store_true",
                   help="continue the campaign in --out: skip runs that already finished (the "
                        "campaign's manifest must match)")
    p.add_argument("--retry-failed", action="store_true",
                   help="with --resume (implied): also run again the runs that failed or timed out")
    p.add_argument("--timeout", type=float, default=3600.0, help="time limit per run [s]")
    p.add_argument("--stop-time", type=float, default=None, help="shorten every run (tests, trials)")


def _campaign_options(args):
    from .campaign_report import CampaignOptions
    return CampaignOptions(out=args.out, workers=args.workers, scheduler=args.scheduler,
                           resume=args.resume, retry_failed=args.retry_failed,
                           timeout_s=args.timeout, stop_time=args.stop_time)


def cmd_mc(args):
    from . import campaign_report
    return campaign_report.monte_carlo(args.scenario, _campaign_options(args), runs=args.runs,
                                       seed=args.seed, only=args.only, sets=args.sets,
                                       replaces=args.replaces)


def cmd_eb(args):
    from . import campaign_report
    return campaign_report.error_budget(args.scenario, _campaign_options(args))


def cmd_results(args):
    from .results import command, write_page
    unexplained, missing = [], []
    page = write_page(Path(args.config), Path(args.out) if args.out else None, unexplained=unexplained,
                      missing=missing)
    print(f"results page written: {page}")
    for scenario, kind, metric, source in unexplained:
        print(f"warning: {scenario} {kind} {metric}{f' ({source})' if source else ''}: beyond 3x of the "
              f"paper and no [[reasons]] entry in {args.config}", file=sys.stderr)
    for inp in missing:
        print(f"warning: input {inp.id!r}: {inp.status}; to produce it: `{command(inp)}`", file=sys.stderr)
    # results.py's docstring: 1 a miss without a reason, 3 an input not run
    return 1 if unexplained else 3 if missing else 0


def cmd_diff(args):
    from .diff import main as diff_main
    return diff_main(args.a, args.b)


def cmd_bench(args):
    from .bench import main as bench_main
    return bench_main(args.what, args.name, runs=args.runs, steps=args.steps, repeat=args.repeat,
                      stop_time=args.stop_time, sets=args.sets, replaces=args.replaces,
                      isolated=args.isolated, json_path=args.json, quick=args.quick,
                      goals_only=args.goals_only, markdown=args.markdown)


def build_parser():
    p = argparse.ArgumentParser(prog="proxops", description=(
        "FMI co-simulation master: runs, checks, benchmarks and campaigns over scenarios of FMUs."))
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a scenario (name from `proxops list`, a .toml or an .ssp)")
    r.add_argument("scenario")
    r.add_argument("--out", default=None, help="output folder (default runs/<scenario>)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--no-report", action="store_true", help="skip metrics, plots and report")
    r.add_argument("--metrics-only", action="store_true",
                   help="metrics and requirements into summary.json, no plots, scene pictures or "
                        "report.html (what a campaign's runs do)")
    r.add_argument("--strict", action="store_true", help="exit 1 if a requirement fails")
    r.add_argument("--isolate", action="store_true",
                   help="run in a child process: a crash inside an FMU becomes a message, a "
                        "finished MCAP and a summary instead of ending proxops")
    r.add_argument("--no-isolate", action="store_true",
                   help="run every FMU in one process, also a foreign FMU given with --replace "
                        "(isolated by default) and instances with isolate = true")
    r.add_argument("--isolate-instance", dest="isolated", action="append", default=[],
                   metavar="INST", help="run this instance's FMU in a process of its own, as "
                                        "isolate = true in the scenario would")
    r.add_argument("--timeout", type=float, default=None, metavar="S",
                   help="stop the run after S s of wall time (summary and MCAP kept; exit 1)")
    r.add_argument("--call-timeout", type=float, default=None, metavar="S",
                   help="end the run if no communication point is reached for S s of wall time "
                        "(an FMU hangs); the MCAP is finished and the summary names the instance")
    r.add_argument("--timing", action="store_true",
                   help="measure the wall time spent inside each FMU and the master's share")
    _add_overrides(r)
    r.set_defaults(func=cmd_run)

    rc = sub.add_parser("recover", help="turn a killed run's run.mcap into a finished, indexed MCAP")
    rc.add_argument("mcap", help="the run.mcap of a run that did not finish")
    rc.set_defaults(func=cmd_recover)

    ls = sub.add_parser("list", help="list scenarios and units")
    ls.set_defaults(func=cmd_list)

    b = sub.add_parser("build", help="build the unit FMUs into fmus/ (only what changed)")
    b.add_argument("--force", action="store_true", help="rebuild everything")
    b.add_argument("only", nargs="*", help="unit names (default: all)")
    b.set_defaults(func=cmd_build)

    c = sub.add_parser("check", help="check an FMU against the FMI standard and a slot contract")
    c.add_argument("fmu")
    c.add_argument("--slot", default=None, help="slot whose contract the FMU must fit")
    c.add_argument("--map", dest="mapping", default=None, metavar="MAPPING.toml",
                   help="name mapping file for the slot's variables (as `run --map INST=FILE`)")
    c.add_argument("--scenario", default=None, metavar="SC",
                   help="also wire the FMU into scenario SC in place of the slot's instance and "
                        "run its first seconds: PASS means `run SC --replace` starts")
    c.add_argument("--scenario-time", type=float, default=2.0, metavar="S",
                   help="simulated time of the --scenario run [s] (default 2)")
    c.add_argument("--json", action="store_true", help="JSON report")
    c.add_argument("--strict", action="store_true", help="warnings fail the check")
    c.add_argument("--static-only", action="store_true", help="do not run the FMU's code")
    c.add_argument("--timeout", type=float, default=120.0,
                   help="time limit for each dynamic check's child process [s]")
    c.set_defaults(func=cmd_check)

    i = sub.add_parser("info", help="list an FMU's interface")
    i.add_argument("fmu")
    i.set_defaults(func=cmd_info)

    e = sub.add_parser("export-ssp", help="write a scenario as an SSP 1.0 package (.ssp)")
    e.add_argument("scenario")
    e.add_argument("out", help="output .ssp file")
    _add_overrides(e)
    e.set_defaults(func=cmd_export_ssp)

    mc = sub.add_parser("mc", help="Monte Carlo campaign (dispersions from the scenario)")
    _campaign_common(mc)
    mc.add_argument("--runs", type=int, default=None, help="number of runs (default: the scenario's)")
    mc.add_argument("--seed", type=int, default=None, help="campaign seed (default: the scenario's)")
    mc.add_argument("--only", type=int, action="append", default=None, metavar="K",
                    help="(re)run only run K (repeatable): reproduces it exactly")
    mc.add_argument("--set", dest="sets", action="append", default=[], metavar="INST.VAR=VALUE",
                    help="set a value in every run (before its draws; repeatable)")
    mc.add_argument("--replace", dest="replaces", action="append", default=[], metavar="INST=UNIT",
                    help="another unit or FMU in a slot of every run, e.g. control=control_decoupled "
                         "(repeatable)")
    mc.set_defaults(func=cmd_mc)

    eb = sub.add_parser("eb", help="error budget: benchmark run, then one run per error source")
    _campaign_common(eb)
    eb.set_defaults(func=cmd_eb)

    d = sub.add_parser("diff", help="compare two runs message for message (exit 1 on any difference)")
    d.add_argument("a", help="run folder or .mcap file")
    d.add_argument("b", help="run folder or .mcap file")
    d.set_defaults(func=cmd_diff)

    rs = sub.add_parser("results", help="write the results page (docs/results.md) from the run "
                                        "and campaign folders a results TOML lists (exit 1: a miss "
                                        "with no reason; 3: an input not run)")
    rs.add_argument("config", nargs="?", default="docs/results.toml",
                    help="the results TOML: inputs, the paper's values, reasons (default %(default)s)")
    rs.add_argument("--out", default=None, help="the page (default: the TOML's out, docs/results.md)")
    rs.set_defaults(func=cmd_results)

    be = sub.add_parser("bench", help="benchmarks: all, master, scenario NAME, campaign [NAME], or a unit's "
                                      "(entry point proxops.bench)")
    be.add_argument("what", help="all | master | scenario | campaign | a unit's benchmark (entry point proxops.bench)")
    be.add_argument("name", nargs="?", default=None, metavar="NAME",
                    help="for `scenario`: the scenario to time; for `campaign`: its scenario "
                         "(default: the one declaring [analysis.bench] campaign = true)")
    be.add_argument("--runs", type=int, default=20, help="campaign: runs per campaign")
    be.add_argument("--steps", type=int, default=100_000, help="master: macro steps")
    be.add_argument("--repeat", type=int, default=3, help="scenario: runs (the median is reported)")
    be.add_argument("--stop-time", type=float, default=None, help="scenario: shorten the runs")
    be.add_argument("--set", dest="sets", action="append", default=[], metavar="INST.VAR=VALUE")
    be.add_argument("--replace", dest="replaces", action="append", default=[], metavar="INST=FMU|UNIT")
    be.add_argument("--isolate-instance", dest="isolated", action="append", default=[],
                    metavar="INST", help="scenario: run this instance isolated (the cost of isolation)")
    be.add_argument("--json", default=None, help="also write the figures to this JSON file")
    be.add_argument("--quick", action="store_true", help="all: shorter runs (a trial, not the figures)")
    be.add_argument("--goals-only", action="store_true",
                    help="all: only the scenarios and campaign estimates the goals table needs")
    be.add_argument("--markdown", default=None, metavar="FILE",
                    help="all: also write the goals table, the machine and the profiles as Markdown")
    be.set_defaults(func=cmd_bench)
    return p


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    own = ("master", "scenario", "campaign", "all", "-h", "--help")
    if len(argv) >= 2 and argv[0] == "bench" and argv[1] not in own:
        from .bench import _unit_benchmark  # a unit's benchmark takes its own arguments
        return _unit_benchmark(argv[1], argv[2:])
    args = build_parser().parse_args(argv)
    args._argv = argv
    try:
        return args.func(args)
    except ProxopsError as exc:
        if os.environ.get("PROXOPS_DEBUG"):
            raise
        print(f"error: {exc}", file=sys.stderr)
        return getattr(exc, "exit_code", 2)
    except KeyboardInterrupt:
        print("error: interrupted by SIGINT", file=sys.stderr)
        return 130


def entry() -> None:
    """Console-script entry point. Exits without the interpreter's teardown: some
    third-party FMU libraries (pythonfmu's among them) can abort while being
    unloaded at exit, after every output is written -- that must not turn a
    finished run into a failed one for a campaign or a shell script."""
    code = main()
    from .ssp import remove_extracted
    remove_extracted()  # os._exit skips atexit: the FMUs an .ssp run extracted
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    entry()
