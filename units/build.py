"""Build every unit's FMU: ``proxops build`` / ``python -m proxops.units.build``.

Units are found by scanning ``units/*/unit.toml``:

* ``kind = "pythonfmu"``: a thin slave script with a unique name
  (``proxops_<unit>.py``, defining the unique class ``proxops_<unit>``) is
  generated and packed by pythonfmu's FmuBuilder into ``<out>/<unit>.fmu``.
  Unique names matter: pythonfmu FMUs share the host's interpreter, and two
  FMUs whose scripts had the same module name could not live in one process.
  The modelDescription is the project's one writer's
  (`UnitSlave.model_description`, proxops.contract.cfmu.model_description): pythonfmu's
  builder serialises its tree, the build puts the writer's text back, and refuses an
  FMU `fmpy validate` rejects.
* ``kind = "c"``: the unit's own ``builder(out_dir, force)`` is called (it builds
  through :mod:`proxops.contract.cfmu`, the one C FMU pipeline).

Builds are incremental: a stamp in ``<out>/.stamps/<unit>.json`` records a hash
of the unit's sources, its slot contract, the shared ``units/common`` code, the
Python files of ``contract/`` (port parser, SI table) and this file; a unit is rebuilt only when that hash changes (or ``force``). An FMU
is written to a temporary file and moved into place with ``os.replace``, so
two processes building at once never leave a half-written FMU behind.
"""
from __future__ import annotations

import argparse
import hashlib
import html
import importlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from proxops.contract.cfmu import BuildError  # one error class for every build (C and Python units)
from proxops.contract.cfmu.model_description import relaid

from .fmu_archive import rewrite_members
from .pythonfmu_backend import BackendPatchError, patch_fmu as patch_backend_fmu
from .common.contract import UNITS_DIR, ContractError, UnitManifest, contract_path, discover_units

FRAMEWORK_DIR = UNITS_DIR / "common"
CONTRACT_DIR = UNITS_DIR.parent / "contract"
# build trees of C units and caches change on every build without changing the unit
_IGNORED_DIRS = {"tests", "__pycache__", "build", "_build"}
_IGNORED_SUFFIXES = {".pyc", ".pyo", ".fmu", ".so", ".o"}




def default_out_dir() -> Path:
    """Where FMUs go: $PROXOPS_FMU_DIR, else ``fmus/`` of the source checkout,
    else a per-user cache folder (an installed, read-only package)."""
    env = os.environ.get("PROXOPS_FMU_DIR")
    if env:
        return Path(env)
    repo = UNITS_DIR.parent
    if (repo / "pyproject.toml").is_file():
        return repo / "fmus"
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return cache / "proxops" / "fmus"


# ------------------------------------------------------------------ stamps

def _source_files(folder: Path):
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder)
        folders = rel.parts[:-1]
        if path.is_file() and not (_IGNORED_DIRS & set(folders)) \
                and not any(f.startswith(".") for f in folders) \
                and path.suffix not in _IGNORED_SUFFIXES:
            yield path


def source_hash(manifest: UnitManifest) -> str:
    """Hash of everything an FMU of this unit is built from."""
    digest = hashlib.sha256()
    files = list(_source_files(Path(manifest.directory).resolve())) + list(_source_files(FRAMEWORK_DIR))
    # the contract package (port parser, SI table) is bundled into and generates the FMU's interface
    files += [p for p in _source_files(CONTRACT_DIR) if p.suffix == ".py"]
    files.append(Path(__file__).resolve())
    files.append(Path(__file__).with_name("pythonfmu_backend.py").resolve())
    try:
        files.append(contract_path(manifest.slot))
    except ContractError:
        pass   # a slot without a contract (e.g. the plant's own build) is allowed
    for path in dict.fromkeys(files):
        label = path.relative_to(UNITS_DIR) if path.is_relative_to(UNITS_DIR) \
            else Path("contract", path.relative_to(CONTRACT_DIR)) if path.is_relative_to(CONTRACT_DIR) \
            else path.relative_to(manifest.directory)
        try:
            content = path.read_bytes()
        except FileNotFoundError:      # removed while we scan (an editor's temp file)
            continue
        digest.update(str(label).encode())
        digest.update(b"\0")
        digest.update(content)
        digest.update(b"\0")
    import pythonfmu
    digest.update(f"pythonfmu {pythonfmu.__version__}".encode())
    return digest.hexdigest()


