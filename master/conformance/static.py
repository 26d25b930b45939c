"""Static checks of a modelDescription: XSD and the standard's semantic rules.

Nothing of the FMU runs here. The rules follow FMI 2.0.4 and FMI 3.0.1 and the
checks of fmpy.validation and VDMCheck (see RULES.md), re-implemented so that a
broken file yields every finding with a rule id instead of the first exception.
"""
from __future__ import annotations

import math
from collections import defaultdict
from functools import lru_cache
from pathlib import Path

import fmpy
from lxml import etree

from .model import LEGAL_INITIAL, ModelInfo, Variable, read_model, to_int
from .report import Finding, finding
from .rules import WARNING
from proxops.contract.si import describe, from_base_unit
from proxops.contract.si import parse as parse_unit

_SCHEMA_DIR = Path(fmpy.__file__).parent / "schema"
_MAX_XSD_FINDINGS = 25

# FMI 2.0 §2.2.9 / FMI 3.0 §2.4.7.5 structured names (the grammar FMPy also uses)
_STRUCTURED_GRAMMAR = r"""
    name            : identifier | "der(" identifier ("," unsignedinteger)? ")"
    identifier      : bname arrayindices? ("." bname arrayindices?)*
    bname           : nondigit (nondigit|digit)* | qname
    nondigit        : "_" | "a".."z" | "A".."Z"
    digit           : "0".."9"
    qname           : "'" ( qchar | escape )+ "'"
    qchar           : nondigit | digit | "!" | "#" | "$" | "%" | "&" | "(" | ")"
                      | "*" | "+" | "," | "-" | "." | "/" | ":" | ";" | "<" | ">"
                      | "=" | "?" | "@" | "[" | "]" | "^" | "{" | "}" | "|" | "~" | " "
    escape          : "\\'" | "\\\"" | "\\?" | "\\\\" | "\\a" | "\\b" | "\\f" | "\\n" | "\\r" | "\\t" | "\\v"
    arrayindices    : "[" unsignedinteger ("," unsignedinteger)* "]"
    unsignedinteger : digit+
"""


@lru_cache(maxsize=None)
def _schema(fmi3: bool) -> etree.XMLSchema:
    path = _SCHEMA_DIR / ("fmi3/fmi3ModelDescription.xsd" if fmi3 else "fmi2/fmi2ModelDescription.xsd")
    parser = etree.XMLParser(no_network=True, resolve_entities=False)
    return etree.XMLSchema(etree.parse(str(path), parser))


@lru_cache(maxsize=None)
def _name_parser():
    from lark import Lark      # FMPy's own dependency; an LALR parser of the FMI grammar
    return Lark(_STRUCTURED_GRAMMAR, start="name", parser="lalr")


# ---------------------------------------------------------------------------- XSD
def check_version(root) -> list[Finding]:
    version = root.get("fmiVersion", "")
    if version == "2.0" or version.startswith("3."):
        return []
    return [finding("MD-VERSION", f"fmiVersion={version!r} is not supported (need 2.0 or 3.x)")]


def check_xsd(tree) -> list[Finding]:
    fmi3 = tree.getroot().get("fmiVersion", "").startswith("3")
    schema = _schema(fmi3)
    if schema.validate(tree):
        return []
    errors = list(schema.error_log)
    out = [finding("MD-XSD", f"line {e.line}: {e.message}", where=f"line {e.line}")
           for e in errors[:_MAX_XSD_FINDINGS]]
    if len(errors) > _MAX_XSD_FINDINGS:
        out.append(finding("MD-XSD", f"... and {len(errors) - _MAX_XSD_FINDINGS} more schema errors"))
    return out


# -------------------------------------------------------------------------- names
def _all_names(model: ModelInfo) -> list[tuple[str, int | None]]:
    """Variable names, plus FMI 3.0 <Alias> names, which share the same name space."""
    names = [(v.name, v.line) for v in model.variables]
    if model.is_fmi3:
        names += [(a.get("name", ""), a.sourceline) for a in model.root.iterfind("ModelVariables/*/Alias")]
    return names


