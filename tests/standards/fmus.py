"""Small C FMUs for the standard's corners, compiled at test time by the project's
C FMU pipeline (proxops.contract.cfmu).

Each is a *model* on the project's shared FMI glue (contract/cfmu/c, the
Reference-FMUs pattern): a folder ``c/<name>/`` with ``config.h`` + ``model.c``,
as the plant's. Their config.h switches on the corner each stands for: model
exchange with event indicators and an event iteration (bouncing_ball), a
structural parameter sizing arrays with String and Binary outputs (arrays3),
Scheduled Execution with an input clock (clocks3), a step that ends the
simulation (stair2), every FMI 2.0 scalar type (probe2). The modelDescriptions
of the ball, the arrays and the clocks come from the project's one writer
(proxops.contract.cfmu.model_description), the ball's for both FMI versions
from one variable list.
"""
from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path

from proxops.contract import cfmu
from proxops.contract.cfmu import model_description as md

HERE = Path(__file__).parent
C_DIR = HERE / "c"


def guid(name: str) -> str:
    h = hashlib.sha1(name.encode()).hexdigest()
    return "{" + f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}" + "}"


def build(out_dir: Path, name: str, source: str, model_description: str, fmi3: bool,
          identifier: str | None = None, defines: tuple[str, ...] = ()) -> Path:
    """Compile the model ``c/<source>/`` (config.h + model.c) with the shared glue
    and pack ``<out_dir>/<name>.fmu``, its sources shipped.

    ``model_description`` may contain ``{guid}`` and ``{id}``, filled here; the
    same GUID is compiled into the binary as MODEL_GUID."""
    identifier = identifier or name
    token = guid(name)
    text = model_description.replace("{guid}", token).replace("{id}", identifier)
    version = 3 if fmi3 else 2
    model = C_DIR / source
    sources = [model / "model.c", *cfmu.glue_sources(version)]
    shipped = [model / "config.h", *sources, *cfmu.GLUE_HEADERS]
    return cfmu.build_fmu(out_dir / f"{name}.fmu", text, identifier=identifier, fmi_version=version,
                          sources=sources, include_dirs=[model, cfmu.GLUE_DIR],
                          defines=[f'MODEL_GUID="{token}"', *defines],
                          files={f"sources/{f.name}": f for f in shipped})


def _ball_variables(fmi3: bool) -> list[md.Variable]:
    V = md.Variable
    return ([V("time", 0, causality="independent", unit="s")] if fmi3 else []) + [
        V("h", 1, causality="output", initial="exact", unit="m", start=(1,)),
        V("der(h)", 2, unit="m/s", derivative="h", initial=None if fmi3 else "calculated"),
        V("v", 3, causality="output", initial="exact", unit="m/s", start=(0,)),
        V("der(v)", 4, unit="m/s2", derivative="v", initial=None if fmi3 else "calculated"),
        V("g", 5, causality="parameter", variability="fixed", unit="m/s2", start=(9.81,)),
        V("e", 6, causality="parameter", variability="tunable", unit="1", start=(0.7,), min=0, max=1),
        V("v_min", 7, variability="constant", unit="m/s", start=(0.1,)),
        V("t_kick", 8, causality="parameter", variability="fixed", unit="s", start=(-1,)),
        V("dv_kick", 9, causality="parameter", variability="fixed", unit="m/s", start=(0,)),
        V("bounces", 10, "Integer", "output", "discrete", initial="exact", start=(0,)),
        V("kicks", 11, "Integer", "output", "discrete", initial="exact", start=(0,)),
    ]


def ball_model_description(fmi3: bool) -> str:
    """The BouncingBall's modelDescription, FMI 2.0 or 3.0, from one variable list."""
    U = md.Unknown
    return md.write(3 if fmi3 else 2, model_name="BouncingBall", token="{guid}",
                    variables=_ball_variables(fmi3), interfaces={"ModelExchange": {"modelIdentifier": "{id}"}},
                    generation_tool="proxops tests",
                    default_experiment={"startTime": "0", "stopTime": "3", "stepSize": "0.01"},
                    outputs=[U(n, ()) for n in ("h", "v", "bounces", "kicks")],
                    derivatives=[U("der(h)", ("v",)), U("der(v)", ())],
                    initial_unknowns=[U("der(h)", ("v",)), U("der(v)", ("g",))],
                    event_indicators=1, event_indicator_unknowns=[U("h")])


def bouncing_ball(out_dir: Path, fmi3: bool, zeno: bool = False) -> Path:
    """zeno: the ball never comes to rest (no v_min), so its bounces come ever closer
    in time -- a chattering event indicator."""
    name = ("BouncingBall3" if fmi3 else "BouncingBall2") + ("Zeno" if zeno else "")
    return build(out_dir, name, "bouncing_ball", ball_model_description(fmi3), fmi3,
                 defines=("ZENO",) if zeno else ())


def arrays_model_description() -> str:
    V, U = md.Variable, md.Unknown
    variables = [
        V("time", 0, causality="independent"),
        V("n", 1, "UInt64", "structuralParameter", "fixed", start=(3,), min=1, max=16),
        V("u", 2, causality="input", unit="1", start=(1, 2, 3), dimension="n"),
        V("y", 3, causality="output", unit="1", dimension="n"),
        V("sum_u", 4, causality="output", unit="1"),
        V("label", 5, "String", "output", "discrete"),
        V("blob", 6, "Binary", "output", "discrete"),
    ]
    unknowns = [U("y", ("u",)), U("sum_u", ("u",)), U("label", ()), U("blob", ())]
    return md.write(3, model_name="Arrays", token="{guid}", variables=variables,
                    interfaces={"CoSimulation": {"modelIdentifier": "{id}",
                                                 "canHandleVariableCommunicationStepSize": "true"}},
                    generation_tool="proxops tests",
                    default_experiment={"startTime": "0", "stopTime": "1", "stepSize": "0.1"},
                    outputs=unknowns, initial_unknowns=unknowns)


