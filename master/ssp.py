"""SSP 1.0 (System Structure and Parameterization) export and import.

``export_ssp(scenario, out.ssp)`` writes one archive other SSP tools load:
``SystemStructure.ssd`` (one Component per instance with its Connectors,
inline ParameterBindings and every Connection expanded to scalars) and the FMUs
under ``resources/``. What SSP 1.0 has no element for -- each instance's
communication step, the ordering, the seed policy and the scenario's metric /
requirement / plot sections -- goes into a ``org.proxops.scenario`` annotation, so
that scenario → SSP → run reproduces the scenario run exactly.

``load_ssp(path)`` reads such an archive (or any SSP 1.0 archive: an instance
without a proxops step annotation takes its FMU's DefaultExperiment stepSize)
into a :class:`~proxops.master.scenario.Scenario`.
"""
from __future__ import annotations

import atexit
import json
import math
import shutil
import tempfile
import zipfile
from pathlib import Path

from lxml import etree

from . import catalog, slotnames, unitdefs
from .errors import ScenarioError
from .fmu import FmuFile, kind_of
from .scenario import Scenario, from_dict
from .ticks import to_seconds

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "px": "urn:proxops:ssp:1",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
OSP_TYPE = "com.opensimulationplatform"  # OSP Interface Specification annotations
PARAMETER_SET_NAME = "initialValues"
ANNOTATION_TYPE = "org.proxops.scenario"
_SSC_TYPE = {"real": "Real", "int": "Integer", "bool": "Boolean"}


def _q(prefix, tag):
    return f"{{{NS[prefix]}}}{tag}"


def _optional_port(sc, spec, var: str) -> bool:
    """Whether ``var`` is an optional port of the instance's slot contract."""
    contract = slotnames.contract_of(spec, sc.path)
    if contract is None:
        return False
    port = slotnames.split_element(var)[0]
    return any(p.name == port and p.optional for p in contract.ports)


def _fmu_path(sc: Scenario, spec) -> Path:
    return catalog.fmu_for_unit(spec.unit, spec.fmi_version) if spec.unit else sc.resolve_fmu_path(spec)


def _scalar_values(fmu: FmuFile, ref: str, value, where):
    els = fmu.elements(ref)
    if els is None:
        raise ScenarioError("parameter for a variable the FMU does not have", instance=where,
                            variable=ref)
    seq = list(value) if isinstance(value, (list, tuple)) else [value]
    if len(seq) != len(els):
        raise ScenarioError(f"{len(seq)} value(s) for {len(els)} element(s)", instance=where,
                            variable=ref)
    return list(zip(els, seq))