def check_names(model: ModelInfo) -> list[Finding]:
    out, seen = [], {}
    for name, line in _all_names(model):
        if name in seen:
            out.append(finding("MD-NAME-UNIQUE", f"variable name {name!r} (line {line}) is also "
                                                 f"used on line {seen[name]}", where=name))
        seen.setdefault(name, line)
    if model.naming == "structured":
        parser = _name_parser()
        from lark.exceptions import LarkError
        for name, line in _all_names(model):
            try:
                parser.parse(name)
            except LarkError:
                out.append(finding("MD-NAME-STRUCTURED", f"{name} (line {line}): {name!r} is not a legal "
                                                         "structured name", where=name))
    else:
        for name, line in _all_names(model):
            if any(c in name for c in "\r\n\t"):
                out.append(finding("MD-NAME-FLAT", f"{name!r} (line {line}): name contains CR, LF or TAB",
                                   where=name))
    return out


# ---------------------------------------------------------------- value references
def _vr_group(v: Variable, fmi3: bool) -> str:
    if fmi3:
        return "all"
    return "Integer" if v.type in ("Integer", "Enumeration") else v.type


def check_value_references(model: ModelInfo) -> list[Finding]:
    groups: dict[tuple[str, int], list[Variable]] = defaultdict(list)
    for v in model.variables:
        if v.vr is not None:
            groups[(_vr_group(v, model.is_fmi3), v.vr)].append(v)
    out = []
    for (group, vr), members in groups.items():
        if len(members) < 2:
            continue
        names = ", ".join(m.where for m in members)
        if model.is_fmi3:
            out.append(finding("MD-VR-UNIQUE", f"valueReference {vr} is shared by {names}",
                               where=members[1].name))
            continue
        # FMI 2.0: variables of one type sharing a value reference are aliases
        with_start = [m for m in members if m.start is not None and m.variability != "constant"]
        if len(with_start) > 1:
            out.append(finding("MD-ALIAS", f"{group} alias set vr={vr} ({names}): more than one "
                                           "has a start value", where=members[1].name))
        variabilities = {m.variability for m in members}
        if "constant" in variabilities and len(variabilities) > 1:
            # FMI 2.0 §2.2.7: a constant can only be aliased to constants
            out.append(finding("MD-ALIAS", f"{group} alias set vr={vr} ({names}) aliases a constant "
                                           "to a variable that is not constant",
                               where=members[1].name))
        elif len(variabilities) > 1:
            out.append(finding("MD-ALIAS", f"{group} alias set vr={vr} ({names}) mixes variabilities",
                               where=members[1].name, severity=WARNING))
        if sum(m.causality == "input" for m in members) > 1 or (
                any(m.causality == "input" for m in members)
                and any(m.causality in ("output", "parameter") for m in members)):
            out.append(finding("MD-ALIAS", f"{group} alias set vr={vr} ({names}) aliases an input "
                                           "with another input, output or parameter",
                               where=members[1].name))
    return out


# ------------------------------------------------- causality / variability / start
def _check_combination(v: Variable) -> list[Finding]:
    out = []
    if v.variability == "continuous" and not v.is_float and v.base_type != "Clock":
        hint = None if v.explicit_variability else (
            "variability defaults to \"continuous\" in FMI 2.0: declare variability=\"discrete\"")
        out.append(finding("MD-VARIABILITY-TYPE", f"{v.where} is {v.type} and continuous",
                           where=v.name, hint=hint))
        return out
    if v.base_type == "Clock":
        return out
    allowed = LEGAL_INITIAL.get((v.causality, v.variability))
    if allowed is None:
        out.append(finding("MD-CAUSALITY", f"{v.where}: causality={v.causality!r} with "
                                           f"variability={v.variability!r} is not allowed", where=v.name))
    elif v.initial is not None and v.initial not in allowed:   # an omitted initial takes a legal default
        out.append(finding("MD-CAUSALITY", f"{v.where}: initial={v.initial!r} is not allowed with "
                                           f"causality={v.causality!r}, variability={v.variability!r} "
                                           f"(allowed: {sorted(a or 'none' for a in allowed)})",
                           where=v.name))
    return out


def _check_start(v: Variable, alias_has_start: bool = False) -> list[Finding]:
    out = []
    initial = v.effective_initial
    if v.base_type == "Clock":
        return out
    needs = v.causality in ("input", "parameter", "structuralParameter") or initial in ("exact", "approx")
    if needs and v.start is None and not alias_has_start:
        out.append(finding("MD-START-REQUIRED", f"{v.where} ({v.causality}, initial={initial}) has "
                                                "no start value", where=v.name))
    if v.start is not None and (initial == "calculated" or v.causality == "independent"):
        out.append(finding("MD-START-FORBIDDEN", f"{v.where} has a start value but "
                                                 f"{'is independent' if v.causality == 'independent' else 'initial=calculated'}",
                           where=v.name))
    if v.start is not None and v.base_type in ("Real", "Integer"):
        out += _check_range(v)
    return out