def _stamp_path(out_dir: Path, name: str) -> Path:
    return out_dir / ".stamps" / f"{name}.json"


def _is_up_to_date(manifest: UnitManifest, out_dir: Path, digest: str) -> bool:
    try:
        stamp = json.loads(_stamp_path(out_dir, manifest.name).read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return False
    return stamp.get("hash") == digest and all(
        (out_dir / f).is_file() for f in stamp.get("fmus", []))


def _write_stamp(out_dir: Path, name: str, digest: str, fmus: list[Path]):
    path = _stamp_path(out_dir, name)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"hash": digest, "fmus": [f.name for f in fmus], "built_at": time.time()}
    _atomic_write(path, json.dumps(data, indent=1).encode())


def _atomic_write(path: Path, data: bytes):
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


# ------------------------------------------------------------------ python units

def model_identifier(unit_name: str) -> str:
    """The unique module/class name of a Python unit's FMU (also its binary name)."""
    return f"proxops_{unit_name}"


def slave_class(manifest: UnitManifest):
    """Import the slave class a unit.toml names; a clear error if it is wrong."""
    from .common.fmu_slave import UnitSlave
    module_name, _, class_name = manifest.slave.partition(":")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:
        raise BuildError(f"unit {manifest.name!r} ({manifest.path}): cannot import "
                         f"slave module {module_name!r}: {type(exc).__name__}: {exc}") from exc
    cls = getattr(module, class_name, None)
    if cls is None:
        raise BuildError(f"unit {manifest.name!r} ({manifest.path}): module {module_name!r} "
                         f"has no class {class_name!r}")
    if not (isinstance(cls, type) and issubclass(cls, UnitSlave)):
        raise BuildError(f"unit {manifest.name!r} ({manifest.path}): {manifest.slave} "
                         f"is not a UnitSlave subclass")
    if cls.slot != manifest.slot:
        raise BuildError(f"unit {manifest.name!r} ({manifest.path}): unit.toml says slot "
                         f"{manifest.slot!r} but {class_name}.slot is {cls.slot!r}")
    return cls


def slave_script(manifest: UnitManifest) -> str:
    """The generated entry-point script: one import, one uniquely named class.

    It records the unit's interface digest: an FMU whose unit code has since
    changed its ports refuses to instantiate instead of mixing up variables.
    """
    module_name, _, class_name = manifest.slave.partition(":")
    digest = slave_class(manifest).interface_digest()
    ident = model_identifier(manifest.name)
    # The unit's module is imported under an alias (not `from .. import Class`)
    # so the script holds exactly one Fmi2Slave class, the one pythonfmu must find.
    return (f'"""FMU entry point of proxops unit {manifest.name!r}, generated by '
            f'proxops.units.build: do not edit."""\n'
            f"import ctypes as _ctypes\n\n"
            f"{_BUNDLE_PATH}\n\n"
            f"import {module_name} as _unit_module\n\n"
            f"{_REFCOUNT_WORKAROUND}\n\n"
            f"class {ident}(_unit_module.{class_name}):\n"
            f"    unit_name = {manifest.name!r}\n"
            f"    built_interface = {digest!r}\n")


# The FMU carries its unit's code under resources/proxops (see bundle_files). When
# proxops.units is already imported -- the installed project, or the bundle of
# another of our FMUs loaded earlier in this process -- this FMU's bundle is
# appended to that package's search path, so its unit is found either way and an
# installed copy still comes first.
_BUNDLE_PATH = '''import os as _os
import sys as _sys
_bundle = _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), "proxops", "units")
_units = _sys.modules.get("proxops.units")
if _units is not None and _os.path.isdir(_bundle) and _bundle not in list(_units.__path__):
    _units.__path__.append(_bundle)'''

