"""Small helpers shared by the lifecycle tests."""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

CLI = [sys.executable, "-m", "proxops.master.cli"]


def two_instances(demo_fmus, a=None, b=None, step=0.1):
    inst = {"a": {"fmu": str(demo_fmus("decay", "2.0")), "step": step},
            "b": {"fmu": str(demo_fmus("gain", "3.0")), "step": step}}
    inst["a"].update(a or {})
    inst["b"].update(b or {})
    return inst


def long_run(demo_fmus, scenario_file, a=None, extra="", name="long"):
    """A run that takes minutes of wall time at 1 ms steps, to be interrupted."""
    inst = two_instances(demo_fmus, a={"parameters": {"k": 0.1, **(a or {})}}, step=0.001)
    return scenario_file(inst, ["a.y -> b.u"], stop_time=100000.0, name=name, extra=extra)


def start(args, env=None, **kw):
    return subprocess.Popen([*CLI, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, **(env or {})}, **kw)


def wait_for_running(out: Path, timeout=60.0):
    """Until the run is stepping (its MCAP has grown past the header)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        mcap = out / "run.mcap"
        if mcap.exists() and mcap.stat().st_size > 20_000:
            return
        time.sleep(0.1)
    raise AssertionError(f"the run into {out} did not start")


def summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


def one_line(stderr: str) -> str:
    """The run's one message: the first line that is not an "info:" note (the
    master says which optional ports a unit leaves out before it starts)."""
    lines = [ln for ln in stderr.strip().splitlines() if ln.strip() and not ln.startswith("info: ")]
    assert "Traceback" not in stderr, stderr
    assert len(lines) >= 1
    return lines[0]