def _check_range(v: Variable) -> list[Finding]:
    try:
        starts = [float(s) for s in v.start.split()]
        lo = float(v.min) if v.min is not None else -math.inf
        hi = float(v.max) if v.max is not None else math.inf
    except ValueError:
        return []     # the XSD reports malformed numbers
    bad = [s for s in starts if not lo <= s <= hi]
    if bad:
        return [finding("MD-START-RANGE", f"{v.where}: start {bad[0]:g} outside [{lo:g}, {hi:g}]",
                        where=v.name)]
    return []


def _names_with_alias_start(model: ModelInfo) -> set[str]:
    """FMI 2.0: an alias without a start value takes the start of its alias set."""
    if model.is_fmi3:
        return set()
    with_start = {(_vr_group(v, False), v.vr) for v in model.variables if v.start is not None}
    return {v.name for v in model.variables if (_vr_group(v, False), v.vr) in with_start}


def check_variables(model: ModelInfo) -> list[Finding]:
    out = []
    covered = _names_with_alias_start(model)
    for v in model.variables:
        out += _check_combination(v)
        out += _check_start(v, alias_has_start=v.name in covered)
    independents = [v for v in model.variables if v.causality == "independent"]
    if len(independents) > 1 or (model.is_fmi3 and len(independents) != 1):
        out.append(finding("MD-INDEPENDENT", f"{len(independents)} independent variables "
                                             f"({', '.join(v.name for v in independents) or 'none'})"))
    return out


# ------------------------------------------------------------------ types and units
def check_types(model: ModelInfo) -> list[Finding]:
    out = []
    for v in model.variables:
        if v.declared_type is None:
            if v.type == "Enumeration":
                out.append(finding("MD-TYPE-REF", f"{v.where}: Enumeration without declaredType",
                                   where=v.name))
            continue
        td = model.type_defs.get(v.declared_type)
        if td is None:
            out.append(finding("MD-TYPE-REF", f"{v.where}: declaredType {v.declared_type!r} is not "
                                              "defined", where=v.name))
        elif td["tag"] != v.type:
            out.append(finding("MD-TYPE-REF", f"{v.where}: declaredType {v.declared_type!r} is "
                                              f"{td['tag']}, the variable {v.type}", where=v.name))
        elif v.type == "Enumeration" and v.start is not None:
            values = {value for _, value in td["items"]}
            bad = [s for s in v.start.split() if s not in values]
            if bad:
                out.append(finding("MD-ENUM", f"{v.where}: start {bad[0]} is not an item of "
                                              f"{v.declared_type!r} (items {sorted(values)})", where=v.name))
    return out


def check_units(model: ModelInfo) -> list[Finding]:
    out = []
    defined: dict[str, list[str]] = {}
    for unit in model.units:
        if unit.name in defined:
            out.append(finding("MD-UNIT-DUPLICATE", f"unit {unit.name!r} (line {unit.line}) is "
                                                    "defined twice", where=unit.name))
        defined[unit.name] = unit.display_units
    no_base = sorted(u.name for u in model.units if u.base is None)
    if no_base:
        out.append(finding("MD-UNIT-BASE", f"units without BaseUnit: {', '.join(no_base)}"))
    out += _check_unit_consistency(model)
    for td_name, td in model.type_defs.items():
        if td["unit"] is not None and td["unit"] not in defined:
            out.append(finding("MD-UNIT-UNDEFINED", f"type {td_name!r}: unit {td['unit']!r} is not "
                                                    "in UnitDefinitions", where=td_name))
    for v in model.variables:
        if v.unit is not None and v.unit not in defined:
            out.append(finding("MD-UNIT-UNDEFINED", f"{v.where}: unit {v.unit!r} is not in "
                                                    "UnitDefinitions", where=v.name))
        elif v.display_unit is not None and v.display_unit not in defined.get(v.unit or "", []):
            out.append(finding("MD-UNIT-UNDEFINED", f"{v.where}: displayUnit {v.display_unit!r} is not "
                                                    f"a DisplayUnit of {v.unit!r}", where=v.name))
        if (v.is_float and v.unit is None
                and v.causality in ("input", "output", "parameter", "calculatedParameter")):
            out.append(finding("MD-UNIT-MISSING", f"{v.where} ({v.causality}) has no unit", where=v.name))
    if model.is_fmi3:  # an <Alias> may carry its own displayUnit, of its variable's unit
        units_of = {v.name: v.unit for v in model.variables}
        for alias in model.root.iterfind("ModelVariables/*/Alias"):
            du = alias.get("displayUnit")
            if du is None:
                continue
            unit = units_of.get(alias.getparent().get("name"))
            if du not in defined.get(unit or "", []):
                out.append(finding("MD-UNIT-UNDEFINED",
                                   f"alias {alias.get('name')!r} (line {alias.sourceline}): displayUnit "
                                   f"{du!r} is not a DisplayUnit of {unit!r}", where=alias.get("name")))
    return out