# pythonfmu 0.7's binary (findClass in PySlaveInstance.cpp) re-executes this
# script in the module's namespace on every fmi2Instantiate and then calls
# Py_DECREF on the module dict it only borrowed. Without compensation the dict
# is freed after a few instantiations and the next one fails ("bad argument to
# internal function") or crashes. Running the script is exactly what comes with
# each faulty decrement, so the script takes one extra reference each time it
# runs (the import itself adds one surplus reference, which is harmless).
_REFCOUNT_WORKAROUND = "_ctypes.pythonapi.Py_IncRef(_ctypes.py_object(globals()))"


# ------------------------------------------------------- self-contained FMUs

# A unit FMU carries its own code: resources/proxops/ holds the unit's package,
# units/common, the slot contract (read at instantiation), every other
# proxops.units package its code imports and the contract parser
# (proxops.contract); resources/requirements.txt names the third-party packages
# that code imports, at the versions it was built and tested with (pythonfmu's
# convention, read by `pythonfmu deploy`). The FMU then loads in any Python that
# has those packages, without this project installed. (In a process where
# proxops is installed, Python finds the installed copy first: the same code.)
_BUNDLE_SUFFIXES = {".py", ".toml"}
_NOT_BUNDLED = {"proxops", "pythonfmu", "pythonfmu3"}


def _imports(path: Path) -> set[str]:
    """Absolute module names a Python file imports (relative imports resolved)."""
    import ast
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    rel = path.resolve().relative_to(UNITS_DIR.parent)
    package = ["proxops", *rel.parts[:-1]]     # the folder names are the import names
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
                found.add(mod)
                found.update(f"{mod}.{a.name}" for a in node.names)   # from . import quaternion
            elif node.module:
                found.add(node.module)
                found.update(f"{node.module}.{a.name}" for a in node.names)
    return found


def _module_file(mod: str) -> Path | None:
    """The source file of a proxops.units.* / proxops.contract module, or None."""
    parts = mod.split(".")
    if parts[:2] == ["proxops", "contract"]:
        base = UNITS_DIR.parent / "contract" / Path(*parts[2:]) if len(parts) > 2 else \
            UNITS_DIR.parent / "contract"
    elif parts[:2] == ["proxops", "units"]:
        base = UNITS_DIR / Path(*parts[2:]) if len(parts) > 2 else UNITS_DIR
    else:
        return None
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    return None


def _archive_name(f: Path) -> str | None:
    """Where a project file goes under resources/ (None: outside units/ and contract/,
    e.g. a unit a test defines in a temporary folder, which imports it by path)."""
    try:
        rel = f.resolve().relative_to(UNITS_DIR.parent)
    except ValueError:
        return None
    if rel.parts[0] not in ("units", "contract"):
        return None
    return "/".join(["proxops", *rel.parts])


def bundle_files(manifest: UnitManifest) -> tuple[dict[str, Path], set[str]]:
    """(archive path under resources/ -> source file, third-party top-level modules)
    for a Python unit: its slave module and every proxops module it imports, in
    closure, with their packages' __init__ files, plus the unit's and its slot's
    TOML files."""
    files: dict[str, Path] = {}
    third_party: set[str] = set()
    todo = [_module_file(manifest.slave.partition(":")[0])]
    # whole folders besides the import closure: the unit's, its slot's and units/common
    # (a checker in a process where this copy is the first proxops found imports the
    # slot's behavioural checks from it); requirements come from the closure alone
    for folder in {manifest.directory, contract_path(manifest.slot).parent, FRAMEWORK_DIR}:
        for f in sorted(folder.rglob("*")):
            rel = f.relative_to(folder)
            if f.is_file() and f.suffix in _BUNDLE_SUFFIXES and _archive_name(f) and \
                    not any(part in _IGNORED_DIRS for part in rel.parts):
                files[_archive_name(f)] = f
    seen: set[Path] = set()
    while todo:
        f = todo.pop()
        if f is None or f in seen:
            continue
        seen.add(f)
        if _archive_name(f) is None:
            continue
        files[_archive_name(f)] = f
        # the packages on the way down, so the modules import as they do here
        for parent in f.parents:
            if parent == UNITS_DIR.parent:
                break
            init = parent / "__init__.py"
            if init.is_file() and init not in seen:
                todo.append(init)
        for mod in _imports(f):
            top = mod.split(".")[0]
            if top == "proxops":
                todo.append(_module_file(mod))
            elif top not in _NOT_BUNDLED and top not in sys.stdlib_module_names:
                third_party.add(top)
    return files, third_party


