"""Two tiny C FMUs that have nothing to do with spacecraft: an exponential decay
(state, no feedthrough) and a gain (direct feedthrough), each in FMI 2.0 and
FMI 3.0, co-simulation and/or model exchange.

They serve the demo scenario (``proxops run demo``), the master's tests and the
master benchmark. They are built by the one C FMU pipeline of the project
(:mod:`proxops.contract.cfmu`), like every C FMU of the project.
"""
from __future__ import annotations

import hashlib
from pathlib import Path
from xml.sax.saxutils import escape

from proxops.contract import cfmu, si

HERE = Path(__file__).resolve().parent
MODEL_FILES = ("config.h", "model.c")   # the demo's side of the shared FMI glue
DEFAULT_OUT = HERE.parent.parent / "fmus"

# name, vr, causality, variability, start, unit, description
_VARIABLES = [
    ("k", 0, "parameter", "fixed", 1.0, "1/s", "rate (decay) or gain (gain model)"),
    ("x0", 1, "parameter", "fixed", 1.0, None, "initial state"),
    ("u", 2, "input", "continuous", 0.0, None, "input"),
    ("y", 3, "output", "continuous", None, None, "output"),
    ("t_local", 4, "output", "continuous", None, "s", "the FMU's own time"),
    ("fail_at", 5, "parameter", "fixed", -1.0, "s", "return Error from doStep once t >= fail_at (<0: never)"),
    ("nan_at", 6, "parameter", "fixed", -1.0, "s", "output NaN once t >= nan_at (<0: never)"),
    ("crash_at", 7, "parameter", "fixed", -1.0, "s", "segfault in doStep once t >= crash_at (<0: never)"),
    ("fatal_at", 10, "parameter", "fixed", -1.0, "s", "return Fatal from doStep once t >= fatal_at (<0: never)"),
]
_STATE = ("x", 8, "local", "continuous", None, None, "state")
_DER = ("der(x)", 9, "local", "continuous", None, None, "derivative of x")


def _guid(model, unit, fmi, interfaces):
    h = hashlib.sha1(f"{model}|{unit}|{fmi}|{interfaces}".encode()).hexdigest()
    return "{" + f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}" + "}"


def _unit_defs(units):
    def base(u):
        return " ".join(f'{k}="{v}"' for k, v in si.base_unit_attributes(u).items())
    body = "".join(f'<Unit name="{u}"><BaseUnit {base(u)}/></Unit>' for u in sorted(units))
    return f"<UnitDefinitions>{body}</UnitDefinitions>"


def model_description(model, unit, fmi, interfaces, identifier, variable_step=True):
    io_unit = unit
    rows = []
    for name, vr, caus, var, start, u, desc in _VARIABLES:
        u = io_unit if name in ("u", "y", "x0") and io_unit else u
        rows.append((name, vr, caus, var, start, u, desc))
    me = "me" in interfaces
    if me:
        rows += [(_STATE[0], 8, "local", "continuous", 1.0, io_unit, "state"),
                 (_DER[0], 9, "local", "continuous", None, None, "derivative of x")]
    units = {r[5] for r in rows if r[5]}
    guid = _guid(model, unit, fmi, interfaces)
    feedthrough = model == "gain"
    md = (_md2 if fmi == "2.0" else _md3)(rows, units, guid, identifier, interfaces, feedthrough, model)
    if not variable_step:
        md = md.replace('canHandleVariableCommunicationStepSize="true"',
                        'canHandleVariableCommunicationStepSize="false"')
    return guid, md


def _md2(rows, units, guid, ident, interfaces, feedthrough, model):
    vars_xml, index = [], {}
    for k, (name, vr, caus, var, start, unit, desc) in enumerate(rows, start=1):
        index[name] = k
        init = ""
        if caus == "output":
            init = ' initial="calculated"' if False else ""
        attrs = f'unit="{unit}"' if unit else ""
        start_attr = f' start="{start!r}"' if start is not None else ""
        extra = ' derivative="%d"' % index["x"] if name == "der(x)" else ""
        if caus == "local" and name == "x":
            init = ' initial="exact"'
        elif caus == "local":
            init = ' initial="calculated"'
        vars_xml.append(f'<ScalarVariable name="{escape(name)}" valueReference="{vr}" '
                        f'causality="{caus}" variability="{var}"{init} description="{escape(desc)}">'
                        f'<Real {attrs}{start_attr}{extra}/></ScalarVariable>')
    deps_y = str(index["u"]) if feedthrough else ""
    outputs = (f'<Unknown index="{index["y"]}" dependencies="{deps_y}"/>'
               f'<Unknown index="{index["t_local"]}" dependencies=""/>')
    derivs = f'<Derivatives><Unknown index="{index["der(x)"]}"/></Derivatives>' if "me" in interfaces else ""
    init_unknowns = outputs + (f'<Unknown index="{index["der(x)"]}"/>' if "me" in interfaces else "")
    cs = (f'<CoSimulation modelIdentifier="{ident}" canHandleVariableCommunicationStepSize="true" '
          f'canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>') if "cs" in interfaces else ""
    me = (f'<ModelExchange modelIdentifier="{ident}" canGetAndSetFMUstate="true" '
          f'canSerializeFMUstate="true"/>') if "me" in interfaces else ""
    nstates = ' numberOfEventIndicators="0"'
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="2.0" '
            f'modelName="demo_{model}" guid="{guid}" generationTool="proxops demo" '
            f'variableNamingConvention="structured"{nstates} description="demo {model} model">'
            f'{me}{cs}{_unit_defs(units)}<DefaultExperiment startTime="0" stopTime="10" stepSize="0.1"/>'
            f'<ModelVariables>{"".join(vars_xml)}</ModelVariables><ModelStructure>'
            f'<Outputs>{outputs}</Outputs>{derivs}<InitialUnknowns>{init_unknowns}</InitialUnknowns>'
            f'</ModelStructure></fmiModelDescription>\n')


