"""Conversion between the units of connected FMU variables.

An FMU declares its units in ``UnitDefinitions``: each unit is a product of SI
base units with an exponent, a factor and an offset (FMI 2.0 §2.2.2, FMI 3.0
§2.4.3). Two units are compatible when their exponents agree; a value then
converts as  v_SI = factor * v + offset.  A unit an FMU uses without a
``BaseUnit`` is read from its name with the project's SI table
(:mod:`proxops.contract.si`), so that FMUs from tools that omit
UnitDefinitions still connect; a name that table cannot read is only
compatible with the very same name.
"""
from __future__ import annotations

from proxops.contract import si
from proxops.contract.si import Dimension


def from_model_description(md) -> dict[str, Dimension | None]:
    """The UnitDefinitions of an FMPy ModelDescription, by name (None: no BaseUnit
    and a name the SI table cannot read)."""
    units = {}
    for unit in md.unitDefinitions or []:
        base = unit.baseUnit
        if base is None:
            units[unit.name] = si.parse(unit.name)
            continue
        exps = tuple(int(getattr(base, k) or 0) for k in si.BASE)
        units[unit.name] = Dimension(exps, float(base.factor or 1.0), float(base.offset or 0.0))
    return units


def resolve(name: str | None, declared: dict[str, Dimension | None]) -> Dimension | None:
    if name is None:
        return None
    if declared.get(name) is not None:
        return declared[name]
    return si.parse(name)


def conversion(src_name, src_defs, dst_name, dst_defs) -> tuple[float, float] | None:
    """(factor, offset) with v_dst = factor * v_src + offset, or None if incompatible.

    A variable without a unit connects to anything (the FMU did not say); same
    names always connect with the identity.
    """
    if src_name is None or dst_name is None or src_name == dst_name:
        return (1.0, 0.0)
    src, dst = resolve(src_name, src_defs), resolve(dst_name, dst_defs)
    if src is None or dst is None or src.exponents != dst.exponents:
        return None
    # v_SI = f_s v_s + o_s = f_d v_d + o_d
    factor = src.factor / dst.factor
    offset = (src.offset - dst.offset) / dst.factor
    return (factor, offset)
