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

from proxops.contract import cfmu
from proxops.contract.cfmu import model_description as md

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


def model_description(model, unit, fmi, interfaces, identifier, variable_step=True):
    """(guid, modelDescription.xml text) of one demo FMU; ``unit``: of u, y, x0 and x."""
    variables = []
    for name, vr, caus, var, start, u, desc in _VARIABLES:
        u = unit if name in ("u", "y", "x0") and unit else u
        variables.append(md.Variable(name, vr, causality=caus, variability=var, unit=u,
                                     start=(start,) if start is not None else None, description=desc))
    me = "me" in interfaces
    if me:
        variables += [md.Variable(_STATE[0], _STATE[1], variability="continuous", initial="exact", unit=unit,
                                  start=(1.0,), description=_STATE[6]),
                      md.Variable(_DER[0], _DER[1], variability="continuous", initial="calculated",
                                  derivative=_STATE[0], description=_DER[6])]
    if fmi != "2.0":
        variables.insert(0, md.Variable("time", 1000, causality="independent", unit="s",
                                        description="simulation time"))
    guid = _guid(model, unit, fmi, interfaces)
    outputs = [md.Unknown("y", ("u",) if model == "gain" else ()), md.Unknown("t_local", ())]
    derivatives = [md.Unknown(_DER[0])] if me else []
    state = "FMUstate" if fmi == "2.0" else "FMUState"
    kinds = {}
    if me:
        kinds["ModelExchange"] = {"modelIdentifier": identifier, f"canGetAndSet{state}": "true",
                                  f"canSerialize{state}": "true"}
    if "cs" in interfaces:
        kinds["CoSimulation"] = {"modelIdentifier": identifier,
                                 "canHandleVariableCommunicationStepSize": "true" if variable_step else "false",
                                 f"canGetAndSet{state}": "true", f"canSerialize{state}": "true"}
    text = md.write(2 if fmi == "2.0" else 3, model_name=f"demo_{model}", token=guid, variables=variables,
                    interfaces=kinds, description=f"demo {model} model", generation_tool="proxops demo",
                    default_experiment={"startTime": "0", "stopTime": "10", "stepSize": "0.1"},
                    outputs=outputs, derivatives=derivatives, initial_unknowns=outputs + derivatives,
                    event_indicators=0)
    return guid, text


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
    fmu_path = out_dir / f"{name}.fmu"
    ident = name
    guid, text = model_description(model, unit, "2.0" if tag == "fmi2" else "3.0", interfaces, ident,
                                 variable_step)
    sources = [HERE / "model.c", *cfmu.glue_sources(tag[-1])]
    shipped = [HERE / f for f in MODEL_FILES] + cfmu.glue_sources(tag[-1]) + list(cfmu.GLUE_HEADERS)
    stamp = cfmu.digest(text, *shipped)
    stamp_file = out_dir / ".stamps" / f"{name}.sha1"
    if not force and cfmu.up_to_date(stamp_file, stamp, [fmu_path]):
        return fmu_path
    cfmu.build_fmu(fmu_path, text, identifier=ident, fmi_version=tag[-1], sources=sources,
                   include_dirs=[HERE, cfmu.GLUE_DIR],
                   defines=[f'DEMO_GUID="{guid}"', f"DEMO_GAIN={1 if model == 'gain' else 0}"],
                   cflags=("-shared", "-fPIC", "-O2", "-std=c11", "-Wall", "-Wextra"),
                   files={f"sources/{f.name}": f for f in shipped})
    cfmu.write_stamp(stamp_file, stamp)
    return fmu_path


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
