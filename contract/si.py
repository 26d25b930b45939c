"""The one SI-unit table: FMI/Modelica unit strings as SI base-unit exponents.

Every part of proxops that turns a unit string into dimensions reads it here:
the modelDescription writers (``<BaseUnit>`` of each ``<Unit>``), the slot
contracts (a port's unit must parse), the master (unit conversion between
connected variables, scenario unit checks) and the checker (a unit's declared
``<BaseUnit>`` against what its name says).

Syntax (Modelica, used by FMI 2.0 §2.2.2 and FMI 3.0 §2.4.3): factors joined by
``.``, at most one ``/`` (everything after it divides), each factor a symbol with
an optional integer exponent suffix (``m/s2``, ``kg.m2``, ``N.m.s``). A symbol
may carry an SI prefix (``km``, ``mN``). ``degC`` is the only unit with an
offset. Hand-written on purpose: general unit libraries (pint, astropy) do not
parse this syntax, and only exponents and a factor are needed.

A value converts as ``v_SI = factor * v + offset``.
"""
from __future__ import annotations

import math
import re
from typing import NamedTuple

#: the SI base units in the order of FMI's BaseUnit attributes (rad included, as FMI does)
BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

# symbol -> (exponents over BASE, factor to SI)
_SYMBOLS: dict[str, tuple[dict[str, int], float]] = {
    "1": ({}, 1.0), "kg": ({"kg": 1}, 1.0), "g": ({"kg": 1}, 1e-3), "m": ({"m": 1}, 1.0),
    "s": ({"s": 1}, 1.0), "A": ({"A": 1}, 1.0), "K": ({"K": 1}, 1.0), "mol": ({"mol": 1}, 1.0),
    "cd": ({"cd": 1}, 1.0), "rad": ({"rad": 1}, 1.0), "deg": ({"rad": 1}, math.pi / 180),
    "sr": ({"rad": 2}, 1.0), "min": ({"s": 1}, 60.0), "h": ({"s": 1}, 3600.0),
    "d": ({"s": 1}, 86400.0), "Hz": ({"s": -1}, 1.0), "N": ({"kg": 1, "m": 1, "s": -2}, 1.0),
    "J": ({"kg": 1, "m": 2, "s": -2}, 1.0), "W": ({"kg": 1, "m": 2, "s": -3}, 1.0),
    "Pa": ({"kg": 1, "m": -1, "s": -2}, 1.0), "bar": ({"kg": 1, "m": -1, "s": -2}, 1e5),
    "V": ({"kg": 1, "m": 2, "s": -3, "A": -1}, 1.0), "C": ({"A": 1, "s": 1}, 1.0),
    "Ohm": ({"kg": 1, "m": 2, "s": -3, "A": -2}, 1.0), "H": ({"kg": 1, "m": 2, "s": -2, "A": -2}, 1.0),
    "T": ({"kg": 1, "s": -2, "A": -1}, 1.0), "Wb": ({"kg": 1, "m": 2, "s": -2, "A": -1}, 1.0),
    "rpm": ({"rad": 1, "s": -1}, math.pi / 30), "l": ({"m": 3}, 1e-3),
    "px": ({}, 1.0),   # image coordinates: dimensionless for checking purposes
}
_PREFIX = {"G": 1e9, "M": 1e6, "k": 1e3, "c": 1e-2, "m": 1e-3, "u": 1e-6, "n": 1e-9}
# whole unit names outside the syntax above: an offset unit, and names tools write
_NAMED = {"degC": ({"K": 1}, 1.0, 273.15), "": ({}, 1.0, 0.0), "Nm": ({"kg": 1, "m": 2, "s": -2}, 1.0, 0.0)}
_FACTOR_RE = re.compile(r"^([A-Za-z]+)(-?\d+)?$")

#: unit names offered when a scenario misspells one (every symbol, and the project's compounds)
COMMON = tuple(_SYMBOLS) + ("degC", "km", "mm", "ms", "rad/s", "rad/s2", "deg/s", "m/s", "m/s2",
                            "km/s", "N.m", "N.s", "N.m.s", "kg.m2", "kg/s", "m3/s2", "N/m2")


class Dimension(NamedTuple):
    """A unit in SI: exponents over :data:`BASE`, factor and offset to SI."""
    exponents: tuple
    factor: float = 1.0
    offset: float = 0.0


def _symbol(sym: str):
    if sym in _SYMBOLS:
        return _SYMBOLS[sym]
    if sym[:1] in _PREFIX and sym[1:] in _SYMBOLS and sym[1:] not in ("1", "kg"):
        exps, f = _SYMBOLS[sym[1:]]
        return exps, f * _PREFIX[sym[:1]]
    return None


def parse(unit: str | None) -> Dimension | None:
    """The SI dimension of a unit string, or None when it is not one (unknown symbol, bad syntax)."""
    if not isinstance(unit, str):
        return None
    unit = unit.strip()
    if unit in _NAMED:
        exps, factor, offset = _NAMED[unit]
        return Dimension(_vector(exps), factor, offset)
    num, slash, den = unit.partition("/")
    if "/" in den or (slash and not den):
        return None
    exps: dict[str, int] = {}
    factor = 1.0
    for part, sign in ((num, 1), (den, -1)):
        for token in part.split(".") if part else ():
            if token == "1":
                continue
            m = _FACTOR_RE.match(token)
            sym = _symbol(m.group(1)) if m else None
            if sym is None:
                return None
            power = sign * int(m.group(2) or 1)
            for base, e in sym[0].items():
                exps[base] = exps.get(base, 0) + e * power
            factor *= sym[1] ** power
    return Dimension(_vector(exps), factor)


def _vector(exps: dict) -> tuple[int, ...]:
    return tuple(int(exps.get(b, 0)) for b in BASE)


def from_base_unit(attrs) -> Dimension:
    """The dimension an FMI ``<BaseUnit>`` element's attributes declare."""
    # exponents kept as read (a broken FMU may write "0.5"): the checker compares them
    return Dimension(tuple(float(attrs.get(b, 0)) for b in BASE),
                     float(attrs.get("factor", 1.0)), float(attrs.get("offset", 0.0)))


def _number(x: float) -> str:
    """Shortest round-trip text of a float, integers without '.0' (86400, not 86400.0)."""
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


def base_unit_attributes(unit: str) -> dict[str, str]:
    """The ``<BaseUnit>`` attributes of a unit, in the FMI schema's order (only the
    non-zero exponents; factor and offset when they differ from 1 and 0).
    Raises ValueError naming the unit when it does not parse."""
    dim = parse(unit)
    if dim is None:
        raise ValueError(f"unit {unit!r} is not an FMI/Modelica unit with known symbols")
    attrs = {b: str(e) for b, e in zip(BASE, dim.exponents) if e}
    if dim.factor != 1.0:
        attrs["factor"] = _number(dim.factor)
    if dim.offset != 0.0:
        attrs["offset"] = _number(dim.offset)
    return attrs


def describe(dim: Dimension | None) -> str:
    """Readable exponents, e.g. 'kg.m^2.s^-2' (for messages)."""
    if dim is None:
        return "?"
    parts = [f"{b}{'' if e == 1 else f'^{e:g}'}" for b, e in zip(BASE, dim.exponents) if e]
    return ".".join(parts) or "1"