def export_ssp(sc: Scenario, out_path) -> Path:
    """Write ``out_path`` (.ssp) for a loaded scenario (overrides already applied)."""
    out_path = Path(out_path)
    root = etree.Element(_q("ssd", "SystemStructureDescription"), nsmap={k: v for k, v in NS.items()},
                         version="1.0", name=sc.name, generationTool="proxops")
    system = etree.SubElement(root, _q("ssd", "System"), name=sc.name,
                              description=sc.description or sc.name)
    elements = etree.SubElement(system, _q("ssd", "Elements"))
    resources, files, units_used, steps, step_ticks = {}, {}, {}, {}, {}
    for name, spec in sc.instances.items():
        path = _fmu_path(sc, spec)
        fmu = files.setdefault(str(path), FmuFile(path))
        res = resources.setdefault(str(path), f"resources/{len(resources)}_{path.name}")
        comp = etree.SubElement(elements, _q("ssd", "Component"), name=name, source=res,
                                type="application/x-fmu-sharedlibrary")
        connectors = etree.SubElement(comp, _q("ssd", "Connectors"))
        for v in fmu.md.modelVariables:
            if v.causality not in ("input", "output", "parameter") or kind_of(v.type) == "other":
                continue
            for el in fmu.elements(v.name):
                c = etree.SubElement(connectors, _q("ssd", "Connector"), name=el.name,
                                     kind=v.causality)
                t = etree.SubElement(c, _q("ssc", _SSC_TYPE[el.kind]))
                unit = spec.units.get(el.name) or el.unit
                if el.kind == "real" and unit:
                    udef = unitdefs.resolve(unit, fmu.units)
                    if udef is not None and udef.exponents is not None:
                        t.set("unit", unit)
                        units_used[unit] = udef
        values = {spec.map.get(k, k): v for k, v in spec.parameters.items()}
        if "seed" in fmu.variables and "seed" not in values and \
                fmu.variables["seed"].causality == "parameter":
            values["seed"] = sc.instance_seed(name)  # explicit: the SSP run draws the same noise
        if values:
            pbs = etree.SubElement(comp, _q("ssd", "ParameterBindings"))
            pb = etree.SubElement(pbs, _q("ssd", "ParameterBinding"))
            pv = etree.SubElement(pb, _q("ssd", "ParameterValues"))
            # one name for every component's set: Ecos applies parameter sets by name across
            # components (ecospy: init(parameter_set=...)), libcosim takes a component's first
            pset = etree.SubElement(pv, _q("ssv", "ParameterSet"), version="1.0",
                                    name=PARAMETER_SET_NAME)
            params = etree.SubElement(pset, _q("ssv", "Parameters"))
            for ref, value in values.items():
                for el, v in _scalar_values(fmu, ref, value, name):
                    p = etree.SubElement(params, _q("ssv", "Parameter"), name=el.name)
                    if el.kind == "real":
                        etree.SubElement(p, _q("ssv", "Real"), value=repr(float(v)))
                    elif el.kind == "int":
                        etree.SubElement(p, _q("ssv", "Integer"), value=str(int(v)))
                    elif el.kind == "bool":
                        etree.SubElement(p, _q("ssv", "Boolean"), value=str(bool(v)).lower())
                    else:
                        etree.SubElement(p, _q("ssv", "String"), value=str(v))
        steps[name] = to_seconds(spec.step_ticks)
        step_ticks[name] = spec.step_ticks
        # OSP-IS step size hint (libcosim, Ecos): the component steps every hint seconds
        osp = etree.SubElement(etree.SubElement(comp, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
                               type=OSP_TYPE)
        etree.SubElement(osp, _q("osp", "StepSizeHint"), value=repr(to_seconds(spec.step_ticks)))
    conns = etree.SubElement(system, _q("ssd", "Connections"))
    for con in sc.connections:
        s_fmu = files[str(_fmu_path(sc, sc.instances[con.src_instance]))]
        d_fmu = files[str(_fmu_path(sc, sc.instances[con.dst_instance]))]
        s_spec, d_spec = sc.instances[con.src_instance], sc.instances[con.dst_instance]
        srcs = s_fmu.elements(s_spec.map.get(con.src_var, con.src_var)) or []
        dsts = d_fmu.elements(d_spec.map.get(con.dst_var, con.dst_var)) or []
        if (not srcs and _optional_port(sc, s_spec, con.src_var)) or \
                (not dsts and _optional_port(sc, d_spec, con.dst_var)):
            continue  # dropped, as in a run: an optional port this instance's unit leaves out
        if not srcs or len(srcs) != len(dsts):
            raise ScenarioError(f"connection {con.text!r} does not expand (check it with proxops run)",
                                file=sc.path)
        for s, d in zip(srcs, dsts):
            etree.SubElement(conns, _q("ssd", "Connection"), startElement=con.src_instance,
                             startConnector=s.name, endElement=con.dst_instance, endConnector=d.name)
    if units_used:
        units = etree.SubElement(root, _q("ssd", "Units"))
        for uname, udef in sorted(units_used.items()):
            u = etree.SubElement(units, _q("ssc", "Unit"), name=uname)
            base = etree.SubElement(u, _q("ssc", "BaseUnit"))
            for k, e in zip(("kg", "m", "s", "A", "K", "mol", "cd", "rad"), udef.exponents):
                if e:
                    base.set(k, str(e))
            if udef.factor != 1.0:
                base.set("factor", repr(udef.factor))
            if udef.offset != 0.0:
                base.set("offset", repr(udef.offset))
    exp = etree.SubElement(root, _q("ssd", "DefaultExperiment"),
                           startTime=repr(to_seconds(sc.start_ticks)),
                           stopTime=repr(to_seconds(sc.stop_ticks)))
    # the OSP fixed-step algorithm's base step: the greatest common divisor of the
    # steps, so every component's step is a whole number of base steps (libcosim
    # would otherwise round a component's step down to a multiple of the base)
    base = 0
    for ticks in step_ticks.values():
        base = math.gcd(base, ticks)
    osp = etree.SubElement(etree.SubElement(exp, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
                           type=OSP_TYPE)
    etree.SubElement(etree.SubElement(osp, _q("osp", "Algorithm")), _q("osp", "FixedStepAlgorithm"),
                     baseStepSize=repr(to_seconds(base)))
    ann = etree.SubElement(etree.SubElement(root, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
                           type=ANNOTATION_TYPE)
    px = etree.SubElement(ann, _q("px", "Scenario"), ordering=sc.ordering, seed=str(sc.seed),
                          algebraicLoops=sc.algebraic_loops, nanPolicy=sc.nan_policy)
    if sc.order:
        px.set("order", " ".join(sc.order))
    for name, h in steps.items():
        etree.SubElement(px, _q("px", "Step"), component=name, stepSize=repr(h))
    extra = {k: v for k, v in sc.extra.items()}
    if sc.requirements:
        extra["requirements"] = sc.requirements
    record = {"formats": sc.record_formats}
    if sc.record_interval_ticks is not None:
        record["interval"] = to_seconds(sc.record_interval_ticks)
    extra["record"] = record
    etree.SubElement(px, _q("px", "Sections")).text = etree.CDATA(json.dumps(extra))
    xml = etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)
    tmp = out_path.with_suffix(".ssp.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", xml)
        for path, res in resources.items():
            z.write(path, res)
    tmp.replace(out_path)
    for f in files.values():
        f.close()
    return out_path


# ---------------------------------------------------------------------------- import
#
# What is read (SSP 1.0 §5 SystemStructureDescription, §6 ParameterValues, §7
# ParameterMapping), and what is refused with one line naming the file and the
# element: docs/master.md has the table.

NS_IN = dict(NS, ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping")
_FMU_TYPE = "application/x-fmu-sharedlibrary"
_EXTRACTED: list[Path] = []  # folders of extracted FMUs, removed by remove_extracted()


def remove_extracted():
    """Remove the folders load_ssp extracted FMUs into. Called at exit and by the
    CLI before it leaves without the interpreter's teardown."""
    while _EXTRACTED:
        shutil.rmtree(_EXTRACTED.pop(), ignore_errors=True)


atexit.register(remove_extracted)


def _parser():
    return etree.XMLParser(resolve_entities=False, no_network=True, huge_tree=False)


def _local(el) -> str:
    return etree.QName(el).localname


class _Archive:
    """The .ssp zip: members addressed by the relative URIs the SSD uses."""

    def __init__(self, path: Path):
        self.path = path
        self.zf = zipfile.ZipFile(path)
        self.names = {n.rstrip("/") for n in self.zf.namelist()}

    def err(self, message, **kw):
        return ScenarioError(message, file=self.path, **kw)

    def member(self, ref: str, what: str, instance=None) -> str:
        from urllib.parse import unquote
        import posixpath
        if ref is None:
            raise self.err(f"{what} has no source", instance=instance)
        if "://" in ref or ref.startswith(("file:", "/")):
            raise self.err(f"{what} {ref!r}: only paths inside the archive are supported by this "
                           "master", instance=instance)
        norm = posixpath.normpath(unquote(ref))
        if norm.startswith("..") or norm.startswith("/"):
            raise self.err(f"{what} {ref!r} points outside the archive", instance=instance)
        if norm not in self.names:
            raise self.err(f"{what} {ref!r} not found in the archive", instance=instance)
        return norm

    def xml(self, member: str):
        try:
            return etree.fromstring(self.zf.read(member), _parser())
        except etree.XMLSyntaxError as exc:
            raise self.err(f"{member}: not well-formed XML: {exc}") from None


def _boolean(text: str) -> bool:
    if text in ("true", "1"):
        return True
    if text in ("false", "0"):
        return False
    raise ValueError(f"not a boolean: {text!r}")


def _read_parameter_set(arch: _Archive, pset, where: str, instance) -> dict:
    """ssv:ParameterSet -> {name: (type tag, value, unit)}."""
    if pset is None or _local(pset) != "ParameterSet":
        raise arch.err(f"{where}: no ssv:ParameterSet", instance=instance)
    out = {}
    for p in pset.findall("ssv:Parameters/ssv:Parameter", NS_IN):
        typed = [c for c in p if isinstance(c.tag, str) and _local(c) != "Annotations"]
        if not typed:
            raise arch.err(f"{where}: parameter {p.get('name')!r} has no value", instance=instance)
        tag, raw = _local(typed[0]), typed[0].get("value")
        try:
            if tag == "Real":
                value = float(raw)
            elif tag == "Integer":
                value = int(raw)
            elif tag == "Boolean":
                value = _boolean(raw)
            elif tag in ("String", "Enumeration"):
                value = raw
            else:
                raise arch.err(f"{where}: parameter {p.get('name')!r} of type {tag} is not "
                               "supported by this master", instance=instance)
        except (TypeError, ValueError):
            raise arch.err(f"{where}: parameter {p.get('name')!r}: bad {tag} value {raw!r}",
                           instance=instance) from None
        out[p.get("name")] = (tag, value, typed[0].get("unit"))
    return out


def _transformation(arch: _Archive, parent, where: str, instance):
    """The ssc transformation inside a Connection or MappingEntry, as a dict, or None."""
    found = [c for c in parent if isinstance(c.tag, str) and _local(c).endswith("Transformation")]
    if not found:
        return None
    if len(found) > 1:
        raise arch.err(f"{where}: more than one transformation", instance=instance)
    t = found[0]
    kind = _local(t)
    try:
        if kind == "LinearTransformation":
            return {"kind": "linear", "factor": float(t.get("factor", 1.0)),
                    "offset": float(t.get("offset", 0.0))}
        conv = {"BooleanMappingTransformation": ("bool", _boolean),
                "IntegerMappingTransformation": ("int", int),
                "EnumerationMappingTransformation": ("enum", str)}.get(kind)
        if conv is None:
            raise arch.err(f"{where}: {kind} is not supported by this master", instance=instance)
        mapping = {conv[1](e.get("source")): conv[1](e.get("target"))
                   for e in t.findall("ssc:MapEntry", NS_IN)}
    except (TypeError, ValueError) as exc:
        raise arch.err(f"{where}: bad {kind}: {exc}", instance=instance) from None
    return {"kind": conv[0], "map": mapping}


def _apply_to_value(t: dict | None, value):
    """A transformation applied to one parameter value (SSP 1.0 §7)."""
    if t is None:
        return value
    if t["kind"] == "linear":
        return t["factor"] * float(value) + t["offset"]
    return t["map"].get(value, value)


def _read_binding(arch: _Archive, binding, where: str, instance) -> dict:
    """One ssd:ParameterBinding: parameter set, prefix stripped, mapping applied ->
    {variable name: (type tag, value, unit)}."""
    btype = binding.get("type", "application/x-ssp-parameter-set")
    if btype != "application/x-ssp-parameter-set":
        raise arch.err(f"{where}: parameter binding type {btype!r} is not supported by this master",
                       instance=instance)
    if binding.get("sourceBase", "SSD") != "SSD":
        raise arch.err(f"{where}: sourceBase={binding.get('sourceBase')!r} is not supported by this "
                       "master (only paths relative to the SSD)", instance=instance)
    src = binding.get("source")
    if src is not None:
        member = arch.member(src, f"{where}: parameter set", instance)
        params = _read_parameter_set(arch, arch.xml(member), f"{where}: {member}", instance)
    else:
        pset = binding.find("ssd:ParameterValues/ssv:ParameterSet", NS_IN)
        params = _read_parameter_set(arch, pset, where, instance)
    prefix = binding.get("prefix", "")
    if prefix:
        params = {n[len(prefix):]: v for n, v in params.items() if n.startswith(prefix)}
    mapping_el = binding.find("ssd:ParameterMapping", NS_IN)
    if mapping_el is None:
        return params
    if mapping_el.get("source") is not None:
        member = arch.member(mapping_el.get("source"), f"{where}: parameter mapping", instance)
        pm = arch.xml(member)
        mwhere = f"{where}: {member}"
    else:
        pm = mapping_el.find("ssm:ParameterMapping", NS_IN)
        mwhere = f"{where}: ParameterMapping"
    if pm is None or _local(pm) != "ParameterMapping":
        raise arch.err(f"{mwhere}: no ssm:ParameterMapping", instance=instance)
    # mapped parameters are renamed (and transformed); the others apply by name
    out = dict(params)
    for entry in pm.findall("ssm:MappingEntry", NS_IN):
        source, renamed = entry.get("source"), entry.get("target")
        if source not in params:
            raise arch.err(f"{mwhere}: MappingEntry source {source!r} is not in the parameter set",
                           instance=instance)
        tag, value, unit = params[source]
        t = _transformation(arch, entry, f"{mwhere}: MappingEntry {source!r}", instance)
        out.pop(source, None)
        out[renamed] = ("Real" if t and t["kind"] == "linear" else tag, _apply_to_value(t, value),
                       unit)
    return out


def _to_scenario_values(arch, params: dict, fmu: FmuFile, instance, what, warnings) -> dict:
    """Check bound parameters against the FMU: unknown names are skipped with a
    warning (SSP 1.0 lets a tool ignore parameters it cannot apply); enumeration
    item names become their values; a unit other than the variable's is refused."""
    out = {}
    for name, (tag, value, unit) in params.items():
        els = fmu.elements(name)
        if els is None:
            warnings.append(f"{arch.path}: {what}: component '{instance}' has no variable "
                            f"'{name}'; the parameter is not applied")
            continue
        var = els[0].variable
        if unit and (els[0].unit or "") != unit:
            raise arch.err(f"{what}: parameter in unit {unit!r} but the variable is in "
                           f"{els[0].unit!r}; converting parameter units is not supported by "
                           "this master", instance=instance, variable=name)
        if tag == "Enumeration":
            items = {i.name: int(i.value) for i in (var.declaredType.items
                                                    if var.declaredType is not None else [])}
            if value not in items:
                raise arch.err(f"{what}: {value!r} is not an item of the variable's enumeration",
                               instance=instance, variable=name)
            value = items[value]
        out[name] = value
    return out


def ssp_data(path, stop_time=None):
    """Read an .ssp archive; returns (scenario data for from_dict, connection
    transformations by connection index, warnings)."""
    path = Path(path)
    if not zipfile.is_zipfile(path):
        raise ScenarioError("not an SSP archive (not a zip file)", file=path)
    arch = _Archive(path)
    if "SystemStructure.ssd" not in arch.names:
        raise arch.err("no SystemStructure.ssd at the archive root")
    root = arch.xml("SystemStructure.ssd")
    warnings: list[str] = []
    if root.get("version") not in ("1.0", None):
        warnings.append(f"{path}: SSD version {root.get('version')!r}; read as SSP 1.0")
    system = root.find("ssd:System", NS_IN)
    if system is None:
        raise arch.err("SystemStructure.ssd has no System")
    px = root.find(f"ssd:Annotations/ssc:Annotation[@type='{ANNOTATION_TYPE}']/px:Scenario", NS_IN)
    steps = {} if px is None else {s.get("component"): float(s.get("stepSize"))
                                   for s in px.findall("px:Step", NS_IN)}
    sections = {} if px is None or px.find("px:Sections", NS_IN) is None else \
        json.loads(px.find("px:Sections", NS_IN).text)
    exp = root.find("ssd:DefaultExperiment", NS_IN)
    base_step = None
    if exp is not None:
        for alg in exp.findall(f"ssd:Annotations/ssc:Annotation[@type='{OSP_TYPE}']/osp:Algorithm/*",
                               NS_IN):
            if _local(alg) != "FixedStepAlgorithm":
                raise arch.err(f"osp:Algorithm {_local(alg)} is not supported by this master "
                               "(only FixedStepAlgorithm)")
            base_step = float(alg.get("baseStepSize"))
    head = {"name": root.get("name") or path.stem, "description": system.get("description", ""),
            "start_time": float(exp.get("startTime", 0.0)) if exp is not None else 0.0,
            "stop_time": float(exp.get("stopTime")) if exp is not None and exp.get("stopTime")
            else None}
    if stop_time is not None:
        head["stop_time"] = float(stop_time)
    if head["stop_time"] is None:
        raise arch.err("the SSP has no DefaultExperiment stopTime; give --stop-time or a "
                       "scenario TOML with stop_time")
    if px is not None:
        head.update(ordering=px.get("ordering", "gauss-seidel"), seed=int(px.get("seed", 0)),
                    algebraic_loops=px.get("algebraicLoops", "error"),
                    nan_policy=px.get("nanPolicy", "error"))
        if px.get("order"):
            head["order"] = px.get("order").split()
    if system.find("ssd:Connectors/ssd:Connector", NS_IN) is not None:
        warnings.append(f"{path}: the System's own connectors are not used by this master")
    if system.find("ssd:SignalDictionaries", NS_IN) is not None:
        raise arch.err("signal dictionaries are not supported by this master")

    tmp = Path(tempfile.mkdtemp(prefix="proxops-ssp-"))
    _EXTRACTED.append(tmp)
    instances, fmus = {}, {}
    elements = system.find("ssd:Elements", NS_IN)
    for k, comp in enumerate([] if elements is None else elements):
        if not isinstance(comp.tag, str):
            continue
        kind = _local(comp)
        name = comp.get("name")
        if kind != "Component":
            raise arch.err(f"element <{kind}> (nested systems, signal dictionary references) is "
                           "not supported by this master", instance=name)
        ctype = comp.get("type", _FMU_TYPE)
        if ctype != _FMU_TYPE:
            raise arch.err(f"component type {ctype!r} is not supported by this master (FMUs only)",
                           instance=name)
        member = arch.member(comp.get("source"), "component source", name)
        extracted = tmp / f"{k}_{Path(member).name}"
        extracted.write_bytes(arch.zf.read(member))
        spec = {"fmu": str(extracted)}
        impl = comp.get("implementation", "any")
        if impl == "ModelExchange":
            spec["interface"] = "me"
        elif impl == "CoSimulation":
            spec["interface"] = "cs"
        elif impl == "ScheduledExecution":
            raise arch.err("implementation=\"ScheduledExecution\" is not supported by this master",
                           instance=name)
        fmu = fmus[name] = FmuFile(extracted)
        hint = None
        for h in comp.findall(f"ssd:Annotations/ssc:Annotation[@type='{OSP_TYPE}']/osp:StepSizeHint",
                              NS_IN):
            hint = float(h.get("value"))
        if base_step is not None:
            # libcosim's fixed-step rule: a component steps every floor(hint / base) base steps
            factor = max(1, int((hint or base_step) / base_step + 1e-9))
            step = base_step * factor
            if hint is not None and abs(step - hint) > 1e-12 * hint:
                warnings.append(f"{path}: component '{name}': step size hint {hint:g} s is not a "
                                f"multiple of the base step {base_step:g} s; it steps every "
                                f"{step:g} s")
        else:
            step = hint if hint is not None else steps.get(name)
        if step is None:
            de = fmu.md.defaultExperiment
            step = float(de.stepSize) if de is not None and de.stepSize else None
        if step is None:
            raise arch.err("no step size for the component: no osp:StepSizeHint, no osp:Algorithm "
                           "baseStepSize and no DefaultExperiment stepSize in its FMU",
                           instance=name)
        spec["step"] = float(step)
        params = {}
        for j, b in enumerate(comp.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS_IN)):
            what = f"component '{name}' ParameterBinding {j + 1}"
            params.update(_to_scenario_values(arch, _read_binding(arch, b, what, name), fmu, name,
                                              what, warnings))
        spec["parameters"] = params
        instances[name] = spec
    # system-level bindings name "component.variable" (after the prefix is stripped)
    for j, b in enumerate(system.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS_IN)):
        what = f"System ParameterBinding {j + 1}"
        for full, value in _read_binding(arch, b, what, None).items():
            comp_name, _, var = full.partition(".")
            if comp_name not in instances or not var:
                warnings.append(f"{path}: {what}: {full!r} names no component.variable; the "
                                "parameter is not applied")
                continue
            instances[comp_name]["parameters"].update(
                _to_scenario_values(arch, {var: value}, fmus[comp_name], comp_name, what, warnings))
    for f in fmus.values():
        f.close()
    connections, transforms = [], {}
    for c in system.findall("ssd:Connections/ssd:Connection", NS_IN):
        s_el, d_el = c.get("startElement"), c.get("endElement")
        text = f"{s_el}.{c.get('startConnector')} -> {d_el}.{c.get('endConnector')}"
        if not s_el or not d_el:
            raise arch.err(f"connection {text!r}: connections to the System's own connectors are "
                           "not supported by this master")
        if c.get("suppressUnitConversion") == "true":
            raise arch.err(f"connection {text!r}: suppressUnitConversion is not supported by this "
                           "master")
        t = _transformation(arch, c, f"connection {text!r}", d_el)
        if t is not None:
            transforms[len(connections)] = t
        connections.append(text)
    data = {"scenario": {k: v for k, v in head.items() if v is not None},
            "instance": instances, "connections": connections}
    for key in ("metrics", "plots", "requirements", "transforms", "images", "record"):
        if key in sections:
            data[key] = sections[key]
    return data, transforms, warnings


def _finish(sc: Scenario, transforms: dict, warnings: list) -> Scenario:
    for index, t in transforms.items():
        sc.connections[index].transform = t  # read by System when it expands connections
    sc.load_warnings = list(warnings)
    return sc


def load_ssp(path, stop_time=None) -> Scenario:
    """Read an .ssp archive into a Scenario (its FMUs extracted to a private folder,
    removed at exit)."""
    data, transforms, warnings = ssp_data(path, stop_time)
    return _finish(from_dict(data, path), transforms, warnings)


def scenario_with_ssp(data: dict, path) -> Scenario:
    """A scenario TOML whose [scenario] names ``ssp = "system.ssp"``: the SSP gives
    the instances and connections, the TOML the scenario options (ordering,
    algebraic loops, recording, requirements...) and may add to each instance
    (parameters, step, interface, integrator, record) or add instances and
    connections of its own."""
    path = Path(path)
    head = dict(data.get("scenario", {}))
    ssp_path = Path(head.pop("ssp")).expanduser()
    if not ssp_path.is_absolute():
        ssp_path = path.parent / ssp_path
    if not ssp_path.is_file():
        raise ScenarioError(f"[scenario] ssp: {ssp_path} not found", file=path)
    ssp, transforms, warnings = ssp_data(ssp_path, head.get("stop_time"))
    merged = {k: v for k, v in ssp.items()}
    merged.update({k: v for k, v in data.items() if k not in ("scenario", "instance", "connections")})
    merged["scenario"] = {**ssp["scenario"], **head}
    instances = dict(ssp["instance"])
    for name, spec in data.get("instance", {}).items():
        if name not in instances:
            instances[name] = spec
            continue
        if not isinstance(spec, dict) or {"fmu", "unit"} & set(spec):
            raise ScenarioError(f"[instance.{name}] comes from the SSP; it may add parameters, "
                                "step, interface, integrator, record, units, map, not fmu/unit",
                                file=path, instance=name)
        base = dict(instances[name])
        base["parameters"] = {**base.get("parameters", {}), **spec.get("parameters", {})}
        base.update({k: v for k, v in spec.items() if k != "parameters"})
        instances[name] = base
    merged["instance"] = instances
    merged["connections"] = list(ssp["connections"]) + list(data.get("connections", []))
    return _finish(from_dict(merged, path), transforms, warnings)


def link_transformation(system, con, s, d, factor, offset, t):
    """A connection's SSP transformation for one scalar link: returns (factor,
    offset, value map). A linear transformation is applied to the source value;
    on top of a unit conversion it is refused (SSP leaves the order open)."""
    where = dict(file=system.scenario.path, instance=con.dst_instance, variable=d.name)
    if t["kind"] == "linear":
        if s.kind != "real":
            raise ScenarioError(f"connection {con.text!r}: LinearTransformation on a {s.variable.type} "
                                "connection", **where)
        if (factor, offset) != (1.0, 0.0):
            raise ScenarioError(f"connection {con.text!r}: a LinearTransformation between "
                                "connectors of different units is not supported by this master",
                                **where)
        return t["factor"], t["offset"], None
    expected = {"bool": "bool", "int": "int", "enum": "int"}[t["kind"]]
    if s.kind != expected or (t["kind"] == "enum") != (s.variable.type == "Enumeration"):
        raise ScenarioError(f"connection {con.text!r}: a {t['kind']} mapping transformation on "
                            f"a {s.variable.type} connection", **where)
    mapping = t["map"]
    if t["kind"] == "enum":  # item names -> the two FMUs' item values
        def items(el):
            dt = el.variable.declaredType
            return {i.name: int(i.value) for i in (dt.items if dt is not None else [])}
        s_items, d_items = items(s), items(d)
        bad = [n for n in mapping if n not in s_items] + \
              [n for n in mapping.values() if n not in d_items]
        if bad:
            raise ScenarioError(f"connection {con.text!r}: EnumerationMappingTransformation names "
                                f"{bad[0]!r}, which is not an item of the connector's enumeration",
                                **where)
        mapping = {s_items[a]: d_items[b] for a, b in mapping.items()}
    elif t["kind"] == "bool":
        mapping = {int(a): int(b) for a, b in mapping.items()}
    return factor, offset, mapping
