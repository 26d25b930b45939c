"""The one modelDescription writer of the project's FMUs (lxml), FMI 2.0 and 3.0.

A model lists its variables once (:class:`Variable`) and its model structure by
variable names (:class:`Unknown`); :func:`write` gives the modelDescription.xml
text for either FMI version: FMI 2.0 ``ScalarVariable``s with 1-based indices in
``ModelStructure``, FMI 3.0 typed variables (``Float64``, ``Int32``,
``Boolean``, ``String``, ``UInt64``, ``Binary``, ``Clock``; arrays with a
``<Dimension>``, fixed or sized by a structural parameter) with value references.
Units get their ``<BaseUnit>`` from the SI table (:mod:`proxops.contract.si`).
The C FMUs (plant, decoupled controller, demo and test models) and the Python
units (``UnitSlave.model_description`` in ``units/common/fmu_slave.py``) all
take their modelDescription.xml from :func:`write`.
"""
from __future__ import annotations

from dataclasses import dataclass

from lxml import etree

from proxops.contract import si

_FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String",
              "UInt64": "UInt64", "Binary": "Binary", "Clock": "Clock"}
_FMI3_ONLY = ("UInt64", "Binary", "Clock")


@dataclass(frozen=True)
class Variable:
    name: str
    vr: int
    type: str = "Real"             # Real | Integer | Boolean | String; FMI 3.0 also UInt64 | Binary | Clock
    causality: str = "local"
    variability: str | None = "continuous"   # None: no attribute (a Clock's)
    initial: str | None = None
    unit: str | None = None
    start: tuple | None = None     # size values (None: no start attribute)
    size: int = 1                  # > 1: an FMI 3.0 array
    description: str | None = None
    derivative: str | None = None  # the name of the state this is the derivative of
    min: float | None = None
    max: float | None = None
    dimension: str | None = None   # FMI 3.0: the array is sized by this structural parameter (a name)
    clocks: tuple[str, ...] = ()   # FMI 3.0: the clocks (names) this variable is clocked by
    interval_variability: str | None = None   # FMI 3.0 Clock: constant | fixed | tunable | changing | ...
    interval_decimal: float | None = None     # FMI 3.0 Clock: its interval, s


@dataclass(frozen=True)
class Unknown:
    """An entry of ModelStructure; dependencies None leaves the attribute out."""
    name: str
    dependencies: tuple[str, ...] | None = None
    kinds: tuple[str, ...] | None = None


def _value(v: Variable, x) -> str:
    if v.type == "Real":
        return repr(float(x))
    if v.type == "Boolean":
        return "true" if x else "false"
    if v.type == "String":
        return str(x)
    return str(int(x))


def _attrs(pairs) -> dict[str, str]:
    return {k: v for k, v in pairs if v is not None}


def _unit_definitions(root, variables):
    units = sorted({v.unit for v in variables if v.unit})
    if not units:
        return
    defs = etree.SubElement(root, "UnitDefinitions")
    for unit in units:
        etree.SubElement(etree.SubElement(defs, "Unit", name=unit), "BaseUnit", si.base_unit_attributes(unit))


def _variable_fmi2(parent, v: Variable, index: dict[str, int]):
    if v.size != 1:
        raise ValueError(f"variable {v.name!r}: FMI 2.0 has no arrays (give its scalars)")
    if v.type in _FMI3_ONLY or v.dimension or v.clocks:
        raise ValueError(f"variable {v.name!r}: FMI 2.0 has no {v.type if v.type in _FMI3_ONLY else 'structural sizes or clocks'}")
    sv = etree.SubElement(parent, "ScalarVariable", _attrs([
        ("name", v.name), ("valueReference", str(v.vr)), ("description", v.description),
        ("causality", v.causality), ("variability", v.variability), ("initial", v.initial)]))
    etree.SubElement(sv, v.type, _attrs([
        ("unit", v.unit if v.type == "Real" else None),
        ("start", _value(v, v.start[0]) if v.start is not None else None),
        ("min", _value(v, v.min) if v.min is not None else None),
        ("max", _value(v, v.max) if v.max is not None else None),
        ("derivative", str(index[v.derivative]) if v.derivative else None)]))


def _variable_fmi3(parent, v: Variable, vr_of: dict[str, int]):
    # FMI 3.0 gives a String's start as <Start value=".."/> children, not an attribute
    start_attribute = v.start is not None and v.type != "String"
    el = etree.SubElement(parent, _FMI3_TYPE[v.type], _attrs([
        ("name", v.name), ("valueReference", str(v.vr)), ("description", v.description),
        ("causality", v.causality), ("variability", v.variability), ("initial", v.initial),
        ("unit", v.unit if v.type == "Real" else None),
        ("start", " ".join(_value(v, x) for x in v.start) if start_attribute else None),
        ("min", _value(v, v.min) if v.min is not None else None),
        ("max", _value(v, v.max) if v.max is not None else None),
        ("derivative", str(vr_of[v.derivative]) if v.derivative else None),
        ("clocks", " ".join(str(vr_of[c]) for c in v.clocks) if v.clocks else None),
        ("intervalVariability", v.interval_variability),
        ("intervalDecimal", repr(float(v.interval_decimal)) if v.interval_decimal is not None else None)]))
    if v.type == "String" and v.start is not None:
        for x in v.start:
            etree.SubElement(el, "Start", value=_value(v, x))
    if v.dimension:
        etree.SubElement(el, "Dimension", valueReference=str(vr_of[v.dimension]))
    elif v.size > 1:
        etree.SubElement(el, "Dimension", start=str(v.size))