def _check_unit_consistency(model: ModelInfo) -> list[Finding]:
    """A unit whose name we can read ("N.m", "mm", "deg") must have a matching BaseUnit."""
    out = []
    for unit in model.units:
        if unit.base is None:
            continue
        named = parse_unit(unit.name)
        if named is None:
            continue
        declared = from_base_unit(unit.base)
        if named[0] != declared[0]:
            out.append(finding("MD-UNIT-CONSISTENT", f"unit {unit.name!r} (line {unit.line}) has BaseUnit "
                                                     f"{describe(declared)}, its name says {describe(named)}",
                               where=unit.name))
        elif (not math.isclose(named[1], declared[1], rel_tol=1e-9)
              or not math.isclose(named[2], declared[2], abs_tol=1e-9)):
            out.append(finding("MD-UNIT-CONSISTENT", f"unit {unit.name!r} (line {unit.line}) has BaseUnit "
                                                     f"factor {declared[1]:g} offset {declared[2]:g}, its name "
                                                     f"says factor {named[1]:g} offset {named[2]:g}",
                               where=unit.name))
    return out


def check_dimensions(model: ModelInfo) -> list[Finding]:
    """FMI 3.0 arrays: a <Dimension> has a fixed start or names an integer structural
    parameter / constant that gives its length."""
    out = []
    by_vr = {v.vr: v for v in model.variables}
    for v in model.variables:
        for dim in v.dims:
            if "start" in dim:
                continue
            if "valueReference" not in dim:
                out.append(finding("MD-DIMENSION", f"{v.where}: a Dimension needs start or valueReference",
                                   where=v.name))
                continue
            ref = by_vr.get(to_int(dim["valueReference"]))
            if ref is None or ref.base_type != "Integer" or not (
                    ref.causality == "structuralParameter" or ref.variability == "constant"):
                what = "no variable" if ref is None else f"{ref.name} ({ref.type}, {ref.causality})"
                out.append(finding("MD-DIMENSION", f"{v.where}: Dimension valueReference "
                                                   f"{dim['valueReference']} names {what}, not an integer "
                                                   "structural parameter or constant", where=v.name))
    return out


# ------------------------------------------------------------------ ModelStructure
def _indices(text: str | None) -> list[int] | None:
    if text is None:
        return None
    try:
        return [int(t) for t in text.split()]
    except ValueError:
        return []


class _StructureReader:
    """Resolves ModelStructure references (FMI 2: 1-based index; FMI 3: valueReference)."""

    def __init__(self, model: ModelInfo):
        self.model = model
        self.fmi3 = model.is_fmi3
        self.by_vr = {v.vr: v for v in model.variables if v.vr is not None}
        self.out: list[Finding] = []
        self.dependencies: dict[str, list[tuple[Variable, list[Variable], int]]] = {}

    def lookup(self, ref: int, what: str, line) -> Variable | None:
        if self.fmi3:
            v = self.by_vr.get(ref)
        else:
            v = self.model.variables[ref - 1] if 1 <= ref <= len(self.model.variables) else None
        if v is None:
            key = "valueReference" if self.fmi3 else "index"
            self.out.append(finding("MD-MS-REF", f"{what} (line {line}): {key} {ref} names no variable",
                                    where=f"line {line}"))
        return v

    def unknowns(self, element_names: tuple[str, ...], what: str) -> list[Variable]:
        ms = self.model.root.find("ModelStructure")
        if ms is None:
            return []
        elements = []
        for name in element_names:
            elements += ms.findall(name)
        found = []
        key = "valueReference" if self.fmi3 else "index"
        for element in elements:
            ref = _indices(element.get(key))
            if not ref:
                continue
            v = self.lookup(ref[0], what, element.sourceline)
            deps = _indices(element.get("dependencies"))
            kinds = (element.get("dependenciesKind") or "").split() if element.get("dependenciesKind") is not None else None
            resolved = [self.lookup(dep, f"{what} dependency", element.sourceline) for dep in deps or []]
            if v is not None:
                self.dependencies.setdefault(what, []).append(
                    (v, [d for d in resolved if d is not None], element.sourceline))
            if kinds is not None and (deps is None or len(deps) != len(kinds)):
                self.out.append(finding("MD-MS-REF", f"{what} (line {element.sourceline}): "
                                                     "dependencies and dependenciesKind differ in length",
                                        where=f"line {element.sourceline}"))
            if v is not None:
                found.append(v)
        return found


