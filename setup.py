"""Package map: the repository keeps the design-card layout (`master/`, `units/` at
the top level) while both install as subpackages of one import name, `proxops`.

Everything else about the distribution is in pyproject.toml.
"""
from pathlib import Path

from setuptools import setup

# contract/: the slot-contract parser both master/ and units/ import (neither imports the other)
ROOTS = ("master", "units", "contract")
DATA_PATTERNS = ["*.toml", "*.md", "*.c", "*.h", "*.json", "*.xml", "*.png", "*.txt"]


def _data_patterns(package_dir: Path) -> list[str]:
    """DATA_PATTERNS for the package's own folder and for every folder below it that is
    no package itself (a C model's src/, the shared glue's c/): setuptools ships a
    package's data only from globs relative to it, and without these a non-editable
    install could not build the C FMUs."""
    patterns = list(DATA_PATTERNS)
    for sub in sorted(p for p in package_dir.rglob("*") if p.is_dir()):
        rel = sub.relative_to(package_dir)
        if "tests" in rel.parts or "__pycache__" in rel.parts or (sub / "__init__.py").exists() \
                or any((package_dir / Path(*rel.parts[:k]) / "__init__.py").exists()
                       for k in range(1, len(rel.parts))):
            continue
        patterns += [f"{rel.as_posix()}/{pattern}" for pattern in DATA_PATTERNS]
    return patterns


def _packages():
    packages, package_dir = [], {}
    for root in ROOTS:
        for init in sorted(Path(root).rglob("__init__.py")):
            rel = init.parent
            if "tests" in rel.parts:
                continue
            name = "proxops." + ".".join(rel.parts)
            packages.append(name)
            package_dir[name] = str(rel)
    return packages, package_dir


packages, package_dir = _packages()
setup(
    packages=packages,
    package_dir=package_dir,
    package_data={name: _data_patterns(Path(package_dir[name])) for name in packages},
)
