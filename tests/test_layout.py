"""The layout's rules: the import names resolve from the tree itself (README.md,
Import names), and units never reach up into the master."""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _imported_modules(source: str, rel: Path) -> list[str]:
    """Absolute names of every module a file at ``rel`` (from the repository root)
    imports, relative imports resolved against its place under proxops.*."""
    package = ["proxops", *rel.parent.parts]
    names = []
    for node in ast.walk(ast.parse(source, str(rel))):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            names += [mod] + [f"{mod}.{a.name}" for a in node.names]
    return names


def _unit_code() -> list[Path]:
    # a unit's tests may drive it through the master (proxops check, a run); its code may not
    return [p for p in sorted((ROOT / "units").rglob("*.py")) if "tests" not in p.parts]


def test_no_unit_code_imports_the_master():
    offenders = [f"{p.relative_to(ROOT)}: {m}" for p in _unit_code()
                 for m in _imported_modules(p.read_text(), p.relative_to(ROOT))
                 if m == "proxops.master" or m.startswith("proxops.master.")]
    assert not offenders, "units import the master:\n" + "\n".join(offenders)


def test_no_master_code_imports_the_units():
    # the master finds units through the catalog entry point only (master/catalog.py)
    code = [p for p in sorted((ROOT / "master").rglob("*.py")) if "tests" not in p.parts]
    offenders = [f"{p.relative_to(ROOT)}: {m}" for p in code
                 for m in _imported_modules(p.read_text(), p.relative_to(ROOT))
                 if m == "proxops.units" or m.startswith("proxops.units.")]
    assert not offenders, "the master imports units:\n" + "\n".join(offenders)


def test_the_scan_sees_relative_and_absolute_imports():
    # the oracle: source placed like a unit's module, importing the master both ways
    found = _imported_modules("from ...master import runner\nimport proxops.master.report\n"
                              "from . import model\n", Path("units/camera/probe.py"))
    assert "proxops.units.camera.model" in found
    assert "proxops.master.runner" in found and "proxops.master.report" in found
    assert len(_unit_code()) > 50   # the scan reads the units' code, not an empty folder


def _roots() -> list[str]:
    """setup.py's ROOTS: the folders installed as proxops.<folder>."""
    tree = ast.parse((ROOT / "setup.py").read_text())
    (value,) = [n.value for n in tree.body if isinstance(n, ast.Assign)
                and any(getattr(t, "id", None) == "ROOTS" for t in n.targets)]
    return list(ast.literal_eval(value))


def test_every_installed_folder_has_its_link():
    assert set(_roots()) == {"master", "units", "contract"}
    for root in _roots():
        link = ROOT / "proxops" / root
        assert link.is_symlink() and link.resolve() == ROOT / root


def test_a_bare_interpreter_with_only_the_repository_imports_the_real_files():
    # -I -S: no site-packages, so no installed proxops and no editable-install hook
    code = ("import sys, importlib.util as u; sys.path.insert(0, sys.argv[1]); "
            "import proxops.contract; "
            "print(u.find_spec('proxops.master.runner').origin); print(proxops.contract.__file__)")
    out = subprocess.run([sys.executable, "-I", "-S", "-c", code, str(ROOT)], capture_output=True,
                         text=True, timeout=60, cwd="/")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [str(ROOT / "master" / "runner.py"),
                                  str(ROOT / "contract" / "__init__.py")]


@pytest.mark.parametrize("on_path", [True, False])
def test_a_static_resolver_finds_the_master_from_the_tree(on_path):
    import jedi
    source = "import proxops.master.runner as runner\nrunner.run_scenario\n"
    project = jedi.Project(ROOT, added_sys_path=[str(ROOT)] if on_path else [],
                           smart_sys_path=False)
    script = jedi.Script(source, path=ROOT / "probe.py", project=project,
                         environment=jedi.create_environment(sys.executable, safe=False))
    found = [d.module_path.resolve() for d in script.goto(2, 8, follow_imports=True)]
    # found through the tree, and only through it: the installed package is an import
    # hook no static reader can follow
    assert found == ([ROOT / "master" / "runner.py"] if on_path else [])


def test_the_master_names_no_spacecraft():
    # "target" stays out: there it is the standards' and Python's word (an SSP
    # connection's target, a dispersion's target parameter, Thread(target=...));
    # the 3-D scene's view is a "pinhole" (Foxglove's schema CameraCalibration is
    # one word, not matched)
    import re
    word = re.compile(r"\b(plant|chaser|camera|sc1|sc2|sc1_geo|sc2_leo)\b", re.IGNORECASE)
    hits = [f"{p.relative_to(ROOT)}:{n}: {line.strip()}"
            for p in sorted((ROOT / "master").rglob("*.py")) if "tests" not in p.parts
            for n, line in enumerate(p.read_text().splitlines(), 1) if word.search(line)]
    assert not hits, "spacecraft words in master/:\n" + "\n".join(hits)


def test_every_c_source_is_package_data(monkeypatch):
    # a non-editable install (`pip install .`) must carry the C sources the build
    # compiles: the shared FMI glue (contract/cfmu/c) and each C model's src/
    import fnmatch
    import runpy

    import setuptools
    given = {}
    monkeypatch.setattr(setuptools, "setup", lambda **kw: given.update(kw))
    monkeypatch.chdir(ROOT)
    runpy.run_path(str(ROOT / "setup.py"))
    folders = {Path(d): name for name, d in given["package_dir"].items()}
    sources = [p.relative_to(ROOT) for root in ("master", "units", "contract")
               for ext in ("*.c", "*.h") for p in (ROOT / root).rglob(ext) if "tests" not in p.parts]
    assert any(p.parts[:3] == ("contract", "cfmu", "c") for p in sources)

    def shipped(source: Path) -> bool:
        for folder, name in folders.items():
            if source.is_relative_to(folder):
                rel = source.relative_to(folder).as_posix()
                if any(fnmatch.fnmatch(rel, pat) and rel.count("/") == pat.count("/")
                       for pat in given["package_data"][name]):
                    return True
        return False

    missing = [str(p) for p in sources if not shipped(p)]
    assert not missing, "C sources a non-editable install leaves out: " + ", ".join(missing)