def _unknown(parent, tag: str, u: Unknown, ref: dict[str, int], key: str):
    etree.SubElement(parent, tag, _attrs([
        (key, str(ref[u.name])),
        ("dependencies", " ".join(str(ref[d]) for d in u.dependencies) if u.dependencies is not None else None),
        ("dependenciesKind", " ".join(u.kinds) if u.kinds else None)]))


def _annotations(root, fmi2: bool, annotations: dict[str, list[tuple[str, dict[str, str]]]]):
    """A tool's own elements: FMI 2.0 VendorAnnotations/Tool, FMI 3.0 Annotations/Annotation."""
    if not annotations:
        return
    group = etree.SubElement(root, "VendorAnnotations" if fmi2 else "Annotations")
    for tool, elements in annotations.items():
        holder = etree.SubElement(group, "Tool", name=tool) if fmi2 else \
            etree.SubElement(group, "Annotation", type=tool)
        for tag, attrs in elements:
            etree.SubElement(holder, tag, attrs)


def write(fmi_version: int, *, model_name: str, token: str, variables: list[Variable],
          interfaces: dict[str, dict[str, str]], description: str | None = None,
          generation_tool: str | None = None, default_experiment: dict[str, str] | None = None,
          log_categories: list[tuple[str, str]] = (), source_files: list[str] = (),
          outputs: list[Unknown] = (), derivatives: list[Unknown] = (),
          initial_unknowns: list[Unknown] = (), event_indicators: int | None = None,
          event_indicator_unknowns: list[Unknown] = (),
          attributes: dict[str, str] | None = None,
          annotations: dict[str, list[tuple[str, dict[str, str]]]] | None = None) -> str:
    """modelDescription.xml of one FMU. ``interfaces``: ``{"CoSimulation": {attr: value}}``
    and/or ``"ModelExchange"``, in the order to write them; ``source_files`` (FMI 2.0)
    go into the CoSimulation element. ``attributes``: more attributes of the root
    (author, license, generationDateAndTime, ...); ``annotations``: per tool, the
    elements (tag, attributes) a tool keeps in the model description.
    ``event_indicators``: FMI 2.0's numberOfEventIndicators; ``event_indicator_unknowns``:
    FMI 3.0's EventIndicator elements (the variables whose sign changes are the state events)."""
    fmi2 = int(fmi_version) == 2
    root = etree.Element("fmiModelDescription", _attrs([
        ("fmiVersion", "2.0" if fmi2 else "3.0"), ("modelName", model_name),
        ("guid" if fmi2 else "instantiationToken", token), ("description", description),
        ("generationTool", generation_tool), ("variableNamingConvention", "structured"),
        ("numberOfEventIndicators", str(event_indicators) if fmi2 and event_indicators is not None else None),
        *(attributes or {}).items()]))
    for tag, attrs in interfaces.items():
        el = etree.SubElement(root, tag, attrs)
        if fmi2 and tag == "CoSimulation" and source_files:
            files = etree.SubElement(el, "SourceFiles")
            for name in source_files:
                etree.SubElement(files, "File", name=name)
    _unit_definitions(root, variables)
    if log_categories:
        cats = etree.SubElement(root, "LogCategories")
        for name, text in log_categories:
            etree.SubElement(cats, "Category", name=name, description=text)
    if default_experiment:
        etree.SubElement(root, "DefaultExperiment", default_experiment)
    if fmi2:   # FMI 2.0 keeps them before the variables, FMI 3.0 after the model structure
        _annotations(root, fmi2, annotations)
    mv = etree.SubElement(root, "ModelVariables")
    index = {v.name: k for k, v in enumerate(variables, start=1)}
    vr_of = {v.name: v.vr for v in variables}
    for v in variables:
        (_variable_fmi2 if fmi2 else _variable_fmi3)(mv, v, index if fmi2 else vr_of)
    ms = etree.SubElement(root, "ModelStructure")
    if fmi2:
        for tag, unknowns in (("Outputs", outputs), ("Derivatives", derivatives),
                              ("InitialUnknowns", initial_unknowns)):
            if unknowns:
                group = etree.SubElement(ms, tag)
                for u in unknowns:
                    _unknown(group, "Unknown", u, index, "index")
    else:
        for tag, unknowns in (("Output", outputs), ("ContinuousStateDerivative", derivatives),
                              ("InitialUnknown", initial_unknowns), ("EventIndicator", event_indicator_unknowns)):
            for u in unknowns:
                _unknown(ms, tag, u, vr_of, "valueReference")
        _annotations(root, fmi2, annotations)
    return _text(root)


def _text(root) -> str:
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + etree.tostring(root, encoding="unicode",
                                                                       pretty_print=True)


def relaid(xml: bytes) -> str:
    """A model description laid out as :func:`write` lays it out: for a tool that
    takes the writer's tree and serialises it again its own way (pythonfmu's builder
    uses minidom), so the file in the FMU is the writer's text again."""
    return _text(etree.fromstring(xml, etree.XMLParser(remove_blank_text=True)))


def build_description(model_identifier: str, source_files: list[str]) -> str:
    """sources/buildDescription.xml of an FMI 3.0 source distribution (C11, libm)."""
    root = etree.Element("fmiBuildDescription", fmiVersion="3.0")
    config = etree.SubElement(root, "BuildConfiguration", modelIdentifier=model_identifier)
    files = etree.SubElement(config, "SourceFileSet", language="C11")
    for name in source_files:
        etree.SubElement(files, "SourceFile", name=name)
    etree.SubElement(config, "Library", name="m", description="libm (not on Windows)")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + etree.tostring(root, encoding="unicode", pretty_print=True)
