"""Slot contracts and unit manifests: look up, validate.

A *slot contract* (``units/<slot>/contract.toml``, format in units/README.md)
lists the ports every unit filling the slot must have; it is parsed by
:mod:`proxops.contract`, the one parser the master's checker uses too (this
module re-exports it). A *unit manifest* (``units/<unit>/unit.toml``) says which
slot a unit fills and how it is built.

This module is deliberately pure (tomllib + dataclasses, no pythonfmu, no
numpy): the catalog reads it too, and must not pull in the FMU-building toolchain.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from proxops.contract import si
from proxops.contract import (CAUSALITIES, TYPES, Contract, ContractError, Port,  # noqa: F401
                              UnknownSlotError, load_contract, parse_contract, port_problem,
                              scalar_names)
from proxops.contract import read_toml as _read_toml
from proxops.contract import require as _require
from proxops.contract import unknown_keys as _unknown_keys

_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

#: the ``units/`` folder of the installed project (this file is units/common/contract.py)
UNITS_DIR = Path(__file__).resolve().parent.parent

KINDS = ("pythonfmu", "c")

_UNIT_KEYS = {"name", "slot", "kind", "slave", "builder", "fmus", "summary"}

# ---------------------------------------------------------------- unit manifests

@dataclass(frozen=True)
class UnitManifest:
    """What ``units/<unit>/unit.toml`` declares."""
    name: str
    slot: str
    kind: str
    directory: Path
    summary: str = ""
    slave: str | None = None          # "module:Class" for kind = "pythonfmu"
    builder: str | None = None        # "module:function" for kind = "c"
    fmus: tuple[str, ...] = ()        # FMU file names the builder produces (kind = "c")

    @property
    def path(self) -> Path:
        return self.directory / "unit.toml"


def parse_unit_manifest(data: dict, path: Path) -> UnitManifest:
    where = str(path)
    _unknown_keys(data, _UNIT_KEYS, where)
    name = _require(data, "name", str, where)
    slot = _require(data, "slot", str, where)
    kind = _require(data, "kind", str, where)
    for key, value in (("name", name), ("slot", slot)):
        if not _NAME_RE.match(value):
            raise ContractError(f"{where}: key {key!r} must be an identifier, got {value!r}")
    if kind not in KINDS:
        raise ContractError(f"{where}: key 'kind' must be one of {', '.join(KINDS)}, got {kind!r}")
    summary = data.get("summary", "")
    if not isinstance(summary, str):
        raise ContractError(f"{where}: key 'summary' must be str")
    slave = builder = None
    fmus: tuple[str, ...] = ()
    if kind == "pythonfmu":
        slave = _require(data, "slave", str, where)
        _check_reference(slave, "slave", where)
    else:
        builder = _require(data, "builder", str, where)
        _check_reference(builder, "builder", where)
        raw = _require(data, "fmus", list, where)
        if not raw or not all(isinstance(f, str) and f.endswith(".fmu") for f in raw):
            raise ContractError(f"{where}: key 'fmus' must be a non-empty list of '*.fmu' names")
        fmus = tuple(raw)
    return UnitManifest(name=name, slot=slot, kind=kind, directory=Path(path).parent,
                        summary=summary, slave=slave, builder=builder, fmus=fmus)


def _check_reference(ref: str, key: str, where: str):
    module, _, attr = ref.partition(":")
    if not module or not attr:
        raise ContractError(f"{where}: key {key!r} must look like 'package.module:Name', got {ref!r}")


def load_unit_manifest(path: Path | str) -> UnitManifest:
    path = Path(path).resolve()
    return parse_unit_manifest(_read_toml(path), path)


def discover_units(units_dir: Path | None = None) -> dict[str, UnitManifest]:
    """Every unit declared by ``<units_dir>/*/unit.toml``, by unit name."""
    units_dir = Path(units_dir or UNITS_DIR)
    found: dict[str, UnitManifest] = {}
    for path in sorted(units_dir.glob("*/unit.toml")):
        manifest = load_unit_manifest(path)
        if manifest.name in found:
            raise ContractError(f"{path}: unit name {manifest.name!r} is also used by "
                                f"{found[manifest.name].path}")
        found[manifest.name] = manifest
    return found


def contract_paths(units_dir: Path | None = None) -> dict[str, Path]:
    """slot -> its contract.toml, found in ``<units_dir>/*/contract.toml``.

    The slot is the one the contract itself declares; a folder's unit.toml, if
    any, must agree with it (the contract lives in the slot's primary unit).
    """
    units_dir = Path(units_dir or UNITS_DIR)
    found: dict[str, Path] = {}
    for path in sorted(units_dir.glob("*/contract.toml")):
        slot = load_contract(path).slot
        manifest_path = path.parent / "unit.toml"
        if manifest_path.exists():
            manifest = load_unit_manifest(manifest_path)
            if manifest.slot != slot:
                raise ContractError(f"{path}: declares slot {slot!r} but {manifest_path} "
                                    f"says slot {manifest.slot!r}")
        if slot in found:
            raise ContractError(f"{path}: slot {slot!r} already has a contract in {found[slot]}")
        found[slot] = path.resolve()
    return found


def _package_dirs() -> list[Path]:
    """UNITS_DIR, then the other folders of the proxops.units package: inside an FMU
    that carries its code (units/build.py), the bundles of other unit FMUs loaded in
    the same process join the package, each with its slot's contract."""
    import proxops.units as package
    dirs = [UNITS_DIR]
    dirs += [Path(p) for p in getattr(package, "__path__", []) if Path(p).resolve() != UNITS_DIR]
    return dirs


def contract_path(slot: str, units_dir: Path | None = None) -> Path:
    """Path of a slot's contract.toml (fast path: ``<units_dir>/<slot>/contract.toml``)."""
    for folder in ([Path(units_dir)] if units_dir else _package_dirs()):
        direct = folder / slot / "contract.toml"
        if direct.is_file() and load_contract(direct).slot == slot:
            return direct.resolve()
    paths = contract_paths(units_dir)
    if slot not in paths:
        known = ", ".join(sorted(paths)) or "none"
        raise UnknownSlotError(f"no contract for slot {slot!r} under {units_dir or UNITS_DIR} "
                            f"(slots with a contract: {known})")
    return paths[slot]


def find_contract(slot: str, units_dir: Path | None = None) -> Contract:
    """The contract of a slot, looked up by name."""
    return load_contract(contract_path(slot, units_dir))


# ---------------------------------------------------------------- SI units

def base_units(unit: str) -> tuple[dict[str, int], float]:
    """SI base exponents and factor of a unit string like ``N.m.s``, ``m/s2``, ``kg.m2``
    (the table and grammar are :mod:`proxops.contract.si`'s). Raises ContractError
    for an unknown symbol or bad syntax."""
    dim = si.parse(unit)
    if dim is None:
        raise ContractError(f"unit {unit!r}: unknown symbol or not FMI/Modelica unit syntax")
    return {b: e for b, e in zip(si.BASE, dim.exponents) if e}, dim.factor
