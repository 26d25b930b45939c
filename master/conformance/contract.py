"""Slot contracts against an FMU: bind every contract port to the FMU's variables.

Contracts and mapping files are parsed by :mod:`proxops.contract`, the one parser
the unit framework uses too. The master never imports the units package: a slot
name is resolved through the catalog entry point (``proxops.catalog``), or in a
units directory given explicitly (tests, other projects).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from proxops.contract import Contract, ContractError, Port  # noqa: F401 (re-exported)
from proxops.contract import load_contract as _load_contract_file
from proxops.contract import load_mapping as _load_mapping

from .model import ModelInfo, Variable, array_length
from .report import Finding, finding
from .rules import INFO, WARNING
from proxops.contract.si import describe, from_base_unit
from proxops.contract.si import parse as parse_unit

_CAUSALITIES = {"input": {"input"}, "output": {"output"},
                "parameter": {"parameter", "structuralParameter"}}
_TYPES = {"Real": {"Real", "Float64"}, "Integer": {"Integer", "Int8", "UInt8", "Int16", "UInt16",
                                                   "Int32", "UInt32", "Int64", "UInt64"},
          "Boolean": {"Boolean"}, "String": {"String"}}
_TYPES_WARN = {"Real": {"Float32"}, "Integer": {"Enumeration"}}


def resolve_contract_path(slot_or_path, units_dir=None) -> Path:
    """A contract.toml path, or a slot name: found in ``units_dir`` if given, else
    through the installed unit catalogs."""
    candidate = Path(slot_or_path)
    if candidate.suffix == ".toml" or candidate.is_file():
        if not candidate.is_file():
            raise ContractError(f"contract file {candidate} does not exist")
        return candidate
    slot = str(slot_or_path)
    if units_dir is not None:
        root = Path(units_dir)
        path = root / slot / "contract.toml"
        if path.is_file():
            return path
        known = sorted(p.parent.name for p in root.glob("*/contract.toml"))
        raise ContractError(f"no contract for slot {slot!r} in {root} "
                            f"(known slots: {', '.join(known) or 'none'})")
    from .. import catalog
    path = catalog.contract_path(slot)
    if path is None:
        known = sorted({u.get("slot") for u in catalog.all_units() if u.get("slot")})
        raise ContractError(f"no contract for slot {slot!r} in the unit catalog "
                            f"(known slots: {', '.join(known) or 'none'})")
    return path


def load_contract(slot_or_path, units_dir=None) -> Contract:
    return _load_contract_file(resolve_contract_path(slot_or_path, units_dir))


def load_mapping(mapping) -> dict[str, str]:
    """A mapping file path or dict -> {contract name (port or element): FMU variable name}."""
    return _load_mapping(mapping)


# ----------------------------------------------------------------------- matching
@dataclass
class Binding:
    """Where a contract port lives in the FMU: one variable per element (or one array)."""
    port: Port
    variables: list[Variable]
    counts: list[int]


def _element_name(port: Port, i: int, mapping: dict[str, str]) -> str:
    key = f"{port.name}[{i}]"
    if key in mapping:
        return mapping[key]
    return f"{mapping.get(port.name, port.name)}[{i}]"


def bind_port(port: Port, model: ModelInfo, mapping: dict[str, str]):
    """(Binding or None, findings) for one contract port."""
    names = model.by_name()
    by_vr = {v.vr: v for v in model.variables}
    base = mapping.get(port.name, port.name)
    label = port.name if base == port.name else f"{port.name} (mapped to {base})"
    if port.size == 1:
        v = names.get(base)
        return (Binding(port, [v], [1]), []) if v is not None else (None, _missing(port, label))
    elements = [names.get(_element_name(port, i, mapping)) for i in range(1, port.size + 1)]
    if all(e is None for e in elements):
        array = names.get(base)
        if array is not None and array.dims:
            n = array_length(array, by_vr)
            if n != port.size:
                return None, [finding("SLOT-SIZE", f"{label}: array of {n} elements, the contract "
                                                   f"needs {port.size}", where=base)]
            return Binding(port, [array], [n]), []
        if array is not None:
            return None, [finding("SLOT-SIZE", f"{label}: scalar {base}, the contract needs "
                                               f"{port.size} elements {base}[1..{port.size}]", where=base)]
        return None, _missing(port, label)
    missing = [_element_name(port, i + 1, mapping) for i, e in enumerate(elements) if e is None]
    if missing:
        return None, [finding("SLOT-SIZE", f"{label}: elements missing: {', '.join(missing)}",
                              where=missing[0])]
    extra = f"{base}[{port.size + 1}]"
    if extra in names:
        return None, [finding("SLOT-SIZE", f"{label}: has {extra}, more elements than the contract's "
                                           f"{port.size}", where=extra)]
    return Binding(port, elements, [1] * port.size), []


def _missing(port: Port, label: str) -> list[Finding]:
    rule_id = "SLOT-MISSING-VAR" if port.required else "SLOT-OPTIONAL-VAR"
    shape = f"{port.size} elements" if port.size > 1 else "scalar"
    # an optional input a unit does not read is fine (e.g. an ideal twin ignores sensors);
    # an optional output others may want is worth a warning
    severity = INFO if not port.required and port.causality == "input" else None
    return [finding(rule_id, f"{port.causality} {label} ({port.type}, {shape}"
                             f"{', ' + port.unit if port.unit else ''}) not found", where=port.name,
                    severity=severity)]


def _unit_dimension(model: ModelInfo, unit: str | None):
    for u in model.units:
        if u.name == unit and u.base is not None:
            return from_base_unit(u.base)
    return parse_unit(unit)


def check_binding(binding: Binding, model: ModelInfo) -> list[Finding]:
    port, out = binding.port, []
    v = binding.variables[0]
    wrong_causality = [x for x in binding.variables if x.causality not in _CAUSALITIES[port.causality]]
    if wrong_causality:
        x = wrong_causality[0]
        out.append(finding("SLOT-CAUSALITY", f"{port.name}: {x.name} has causality {x.causality!r}, "
                                             f"the contract needs {port.causality!r}", where=x.name))
    types = {x.type for x in binding.variables}
    for t in sorted(types):
        if t in _TYPES_WARN.get(port.type, set()):
            out.append(finding("SLOT-TYPE", f"{port.name}: {t} where the contract has {port.type}",
                               where=v.name, severity=WARNING))
        elif t not in _TYPES[port.type]:
            out.append(finding("SLOT-TYPE", f"{port.name}: type {t}, the contract needs {port.type}",
                               where=v.name))
    if port.type == "Real" and port.unit is not None:
        out += _check_unit(port, binding, model)
    return out


def _check_unit(port: Port, binding: Binding, model: ModelInfo) -> list[Finding]:
    want = parse_unit(port.unit)
    for x in binding.variables:
        if x.unit is None:
            if port.unit != "1":
                return [finding("SLOT-UNIT", f"{port.name}: {x.name} declares no unit, the contract "
                                             f"has {port.unit!r}", where=x.name, severity=WARNING)]
            continue
        have = _unit_dimension(model, x.unit)
        if want is None or have is None:
            if x.unit != port.unit:
                return [finding("SLOT-UNIT", f"{port.name}: unit {x.unit!r} vs contract {port.unit!r} "
                                             "(dimension unknown, names differ)", where=x.name)]
            continue
        if want[0] != have[0]:
            return [finding("SLOT-UNIT", f"{port.name}: {x.name} is in {x.unit!r} ({describe(have)}), "
                                         f"the contract in {port.unit!r} ({describe(want)})", where=x.name)]
        if abs(want[1] - have[1]) > 1e-12 * abs(want[1]) or want[2] != have[2]:
            return [finding("SLOT-UNIT-SCALE", f"{port.name}: {x.name} is in {x.unit!r}, the contract "
                                               f"in {port.unit!r} (factor {have[1] / want[1]:g})",
                            where=x.name)]
    return []


def check_contract(model: ModelInfo, contract: Contract, mapping: dict[str, str]):
    """(findings, {port name: Binding}) for every port of the contract."""
    out, bindings = [], {}
    known_keys = {p.name for p in contract.ports} | {f"{p.name}[{i}]" for p in contract.ports
                                                     for i in range(1, p.size + 1)}
    for key in sorted(set(mapping) - known_keys):
        out.append(finding("SLOT-CONTRACT", f"mapping names {key!r}, which is not a port of slot "
                                            f"'{contract.slot}'", where=key))
    for port in contract.ports:
        binding, problems = bind_port(port, model, mapping)
        out += problems
        if binding is not None:
            out += check_binding(binding, model)
            bindings[port.name] = binding
    return out, bindings