# import name -> distribution, where the distribution's metadata does not say it
_DISTRIBUTIONS = {"pinocchio": "pin", "cv2": "opencv-python-headless"}


def requirements_txt(modules: set[str]) -> str:
    """One ``name==version`` line per distribution providing the modules (as installed)."""
    from importlib.metadata import packages_distributions, version
    dists = packages_distributions()
    lines = set()
    for mod in sorted(modules):
        for dist in dists.get(mod) or [_DISTRIBUTIONS.get(mod, mod)]:
            try:
                lines.add(f"{dist}=={version(dist)}")
            except Exception:
                raise BuildError(f"the unit code imports {mod!r}, which no installed "
                                 "distribution provides") from None
    return "".join(f"{line}\n" for line in sorted(lines, key=str.lower))


def _stage_bundle(manifest: UnitManifest, tmp: Path) -> list[Path]:
    """The project files for pythonfmu's builder: a proxops/ tree and requirements.txt."""
    files, modules = bundle_files(manifest)
    top = tmp / "bundle" / "proxops"
    for arc, src in files.items():
        dst = top.parent / arc
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst)
    req = tmp / "bundle" / "requirements.txt"
    req.write_text(f"# third-party packages the code under resources/proxops imports "
                   f"(unit {manifest.name})\n" + requirements_txt(modules))
    return [top, req]


def _build_python_unit(manifest: UnitManifest, out_dir: Path) -> list[Path]:
    from fmpy.validation import validate_fmu
    from pythonfmu.builder import FmuBuilder

    slave_class(manifest)        # fail early, with the unit's name, on a bad reference
    ident = model_identifier(manifest.name)
    final = out_dir / f"{manifest.name}.fmu"
    # The FMU is staged next to its final place (same file system, a name
    # git ignores) so that os.replace is atomic.
    fd, staged = tempfile.mkstemp(dir=out_dir, prefix=f".{manifest.name}.", suffix=".fmu")
    os.close(fd)
    staged = Path(staged)
    try:
        with tempfile.TemporaryDirectory(prefix=f"proxops-build-{manifest.name}-") as tmp:
            script = Path(tmp) / "src" / f"{ident}.py"
            script.parent.mkdir()
            script.write_text(slave_script(manifest))
            docs = _documentation(manifest, Path(tmp) / "documentation")
            sys.modules.pop(ident, None)   # never reuse a script module from an earlier build
            try:
                FmuBuilder.build_FMU(script, dest=staged, documentation_folder=docs,
                                     project_files=_stage_bundle(manifest, Path(tmp)))
            except Exception as exc:
                raise BuildError(f"unit {manifest.name!r}: pythonfmu build failed: "
                                 f"{type(exc).__name__}: {exc}") from exc
            finally:
                sys.modules.pop(ident, None)
                while str(script.parent) in sys.path:
                    sys.path.remove(str(script.parent))
        _model_description_as_written(staged)
        try:
            patch_backend_fmu(staged)    # pythonfmu 0.7.0's exit-time double release (issue 16)
        except BackendPatchError as exc:
            raise BuildError(f"unit {manifest.name!r}: {exc}") from exc
        problems = validate_fmu(str(staged))
        if problems:
            raise BuildError(f"unit {manifest.name!r}: the built FMU fails validation:\n  "
                             + "\n  ".join(problems))
        os.chmod(staged, 0o644)         # mkstemp makes it private; an FMU is not
        os.replace(staged, final)
    finally:
        if staged.exists():
            staged.unlink()
    return [final]


