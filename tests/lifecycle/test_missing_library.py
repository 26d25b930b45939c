"""An FMU whose binary needs a shared library that is not there: one line naming
the file and the instance, exit 2, and a relative --out still gets its summary
(FMPy changes the working directory while it loads a binary)."""
import json
import os
import sys
from pathlib import Path

from lifecycle_helpers import one_line
from proxops.contract import cfmu
from proxops.master import cli

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "conformance"))
import fmu_factory  # noqa: E402


def _fmu_needing_a_missing_library(d: Path) -> Path:
    (d / "dep.c").write_text("int proxops_dep(void) { return 1; }\n")
    cfmu.compile_library("dependency", [d / "dep.c"], d / "libproxopsdep.so", cflags=("-shared", "-fPIC"),
                         libs=())
    binary = fmu_factory.compile_binary(d / "lag.so", link=(f"-L{d}", "-Wl,--no-as-needed"),
                                        libs=("proxopsdep", "m"))
    fmu = fmu_factory.pack_fmu(d / "needs_dep.fmu", binary)
    (d / "libproxopsdep.so").unlink()  # the FMU does not carry it, and it is nowhere else
    return fmu


def test_missing_shared_library_is_one_line_and_keeps_the_out_folder(tmp_path, demo_fmus,
                                                                     scenario_file, monkeypatch,
                                                                     capsys):
    fmu = _fmu_needing_a_missing_library(tmp_path)
    path = scenario_file({"a": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1},
                          "lag": {"fmu": str(fmu), "step": 0.1}}, ["a.y -> lag.u"])
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert cli.main(["run", str(path), "--out", "rel", "--quiet"]) == 2
    line = one_line(capsys.readouterr().err)
    assert "instance 'lag'" in line and "needs_dep.fmu" in line and "libproxopsdep.so" in line
    assert os.getcwd() == str(work)
    s = json.loads((work / "rel" / "summary.json").read_text())
    assert s["completed"] is False and "libproxopsdep.so" in s["reason"]
