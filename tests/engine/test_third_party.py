"""An FMU exported by another tool: CasADi's DaeBuilder.export_fmu (FMI 3.0 model
exchange, marked experimental). The master runs it (docs/conformance.md: real-world
FMUs are accepted, not refused), and the checker says exactly what is wrong with it: a
state with initial="calculated" missing from InitialUnknowns, names outside the
structured-name grammar, no units."""
import math
import os
from pathlib import Path

import pytest

from proxops.contract import cfmu
from proxops.master.conformance import check_fmu
from proxops.master.runner import run_scenario

casadi = pytest.importorskip("casadi")


@pytest.fixture(scope="module")
def casadi_fmu(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("casadi")
    src = d / "src"
    src.mkdir()
    dae = casadi.DaeBuilder("lag")
    x = dae.add("x", "local", dict(start=1.0))
    u = dae.add("u", "input", dict(start=0.0))
    k = dae.add("k", "parameter", dict(start=2.0))
    y = dae.add("y", "output")
    dae.eq(dae.der(x), -k * x + u)
    dae.eq(y, x)
    cwd = os.getcwd()
    os.chdir(src)  # export_fmu writes into the working directory
    try:
        files = dae.export_fmu()
    finally:
        os.chdir(cwd)
    # CasADi writes the C code and the modelDescription; the project's pipeline compiles and packs
    return cfmu.build_fmu(d / "lag.fmu", (src / "modelDescription.xml").read_bytes(), identifier="lag",
                          fmi_version=3, sources=[src / "lag.c", src / "lag_wrap.c"], include_dirs=[src],
                          cflags=("-shared", "-fPIC", "-O2"),
                          files={where: src / name for name, where in files.items() if where.startswith("sources/")})


def test_casadi_model_exchange_fmu_runs_in_the_master(tmp_path, casadi_fmu, demo_fmus, scenario_file):
    """x' = -k x + u with u = 1 held: x(t) = 0.5 + 0.5 exp(-2 t) for k = 2."""
    path = scenario_file({"src": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.01,
                                  "parameters": {"k": 0.0, "x0": 1.0}},
                          "lag": {"fmu": str(casadi_fmu), "step": 0.01}},
                         ["src.y -> lag.u"], stop_time=2.0, record="formats = ['csv']")
    _, result = run_scenario(path, out_dir=tmp_path / "o")
    assert result.completed, result.error
    last = (tmp_path / "o/lag.csv").read_text().strip().splitlines()[-1].split(",")
    assert float(last[0]) == 2.0
    assert float(last[1]) == pytest.approx(0.5 + 0.5 * math.exp(-4.0), abs=1e-9)


def test_checker_names_the_exporters_defects(casadi_fmu):
    report = check_fmu(casadi_fmu)
    rules = {(f.rule, f.severity) for f in report.findings}
    assert ("MD-MS-INITIAL-UNKNOWNS", "error") in rules
    assert ("MD-NAME-STRUCTURED", "warning") in rules
    assert ("MD-UNIT-MISSING", "warning") in rules
    assert not report.passed
