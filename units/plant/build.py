"""Build the plant FMUs (FMI 2.0 and 3.0 co-simulation) from the C sources.

``build(out_dir, force=False)`` generates the C header and both
modelDescriptions from :mod:`variables`, compiles the model with the system C
compiler against the FMI headers shipped in the installed FMPy package
(``fmpy/c-code``), and packs ``plant_fmi2.fmu`` and ``plant_fmi3.fmu``. A stamp
(hash of every input) skips the work when nothing changed.
``build_debug_library`` compiles the same model with the ctypes test entry
points (``src/debug_api.c``) for the tests and the benchmark.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from proxops.contract import cfmu
from proxops.contract.cfmu import BuildError  # noqa: F401  (the pipeline's one error class)
from proxops.contract.cfmu import model_description as md

HERE = Path(__file__).resolve().parent
SRC = HERE / "src"
MODEL_SOURCES = ["linalg.c", "spatial.c", "multibody.c", "environment.c", "params.c", "model_build.c",
                 "dynamics.c", "drives.c", "integrator.c", "capture.c", "contact.c", "outputs.c", "plant.c",
                 "access.c"]
CFLAGS = ["-shared", "-fPIC", "-O3", "-std=c11", "-Wall", "-Wextra", "-Werror=implicit-function-declaration",
          "-fvisibility=hidden", "-fno-math-errno"]
# Portable by default (the FMU may run on another x86-64); PROXOPS_PLANT_CFLAGS adds
# flags for a local build, e.g. "-O3 -march=native" (about 2x faster here).
CFLAGS += os.environ.get("PROXOPS_PLANT_CFLAGS", "").split()
FMUS = {2: "plant_fmi2", 3: "plant_fmi3"}


def _inputs_hash(extra: str) -> str:
    from proxops.units.common import arm_model  # the mount convention of the defaults
    files = sorted(SRC.glob("*.[ch]")) + sorted(cfmu.GLUE_DIR.glob("*.[ch]")) + [
        HERE / "variables.py", HERE / "build.py", Path(arm_model.__file__), Path(cfmu.__file__)]
    return cfmu.digest(*files, " ".join(CFLAGS), extra)


def _generate(gen_dir: Path) -> None:
    from . import variables
    gen_dir.mkdir(parents=True, exist_ok=True)
    (gen_dir / "variables.h").write_text(variables.c_header())


def _compile(sources: list[Path], output: Path, gen_dir: Path) -> None:
    cfmu.compile_library("plant", sources, output, include_dirs=[gen_dir, SRC, cfmu.GLUE_DIR], cflags=CFLAGS)


def _fmu_sources(version: int) -> list[Path]:
    """C files of one FMU: the model's and the shared glue's (its source distribution compiles exactly these)."""
    return [SRC / f for f in MODEL_SOURCES + ["model.c"]] + cfmu.glue_sources(version)


def _pack(fmu: Path, version: int, library: Path, gen_dir: Path) -> None:
    from . import variables
    ident, sources = FMUS[version], _fmu_sources(version)
    names = [f.name for f in sources]
    text = (variables.model_description_fmi2(ident, names) if version == 2
            else variables.model_description_fmi3(ident))
    # source distribution: a tool on another platform can compile the FMU
    files = {"documentation/README.md": HERE / "README.md"}
    files.update({f"sources/{f.name}": f for f in sources})
    files.update({f"sources/{h.name}": h for h in [*sorted(SRC.glob("*.h")), *cfmu.GLUE_HEADERS]})
    files["sources/variables.h"] = gen_dir / "variables.h"
    if version == 3:
        files["sources/buildDescription.xml"] = md.build_description(ident, names)
    cfmu.pack_fmu(fmu, text, identifier=ident, fmi_version=version, library=library, files=files)


def build(out_dir: Path, force: bool = False) -> list[Path]:
    """Build fmus/plant_fmi2.fmu and plant_fmi3.fmu into out_dir; returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmus = [out_dir / f"{FMUS[v]}.fmu" for v in (2, 3)]
    stamp = out_dir / ".plant.stamp"
    digest = _inputs_hash("fmu")
    if not force and cfmu.up_to_date(stamp, digest, fmus):
        return fmus
    with tempfile.TemporaryDirectory(prefix="plant-build-") as tmp:
        tmp = Path(tmp)
        _generate(tmp)
        for version, fmu in zip((2, 3), fmus):
            lib = tmp / cfmu.library_name(FMUS[version])
            _compile(_fmu_sources(version), lib, tmp)
            _pack(fmu, version, lib, tmp)
    cfmu.write_stamp(stamp, digest)
    return fmus


def build_debug_library(out_dir: Path, force: bool = False) -> Path:
    """Shared library with the model and the ctypes entry points of debug_api.c."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    digest = _inputs_hash("debug")
    # One file name per content: a library that is loaded (by this process or a
    # concurrent one) is never overwritten -- writing over a mapped .so crashes its user.
    lib = out_dir / cfmu.library_name(f"libplant_debug-{digest[:16]}")
    if not force and lib.exists():
        return lib
    with tempfile.TemporaryDirectory(prefix="plant-dbg-") as tmp:
        tmp = Path(tmp)
        _generate(tmp)
        built = tmp / lib.name
        _compile([SRC / s for s in MODEL_SOURCES] + [SRC / "debug_api.c"], built, tmp)
        staged = out_dir / (lib.name + f".{os.getpid()}.tmp")
        shutil.copy2(built, staged)
        os.replace(staged, lib)  # atomic, new inode
    return lib


def main(argv: list[str] | None = None) -> int:
    import argparse
    ap = argparse.ArgumentParser(description="build the proxops plant FMUs")
    ap.add_argument("out_dir", nargs="?", default="fmus")
    ap.add_argument("--force", action="store_true")
    args = ap.parse_args(argv)
    for f in build(Path(args.out_dir), force=args.force):
        print(f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