def _compare_sets(rule_id: str, what: str, expected: list[Variable], actual: list[Variable],
                  ordered: bool) -> list[Finding]:
    exp, act = {v.name for v in expected}, [v.name for v in actual]
    out = []
    missing, extra = sorted(exp - set(act)), sorted(set(act) - exp)
    if missing:
        out.append(finding(rule_id, f"{what} lacks {len(missing)} of {len(exp)} required "
                                    f"entries: {', '.join(missing[:10])}{' ...' if len(missing) > 10 else ''}"))
    if extra:
        out.append(finding(rule_id, f"{what} lists variables that do not belong there: "
                                    f"{', '.join(extra[:10])}"))
    if len(act) != len(set(act)):
        out.append(finding(rule_id, f"{what} lists a variable more than once"))
    if ordered and not missing and not extra and [v.index for v in actual] != sorted(v.index for v in actual):
        out.append(finding(rule_id, f"{what} is not ordered by variable index", severity=WARNING))
    return out


def check_model_structure(model: ModelInfo) -> list[Finding]:
    reader = _StructureReader(model)
    fmi3 = model.is_fmi3
    names = {"out": ("Output",) if fmi3 else ("Outputs/Unknown",),
             "der": ("ContinuousStateDerivative",) if fmi3 else ("Derivatives/Unknown",),
             "init": ("InitialUnknown",) if fmi3 else ("InitialUnknowns/Unknown",)}
    outputs = reader.unknowns(names["out"], "ModelStructure output")
    derivatives = reader.unknowns(names["der"], "ModelStructure derivative")
    initial = reader.unknowns(names["init"], "ModelStructure initial unknown")
    out = reader.out
    expected_outputs = [v for v in model.variables if v.causality == "output"]
    out += _compare_sets("MD-MS-OUTPUTS", "ModelStructure/Outputs", expected_outputs, outputs, not fmi3)

    states = []
    for d in derivatives:
        if d.derivative is None:
            out.append(finding("MD-MS-DERIVATIVES", f"{d.where} is listed as a derivative but has no "
                                                    "'derivative' attribute", where=d.name))
            continue
        ref = to_int(d.derivative)
        state = reader.lookup(ref, f"derivative of {d.name}", d.line) if ref is not None else None
        if state is not None:
            states.append(state)
    # FMI 3.0 §2.4.8: clocks and clocked variables (attribute 'clocks') are not
    # initial unknowns; they get values only when their clock ticks
    clocked = _clocked_names(model) if fmi3 else set()
    expected_initial = [v for v in model.variables
                        if v.name not in clocked
                        and ((v.causality == "output" and v.effective_initial in ("approx", "calculated"))
                             or v.causality == "calculatedParameter")]
    expected_initial += [v for v in states + derivatives if v.effective_initial in ("approx", "calculated")]
    unique = list({v.name: v for v in expected_initial}.values())
    out += _compare_sets("MD-MS-INITIAL-UNKNOWNS", "ModelStructure/InitialUnknowns", unique, initial, not fmi3)
    out += _check_dependencies(reader, {s.name for s in states})
    return out


def _clocked_names(model: ModelInfo) -> set[str]:
    names = {v.name for v in model.variables if v.base_type == "Clock"}
    mv = model.root.find("ModelVariables")
    for el in (mv if mv is not None else []):
        if isinstance(el.tag, str) and el.get("clocks"):
            names.add(el.get("name"))
    return names