def _model_description_as_written(fmu: Path):
    """pythonfmu's builder writes the tree UnitSlave.to_xml gives it through minidom;
    the FMU gets the one writer's own text instead (same content, its layout)."""
    rewrite_members(fmu, lambda name, data: (relaid(data).encode(), 1)
                    if name == "modelDescription.xml" else (data, 0))


def _documentation(manifest: UnitManifest, folder: Path) -> Path:
    """The FMU's documentation/ folder: the unit README (also as index.html, the
    FMI entry point) and the slot contract, so a third party holding only the
    FMU knows what it models and which slot it fills."""
    folder.mkdir()
    readme = manifest.directory / "README.md"
    text = readme.read_text() if readme.is_file() else f"# {manifest.name}\n\n{manifest.summary}\n"
    (folder / "README.md").write_text(text)
    (folder / "index.html").write_text(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\">"
        f"<title>{html.escape(manifest.name)}</title></head>\n"
        f"<body><pre>{html.escape(text)}</pre></body></html>\n")
    try:
        shutil.copy2(contract_path(manifest.slot), folder / "contract.toml")
    except ContractError:
        pass
    return folder


# ------------------------------------------------------------------ C units

def _build_c_unit(manifest: UnitManifest, out_dir: Path, force: bool) -> list[Path]:
    module_name, _, func_name = manifest.builder.partition(":")
    try:
        builder = getattr(importlib.import_module(module_name), func_name)
    except (ImportError, AttributeError) as exc:
        raise BuildError(f"unit {manifest.name!r} ({manifest.path}): cannot load builder "
                         f"{manifest.builder!r}: {exc}") from exc
    try:
        built = [Path(p) for p in builder(out_dir, force=force)]
    except Exception as exc:
        raise BuildError(f"unit {manifest.name!r}: its builder {manifest.builder} failed: "
                         f"{type(exc).__name__}: {exc}") from exc
    missing = [f for f in manifest.fmus if not (out_dir / f).is_file()]
    if missing:
        raise BuildError(f"unit {manifest.name!r}: builder {manifest.builder} did not produce "
                         f"{', '.join(missing)} in the output folder")
    return [out_dir / f for f in manifest.fmus] + [p for p in built if p.name not in manifest.fmus]


# ------------------------------------------------------------------ public API

def fmu_names(manifest: UnitManifest) -> list[str]:
    """FMU file names a unit produces; the first is its primary FMU."""
    return list(manifest.fmus) if manifest.kind == "c" else [f"{manifest.name}.fmu"]


def build_manifest(manifest: UnitManifest, out_dir: Path | None = None,
                   force: bool = False) -> tuple[list[Path], bool]:
    """Build one unit if needed; returns (FMU paths, whether it was rebuilt)."""
    out_dir = Path(out_dir or default_out_dir())
    out_dir.mkdir(parents=True, exist_ok=True)
    digest = source_hash(manifest)
    if not force and _is_up_to_date(manifest, out_dir, digest):
        return [out_dir / f for f in fmu_names(manifest)], False
    if manifest.kind == "pythonfmu":
        fmus = _build_python_unit(manifest, out_dir)
    else:
        fmus = _build_c_unit(manifest, out_dir, force)
    _write_stamp(out_dir, manifest.name, digest, fmus)
    return fmus, True


def _select(only) -> dict[str, UnitManifest]:
    units = discover_units()
    if only is None:
        return units
    names = [only] if isinstance(only, str) else list(only)
    unknown = [n for n in names if n not in units]
    if unknown:
        raise BuildError(f"unknown unit(s) {', '.join(unknown)} "
                         f"(units: {', '.join(sorted(units))})")
    return {n: units[n] for n in names}