def arrays(out_dir: Path) -> Path:
    return build(out_dir, "Arrays3", "arrays3", arrays_model_description(), fmi3=True)


STAIR_2 = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Stair" guid="{guid}" generationTool="proxops tests"
    variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{id}" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.2"/>
  <ModelVariables>
    <ScalarVariable name="counter" valueReference="1" causality="output" variability="discrete" initial="exact">
      <Integer start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies=""/></Outputs>
  </ModelStructure>
</fmiModelDescription>
"""


def stair(out_dir: Path) -> Path:
    return build(out_dir, "Stair2", "stair2", STAIR_2, fmi3=False)


def clocks_model_description() -> str:
    V = md.Variable
    variables = [
        V("time", 0, causality="independent"),
        V("tick", 1, "Clock", "input", None, interval_variability="constant", interval_decimal=0.1),
        V("count", 2, "Integer", "output", "discrete", clocks=("tick",)),
    ]
    return md.write(3, model_name="Clocks", token="{guid}", variables=variables,
                    interfaces={"ScheduledExecution": {"modelIdentifier": "{id}"}},
                    generation_tool="proxops tests", outputs=[md.Unknown("count")])


def clocks(out_dir: Path) -> Path:
    return build(out_dir, "Clocks3", "clocks3", clocks_model_description(), fmi3=True)


def variant(src: Path, dst: Path, edit=None, extra: dict | None = None) -> Path:
    """A copy of an FMU with its modelDescription passed through ``edit(text)``
    and ``extra`` members (name -> bytes) appended (duplicates allowed)."""
    import warnings
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "modelDescription.xml" and edit is not None:
                data = edit(data.decode()).encode()
            zout.writestr(info, data)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # zipfile warns on a duplicate name: wanted here
            for name, data in (extra or {}).items():
                zout.writestr(name, data)
    return dst


PROBE_2 = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Probe" guid="{guid}" generationTool="proxops tests"
    variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{id}" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions><Unit name="1"><BaseUnit/></Unit></UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Mode"><Enumeration>
      <Item name="Off" value="1"/><Item name="On" value="2"/><Item name="Boost" value="3"/>
    </Enumeration></SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="r_in" valueReference="0" causality="input" variability="continuous"><Real unit="1" start="0"/></ScalarVariable>
    <ScalarVariable name="echo_r" valueReference="1" causality="output" variability="continuous" initial="calculated"><Real unit="1"/></ScalarVariable>
    <ScalarVariable name="r_par" valueReference="2" causality="parameter" variability="fixed"><Real unit="1" start="1.5"/></ScalarVariable>
    <ScalarVariable name="r_par_out" valueReference="3" causality="output" variability="discrete" initial="calculated"><Real unit="1"/></ScalarVariable>
    <ScalarVariable name="count" valueReference="0" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <ScalarVariable name="i_in" valueReference="1" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="echo_i" valueReference="2" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <ScalarVariable name="i_par" valueReference="3" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
    <ScalarVariable name="i_par_out" valueReference="4" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <ScalarVariable name="phase" valueReference="5" causality="output" variability="discrete" initial="calculated"><Enumeration declaredType="Mode"/></ScalarVariable>
    <ScalarVariable name="e_in" valueReference="6" causality="input" variability="discrete"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
    <ScalarVariable name="echo_e" valueReference="7" causality="output" variability="discrete" initial="calculated"><Enumeration declaredType="Mode"/></ScalarVariable>
    <ScalarVariable name="mode_par" valueReference="8" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
    <ScalarVariable name="mode_par_out" valueReference="9" causality="output" variability="discrete" initial="calculated"><Enumeration declaredType="Mode"/></ScalarVariable>
    <ScalarVariable name="odd" valueReference="0" causality="output" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>
    <ScalarVariable name="b_in" valueReference="1" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="echo_b" valueReference="2" causality="output" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>
    <ScalarVariable name="flag" valueReference="3" causality="parameter" variability="fixed"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="flag_out" valueReference="4" causality="output" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies="1"/><Unknown index="4" dependencies=""/><Unknown index="5" dependencies=""/><Unknown index="7" dependencies="6"/><Unknown index="9" dependencies=""/><Unknown index="10" dependencies=""/><Unknown index="12" dependencies="11"/><Unknown index="14" dependencies=""/><Unknown index="15" dependencies=""/><Unknown index="17" dependencies="16"/><Unknown index="19" dependencies=""/></Outputs>
    <InitialUnknowns><Unknown index="2" dependencies="1"/><Unknown index="4" dependencies="3"/><Unknown index="5" dependencies=""/><Unknown index="7" dependencies="6"/><Unknown index="9" dependencies="8"/><Unknown index="10" dependencies=""/><Unknown index="12" dependencies="11"/><Unknown index="14" dependencies="13"/><Unknown index="15" dependencies=""/><Unknown index="17" dependencies="16"/><Unknown index="19" dependencies="18"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def probe(out_dir: Path) -> Path:
    return build(out_dir, "Probe2", "probe2", PROBE_2, fmi3=False)
