"""The layout's rules: the import names resolve from the tree itself (README.md,
Import names), and units never reach up into the master."""
import ast
import re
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


# issue 21's done-when: `grep -rniwE "plant|chaser|target|camera|sc1|sc2" master` finds
# nothing outside docs and tests. Whole words in any case, as grep -w reads them ("_" is
# part of a word: camera_frame is not a hit, sc1-geo is), with the plurals and the
# scenario names added.
_SPACECRAFT_WORDS = re.compile(r"\b(plants?|chasers?|targets?|cameras?|sc1|sc2|sc1_geo|sc2_leo)\b",
                               re.IGNORECASE)
# The hits that stay, each its file and exact (stripped) line, with the reason; any other
# hit fails, and so does an exception whose line is gone (the list stays exact).
_ALLOWED_HITS = {
    ("master/lifecycle.py",
     'self._thread = threading.Thread(target=self._watch, name="proxops-watchdog", daemon=True)'):
        "Python's keyword: threading.Thread(target=...) names the function the thread runs",
    ("master/ssp.py",
     'mapping = {conv[1](e.get("source")): conv[1](e.get("target"))'):
        "the SSP standard's attribute: ssc:MapEntry source/target (SSP 1.0, SystemStructureCommon)",
    ("master/ssp.py",
     'source, renamed = entry.get("source"), entry.get("target")'):
        "the SSP standard's attribute: ssm:MappingEntry source/target (SSP 1.0, ParameterMapping)",
}


def _spacecraft_hits(root: Path) -> dict:
    """(file, stripped line) -> line numbers of every line of master/**/*.py (tests left
    out) holding one of the words."""
    hits: dict = {}
    for p in sorted((root / "master").rglob("*.py")):
        if "tests" in p.relative_to(root).parts:
            continue
        for n, line in enumerate(p.read_text().splitlines(), 1):
            if _SPACECRAFT_WORDS.search(line):
                hits.setdefault((p.relative_to(root).as_posix(), line.strip()), []).append(n)
    return hits


def test_the_master_names_no_spacecraft():
    hits = _spacecraft_hits(ROOT)
    new = [f"{f}:{','.join(map(str, ns))}: {line}" for (f, line), ns in hits.items()
           if (f, line) not in _ALLOWED_HITS]
    assert not new, "spacecraft words in master/:\n" + "\n".join(new)
    gone = [f"{f}: {line}" for f, line in _ALLOWED_HITS if (f, line) not in hits]
    assert not gone, "allowed exceptions no longer in master/ (remove them from the list):\n" + \
        "\n".join(gone)


def test_the_spacecraft_grep_sees_what_it_should(tmp_path):
    # the oracle: a tree with hits in each form, an allowed line, and look-alikes that are
    # no hit (a word inside an identifier, a test folder)
    (tmp_path / "master" / "tests").mkdir(parents=True)
    (tmp_path / "master" / "a.py").write_text(
        "x = 1  # the Chaser\nrun('SC2-LEO')\ncameras = []\ncamera_frame(1)\nplantation = 2\n"
        "mass_target_kg = 3\n")
    (tmp_path / "master" / "tests" / "t.py").write_text("plant = 1\n")
    assert _spacecraft_hits(tmp_path) == {("master/a.py", "x = 1  # the Chaser"): [1],
                                          ("master/a.py", "run('SC2-LEO')"): [2],
                                          ("master/a.py", "cameras = []"): [3]}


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