def build_all(out_dir: Path | None = None, force: bool = False, only=None,
              report=None) -> dict[str, list[Path]]:
    """Build every unit (or those named in ``only``); returns name -> FMU paths.

    ``report(name, fmus, rebuilt)`` is called after each unit, if given. A unit
    that fails does not stop the others; afterwards one BuildError lists every
    failure.
    """
    results, failures = {}, []
    for name, manifest in _select(only).items():
        try:
            fmus, rebuilt = build_manifest(manifest, out_dir, force)
        except (BuildError, ContractError) as exc:
            failures.append(str(exc))
            continue
        results[name] = fmus
        if report:
            report(name, fmus, rebuilt)
    if failures:
        built = ", ".join(results) or "none"
        raise BuildError(f"{len(failures)} unit(s) failed to build (built: {built}):\n"
                         + "\n".join(failures))
    return results


def build_unit(name: str, out_dir: Path | None = None, force: bool = False) -> Path:
    """Build one unit if needed and return its primary FMU."""
    manifest = _select([name])[name]
    return build_manifest(manifest, out_dir, force)[0][0]


# ------------------------------------------------------------ pythonfmu3 (FMI 3.0)

# pythonfmu3 0.3.4 (the last release) sets array inputs with
# ``np.reshape(v, newshape=...)``; numpy 2.1 deprecated that keyword and numpy 2.4
# removed it, so an FMI 3.0 FMU with an array input fails in its first set call.
# pythonfmu3 bundles its own package into the FMU's resources/ (put first on the
# FMU's sys.path), so the fix is made there, in the archive, at build time: the
# shape is passed positionally, which every numpy accepts.
_NEWSHAPE_RE = re.compile(r"np\.reshape\(([^,()]+),\s*newshape=")


def patch_pythonfmu3_fmu(fmu: Path) -> int:
    """Fix the bundled pythonfmu3 of an FMI 3.0 FMU for numpy >= 2.4, in place.

    Returns how many call sites were changed (0: nothing to fix, e.g. a fixed
    pythonfmu3 release, or already patched)."""

    def fix_member(name: str, data: bytes):
        if name.startswith("resources/pythonfmu3/") and name.endswith(".py"):
            text, n = _NEWSHAPE_RE.subn(r"np.reshape(\1, ", data.decode("utf-8"))
            return (text.encode("utf-8"), n) if n else (data, 0)
        return data, 0

    return rewrite_members(fmu, fix_member)


def build_pythonfmu3(script: Path, out_dir: Path, *extra: Path) -> Path:
    """``pythonfmu3 build -f script -d out_dir [extra files]``, then the numpy fix.

    The slave module may use only what it bundles (``extra``) and what the host
    Python has installed; the FMU is written to ``out_dir/<script stem>.fmu``."""
    script, out_dir = Path(script), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "pythonfmu3", "build", "-f", str(script), "-d", str(out_dir),
           *map(str, extra)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    fmu = out_dir / f"{script.stem}.fmu"
    if done.returncode != 0 or not fmu.is_file():
        tail = (done.stderr or done.stdout).strip().splitlines()[-1:] or ["no output"]
        raise BuildError(f"{script}: pythonfmu3 build failed: {tail[0]}")
    patch_pythonfmu3_fmu(fmu)
    return fmu


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m proxops.units.build",
                                     description="Build the FMUs of the proxops units.")
    parser.add_argument("units", nargs="*", help="unit names (default: all)")
    parser.add_argument("--pythonfmu3", type=Path, default=None, metavar="SCRIPT.py",
                        help="instead: build an FMI 3.0 FMU of your own pythonfmu3 slave script "
                             "(with the numpy >= 2.4 fix) into --out (default: current folder)")
    parser.add_argument("--force", action="store_true", help="rebuild even if up to date")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: fmus/ of the checkout, or $PROXOPS_FMU_DIR)")
    args = parser.parse_args(argv)
    if args.pythonfmu3 is not None:
        try:
            print(build_pythonfmu3(args.pythonfmu3, args.out or Path.cwd()))
        except BuildError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        return 0

    def report(name, fmus, rebuilt):
        state = "built" if rebuilt else "up to date"
        print(f"{name:24s} {state:10s} {', '.join(str(f) for f in fmus)}")

    try:
        build_all(args.out, force=args.force, only=args.units or None, report=report)
    except (BuildError, ContractError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
