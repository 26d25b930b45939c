"""The one build pipeline of every C FMU of proxops (compile, pack, stamp) and
the shared FMI glue of its own C models (``c/``: :data:`GLUE_DIR`).

The plant, the decoupled controller, the demo FMUs and the test FMUs of
``tests/`` are all built here: compiled with the system C compiler (``$CC``,
else ``cc``/``gcc``) against the FMI 2.0/3.0 headers shipped inside the
installed FMPy package, and packed into an FMU whose ``binaries/`` folder is
the build machine's (FMPy's ``platform`` for FMI 1.0/2.0, ``platform_tuple``
for FMI 3.0; e.g. ``linux64`` and ``x86_64-linux``). Any failure raises
:class:`BuildError`, whose one-line head names the FMU and the cause.

FMUs are written to a temporary file and moved into place (``os.replace``), so a
concurrent reader never sees half an archive. A build whose inputs did not
change is skipped through a stamp file (:func:`up_to_date`, :func:`write_stamp`).
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path
from typing import Iterable, Mapping

#: the shared FMI glue: a C model gives config.h + model.c, these give the FMI API (cfmu_glue.h)
GLUE_DIR = Path(__file__).resolve().parent / "c"
GLUE_HEADERS = (GLUE_DIR / "cfmu_glue.h",)


def glue_sources(fmi_version: int | str) -> list[Path]:
    """The glue's C files for one FMI version (2 or 3): compile them with the model's."""
    return [GLUE_DIR / "cfmu_glue.c", GLUE_DIR / f"cfmu_fmi{str(fmi_version)[0]}.c"]


#: warnings on, hidden symbols (only the FMI functions are exported), C11
DEFAULT_CFLAGS = ("-shared", "-fPIC", "-O2", "-std=c11", "-Wall", "-Wextra", "-fvisibility=hidden")


class BuildError(RuntimeError):
    """A C FMU could not be built; the message's first line names the FMU and the cause."""


def fmi_headers() -> Path:
    """The folder of FMPy's FMI 2.0 and 3.0 headers (``fmpy/c-code``)."""
    import fmpy
    path = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (path / "fmi2Functions.h").is_file() or not (path / "fmi3Functions.h").is_file():
        raise BuildError(f"FMI headers not found in the installed FMPy package ({path.name}/ of fmpy)")
    return path


def binaries_folder(fmi_version: int | str) -> str:
    """``binaries/<folder>`` of this machine for an FMI version (1, 2 or 3)."""
    import fmpy
    major = int(str(fmi_version)[0])
    return fmpy.platform_tuple if major >= 3 else fmpy.platform


def library_name(identifier: str) -> str:
    """The shared library file of a model identifier on this machine (``id.so``, ``id.dylib``, ``id.dll``)."""
    import fmpy
    return identifier + fmpy.sharedLibraryExtension


def compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc or not shutil.which(cc):
        raise BuildError(f"no C compiler found (CC={os.environ.get('CC', '')!r}; set CC or install gcc)")
    return cc


def compile_library(what: str, sources: Iterable[Path], output: Path, *,
                    include_dirs: Iterable[Path] = (), defines: Iterable[str] = (),
                    cflags: Iterable[str] = DEFAULT_CFLAGS, libs: Iterable[str] = ("m",)) -> Path:
    """Compile C sources into one shared library (FMPy's FMI headers on the include path).

    ``what`` names the FMU in the error message; ``defines`` are ``NAME`` or
    ``NAME=VALUE`` (passed as ``-D``).
    """
    output = Path(output)
    cmd = [compiler(), *cflags, *[f"-I{d}" for d in include_dirs], f"-I{fmi_headers()}",
           *[f"-D{d}" for d in defines], *map(str, sources), "-o", str(output), *[f"-l{lib}" for lib in libs]]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"{what}: compiling {output.name} failed (exit {proc.returncode}):\n"
                         f"{' '.join(cmd)}\n{proc.stderr[-4000:]}")
    return output


Member = Path | bytes | str


def pack_fmu(target: Path, model_description: str | bytes, *, identifier: str, fmi_version: int | str,
             library: Path | None, files: Mapping[str, Member] = {}) -> Path:
    """Zip an FMU: modelDescription.xml, the library under this machine's
    ``binaries/<platform>/`` and every other member of ``files`` (archive
    name -> a file's path, or its content as bytes or text). Atomic."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    staged = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    try:
        with zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", model_description)
            if library is not None:
                z.write(library, f"binaries/{binaries_folder(fmi_version)}/{library_name(identifier)}")
            for name, member in files.items():
                if isinstance(member, Path):
                    z.write(member, name)
                else:
                    z.writestr(name, member)
        os.replace(staged, target)
    finally:
        staged.unlink(missing_ok=True)
    return target


def build_fmu(target: Path, model_description: str | bytes, *, identifier: str, fmi_version: int | str,
              sources: Iterable[Path], include_dirs: Iterable[Path] = (), defines: Iterable[str] = (),
              cflags: Iterable[str] = DEFAULT_CFLAGS, libs: Iterable[str] = ("m",),
              files: Mapping[str, Member] = {}) -> Path:
    """Compile ``sources`` and pack the FMU at ``target`` (see :func:`pack_fmu`)."""
    target = Path(target)
    with tempfile.TemporaryDirectory(prefix="proxops-cfmu-") as tmp:
        lib = compile_library(target.name, list(sources), Path(tmp) / library_name(identifier),
                              include_dirs=include_dirs, defines=defines, cflags=cflags, libs=libs)
        return pack_fmu(target, model_description, identifier=identifier, fmi_version=fmi_version,
                        library=lib, files=files)


# ------------------------------------------------------------------ stamps

def digest(*parts: Path | bytes | str) -> str:
    """SHA-256 over files (name and content), bytes and text: a build's inputs."""
    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, Path):
            h.update(part.name.encode() + b"\0" + part.read_bytes())
        else:
            h.update(part.encode() if isinstance(part, str) else part)
        h.update(b"\0")
    return h.hexdigest()


def up_to_date(stamp: Path, value: str, outputs: Iterable[Path]) -> bool:
    """True when ``stamp`` holds ``value`` and every output exists."""
    try:
        return Path(stamp).read_text() == value and all(Path(o).exists() for o in outputs)
    except FileNotFoundError:
        return False


def write_stamp(stamp: Path, value: str) -> None:
    stamp = Path(stamp)
    stamp.parent.mkdir(parents=True, exist_ok=True)
    staged = stamp.with_name(f".{stamp.name}.{os.getpid()}.tmp")
    staged.write_text(value)
    os.replace(staged, stamp)