def _check_dependencies(reader: _StructureReader, state_names: set[str]) -> list[Finding]:
    """Dependencies may name only 'knowns' (FMI 2.0 §2.2.8, FMI 3.0 §2.4.8): at communication
    points / in continuous time the inputs, continuous states and the independent variable;
    in initialisation mode also every variable with initial="exact"."""
    def known(v: Variable, initialisation: bool) -> bool:
        if v.causality in ("input", "independent") or v.name in state_names:
            return True
        if v.causality == "structuralParameter":
            return True
        # FMI 3.0 (unlike 2.0) counts parameters among the knowns a dependency names
        if fmi3 and v.causality == "parameter":
            return True
        return initialisation and v.effective_initial == "exact"

    fmi3 = reader.fmi3

    out = []
    for what, rows in reader.dependencies.items():
        initialisation = "initial" in what
        for unknown, deps, line in rows:
            bad = [d.name for d in deps if not known(d, initialisation)]
            if bad:
                kinds = "inputs, states, exact start values or time" if initialisation else \
                    "inputs, continuous states or time"
                out.append(finding("MD-MS-DEPENDENCY", f"{what} {unknown.name} (line {line}) depends on "
                                                       f"{', '.join(bad[:5])}, which are not {kinds}",
                                   where=unknown.name))
    return out


def check_derivative_refs(model: ModelInfo) -> list[Finding]:
    out = []
    by_vr = {v.vr: v for v in model.variables}
    for v in model.variables:
        if v.derivative is None:
            continue
        try:
            ref = int(v.derivative)
        except ValueError:
            continue
        if model.is_fmi3:
            referenced = by_vr.get(ref)
        else:
            referenced = model.variables[ref - 1] if 1 <= ref <= len(model.variables) else None
        if referenced is None or not referenced.is_float:
            out.append(finding("MD-DERIVATIVE-REF", f"{v.where}: derivative={ref} names no Real variable",
                               where=v.name))
    return out


# ----------------------------------------------------------- experiment, capabilities
def check_default_experiment(model: ModelInfo) -> list[Finding]:
    de = {k: _float(v) for k, v in model.default_experiment.items()}
    out = []
    start, stop, step, tol = (de.get(k) for k in ("startTime", "stopTime", "stepSize", "tolerance"))
    if start is not None and stop is not None and not start < stop:
        out.append(finding("MD-DEFAULT-EXPERIMENT", f"startTime {start:g} is not before stopTime {stop:g}"))
    if step is not None and not step > 0:
        out.append(finding("MD-DEFAULT-EXPERIMENT", f"stepSize {step:g} is not > 0"))
    if tol is not None and not tol > 0:
        out.append(finding("MD-DEFAULT-EXPERIMENT", f"tolerance {tol:g} is not > 0"))
    if step and stop is not None and step > stop - (start or 0.0) > 0:
        out.append(finding("MD-DEFAULT-EXPERIMENT", f"stepSize {step:g} is longer than the experiment"))
    return out


def _float(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def check_capabilities(model: ModelInfo) -> list[Finding]:
    out = []
    for interface, note in (("CoSimulation", "co-simulation"), ("ModelExchange", "model exchange")):
        if interface not in model.interfaces:
            continue
        if model.flag(interface, "needsExecutionTool"):
            out.append(finding("MD-CAPABILITY", f"{note}: needsExecutionTool=true (needs another tool installed)"))
        if model.flag(interface, "canBeInstantiatedOnlyOncePerProcess"):
            out.append(finding("MD-CAPABILITY", f"{note}: canBeInstantiatedOnlyOncePerProcess=true "
                                                "(fresh-instance, two-instance and illegal-call checks skipped: one instance per process)"))
    if "CoSimulation" in model.interfaces:
        if not model.flag("CoSimulation", "canHandleVariableCommunicationStepSize"):
            out.append(finding("MD-CAPABILITY", "canHandleVariableCommunicationStepSize is false: "
                                                "the varying/small/large step checks are skipped"))
        if not model.flag("CoSimulation", "canGetAndSetFMUstate"):
            out.append(finding("MD-CAPABILITY", "canGetAndSetFMUstate is false: the state round-trip "
                                                "check is skipped (no rollback, no state snapshots)"))
    return out


def check_model_description(tree) -> tuple[ModelInfo | None, list[Finding]]:
    """All static rules on a parsed modelDescription; returns the model records too."""
    root = tree.getroot()
    out = check_version(root)
    if out:
        return None, out
    out += check_xsd(tree)
    model = read_model(tree)
    for check in (check_names, check_value_references, check_variables, check_types, check_units,
                  check_model_structure, check_derivative_refs, check_dimensions,
                  check_default_experiment,
                  check_capabilities):
        out += check(model)
    return model, out


__all__ = ["check_model_description"]