def _md3(rows, units, guid, ident, interfaces, feedthrough, model):
    vars_xml = ['<Float64 name="time" valueReference="1000" causality="independent" '
                'variability="continuous" unit="s" description="simulation time"/>']
    for name, vr, caus, var, start, unit, desc in rows:
        attrs = f' unit="{unit}"' if unit else ""
        start_attr = f' start="{start!r}"' if start is not None else ""
        init = ""
        if name == "x":
            init = ' initial="exact"'
        elif caus == "local":
            init = ' initial="calculated"'
        extra = ' derivative="8"' if name == "der(x)" else ""
        vars_xml.append(f'<Float64 name="{escape(name)}" valueReference="{vr}" causality="{caus}" '
                        f'variability="{var}"{init}{attrs}{start_attr}{extra} '
                        f'description="{escape(desc)}"/>')
    deps_y = ' dependencies="2"' if feedthrough else ' dependencies=""'
    structure = f'<Output valueReference="3"{deps_y}/><Output valueReference="4" dependencies=""/>'
    if "me" in interfaces:
        structure += '<ContinuousStateDerivative valueReference="9"/>'
    structure += f'<InitialUnknown valueReference="3"{deps_y}/><InitialUnknown valueReference="4" dependencies=""/>'
    if "me" in interfaces:
        structure += '<InitialUnknown valueReference="9"/>'
    cs = (f'<CoSimulation modelIdentifier="{ident}" canHandleVariableCommunicationStepSize="true" '
          f'canGetAndSetFMUState="true" canSerializeFMUState="true"/>') if "cs" in interfaces else ""
    me = (f'<ModelExchange modelIdentifier="{ident}" canGetAndSetFMUState="true" '
          f'canSerializeFMUState="true"/>') if "me" in interfaces else ""
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="3.0" '
            f'modelName="demo_{model}" instantiationToken="{guid}" generationTool="proxops demo" '
            f'variableNamingConvention="structured" description="demo {model} model">'
            f'{me}{cs}{_unit_defs(units)}<DefaultExperiment startTime="0" stopTime="10" stepSize="0.1"/>'
            f'<ModelVariables>{"".join(vars_xml)}</ModelVariables><ModelStructure>{structure}'
            f'</ModelStructure></fmiModelDescription>\n')


def build(model="decay", fmi="2.0", unit=None, interfaces=("cs",), out_dir=None, name=None,
          force=False, variable_step=True) -> Path:
    """Compile one demo FMU; returns its path. Skips the build when up to date."""
    if model not in ("decay", "gain"):
        raise ValueError(f"unknown demo model {model!r}")
    interfaces = tuple(sorted(interfaces))
    tag = "fmi3" if fmi.startswith("3") else "fmi2"
    name = name or f"demo_{model}_{tag}" + ("" if interfaces == ("cs",) else "_" + "_".join(interfaces))
    out_dir = Path(out_dir or DEFAULT_OUT)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{name}.fmu"
    ident = name
    guid, md = model_description(model, unit, "2.0" if tag == "fmi2" else "3.0", interfaces, ident,
                                 variable_step)
    sources = [HERE / "model.c", *cfmu.glue_sources(tag[-1])]
    shipped = [HERE / f for f in MODEL_FILES] + cfmu.glue_sources(tag[-1]) + list(cfmu.GLUE_HEADERS)
    stamp = cfmu.digest(md, *shipped)
    stamp_file = out_dir / ".stamps" / f"{name}.sha1"
    if not force and cfmu.up_to_date(stamp_file, stamp, [target]):
        return target
    cfmu.build_fmu(target, md, identifier=ident, fmi_version=tag[-1], sources=sources,
                   include_dirs=[HERE, cfmu.GLUE_DIR],
                   defines=[f'DEMO_GUID="{guid}"', f"DEMO_GAIN={1 if model == 'gain' else 0}"],
                   cflags=("-shared", "-fPIC", "-O2", "-std=c11", "-Wall", "-Wextra"),
                   files={f"sources/{f.name}": f for f in shipped})
    cfmu.write_stamp(stamp_file, stamp)
    return target


class _DemoCatalog:
    """The demo FMUs, offered to scenarios like project units (``unit = "demo_decay"``)."""

    _UNITS = {"demo_decay": "decay", "demo_gain": "gain"}

    def units(self):
        return [{"name": n, "slot": "demo", "kind": "c",
                 "summary": f"demo {m} model (FMI 2.0 and 3.0, C)"} for n, m in self._UNITS.items()]

    def fmu_paths(self, name, build=True):
        model = self._UNITS[name]
        return [globals()["build"](model, "2.0"), globals()["build"](model, "3.0")]

    def fmu_path(self, name, build=True):
        return self.fmu_paths(name, build)[0]

    def build(self, force=False, only=None):
        out = {}
        for n, m in self._UNITS.items():
            if only and n not in only:
                continue
            out[n] = [globals()["build"](m, "2.0", force=force), globals()["build"](m, "3.0", force=force)]
        return out

    def contract_path(self, slot):
        return None


CATALOG = _DemoCatalog()
