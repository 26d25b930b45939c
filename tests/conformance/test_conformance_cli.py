"""`proxops check` end to end: the console entry point, its exit status and JSON."""
from __future__ import annotations

import json
import subprocess
import sys

CLI = [sys.executable, "-c", "import sys; from proxops.master.cli import main; sys.exit(main())"]


def run_check(*args):
    return subprocess.run(CLI + ["check", *map(str, args)], capture_output=True, text=True, timeout=120)


def test_good_fmu_exits_zero_with_a_table(good_fmu):
    proc = run_check(good_fmu)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "PASSED" in proc.stdout


def test_crashing_fmu_exits_one_and_json_names_the_rule(make_fmu):
    proc = run_check(make_fmu("CRASH_IN_DOSTEP"), "--json")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    report = json.loads(proc.stdout)
    assert report["passed"] is False
    assert "DYN-CRASH" in {f["rule"] for f in report["findings"]}


def test_strict_turns_warnings_into_failure(make_fmu):
    sloppy = make_fmu("SLOPPY_CALLS")
    assert run_check(sloppy).returncode == 0
    assert run_check(sloppy, "--strict").returncode == 1


def test_the_mapping_option_has_one_spelling_in_run_and_check():
    """Issue 21 point 6: `--map` in both commands; the old `check --mapping` is gone."""
    from proxops.master.cli import build_parser
    options = {name: {o for a in sub._actions for o in a.option_strings}
               for name, sub in build_parser()._subparsers._group_actions[0].choices.items()
               if name in ("run", "check")}
    assert all("--map" in opts and "--mapping" not in opts for opts in options.values()), options
