"""The layout's rules that imports alone can break: units never reach up into the master."""
import ast
from pathlib import Path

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


def test_the_scan_sees_relative_and_absolute_imports():
    # the oracle: source placed like a unit's module, importing the master both ways
    found = _imported_modules("from ...master import runner\nimport proxops.master.report\n"
                              "from . import model\n", Path("units/camera/probe.py"))
    assert "proxops.units.camera.model" in found
    assert "proxops.master.runner" in found and "proxops.master.report" in found
    assert len(_unit_code()) > 50   # the scan reads the units' code, not an empty folder
