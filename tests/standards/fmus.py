"""Small C FMUs for the standard's corners, compiled at test time by the project's
C FMU pipeline (proxops.contract.cfmu).

Two kinds, and a modelDescription written here for each:

* a *model* on the project's shared FMI glue (contract/cfmu/c, the Reference-FMUs
  pattern): a folder ``c/<name>/`` with ``config.h`` + ``model.c``, as the plant's;
* a corner of the standard the glue does not offer (model exchange with event
  indicators, clocks, arrays with String/Binary, a structural parameter): one C
  source ``c/<name>.c`` writing the FMI functions by hand, plus ``c/stubs.c``
  (weak fallbacks for the functions it does not need). Their point is that corner.
"""
from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path

from proxops.contract import cfmu

HERE = Path(__file__).parent
C_DIR = HERE / "c"
CFLAGS = ("-shared", "-fPIC", "-O1", "-std=gnu99", "-Wall", "-Wno-unused-function")


def guid(name: str) -> str:
    h = hashlib.sha1(name.encode()).hexdigest()
    return "{" + f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}" + "}"


def build(out_dir: Path, name: str, source: str, model_description: str, fmi3: bool,
          identifier: str | None = None, defines: tuple[str, ...] = ()) -> Path:
    """Compile ``c/<source>`` (a model folder on the glue, or a hand-written source
    + stubs) and pack ``<out_dir>/<name>.fmu``.

    ``model_description`` may contain ``{guid}`` and ``{id}``, filled here; the
    same GUID is compiled into the binary as MODEL_GUID."""
    identifier = identifier or name
    token = guid(name)
    md = model_description.replace("{guid}", token).replace("{id}", identifier)
    version = 3 if fmi3 else 2
    model = C_DIR / source
    if model.is_dir():   # config.h + model.c on the shared glue
        sources = [model / "model.c", *cfmu.glue_sources(version)]
        shipped = [model / "config.h", *sources, *cfmu.GLUE_HEADERS]
        return cfmu.build_fmu(out_dir / f"{name}.fmu", md, identifier=identifier, fmi_version=version,
                              sources=sources, include_dirs=[model, cfmu.GLUE_DIR],
                              defines=[f'MODEL_GUID="{token}"', *defines],
                              files={f"sources/{f.name}": f for f in shipped})
    return cfmu.build_fmu(out_dir / f"{name}.fmu", md, identifier=identifier, fmi_version=version,
                          sources=[model, C_DIR / "stubs.c"], cflags=CFLAGS,
                          defines=[f'MODEL_GUID="{token}"', *(["FMI3"] if fmi3 else []), *defines],
                          files={f"sources/{source}": model})


BALL_2 = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="BouncingBall" guid="{guid}"
    generationTool="proxops tests" variableNamingConvention="structured" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="{id}"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="h" valueReference="1" causality="output" variability="continuous" initial="exact">
      <Real start="1" unit="m"/></ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="2" causality="local" variability="continuous" initial="calculated">
      <Real derivative="1" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="3" causality="output" variability="continuous" initial="exact">
      <Real start="0" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="4" causality="local" variability="continuous" initial="calculated">
      <Real derivative="3" unit="m/s2"/></ScalarVariable>
    <ScalarVariable name="g" valueReference="5" causality="parameter" variability="fixed">
      <Real start="9.81" unit="m/s2"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="6" causality="parameter" variability="tunable">
      <Real start="0.7" min="0" max="1" unit="1"/></ScalarVariable>
    <ScalarVariable name="v_min" valueReference="7" causality="local" variability="constant">
      <Real start="0.1" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="t_kick" valueReference="8" causality="parameter" variability="fixed">
      <Real start="-1" unit="s"/></ScalarVariable>
    <ScalarVariable name="dv_kick" valueReference="9" causality="parameter" variability="fixed">
      <Real start="0" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="bounces" valueReference="10" causality="output" variability="discrete" initial="exact">
      <Integer start="0"/></ScalarVariable>
    <ScalarVariable name="kicks" valueReference="11" causality="output" variability="discrete" initial="exact">
      <Integer start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/><Unknown index="3" dependencies=""/>
      <Unknown index="10" dependencies=""/><Unknown index="11" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="3"/><Unknown index="4" dependencies=""/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies="3"/><Unknown index="4" dependencies="5"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""

BALL_3 = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="BouncingBall" instantiationToken="{guid}"
    generationTool="proxops tests" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="{id}"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="h" valueReference="1" causality="output" variability="continuous" initial="exact" start="1" unit="m"/>
    <Float64 name="der(h)" valueReference="2" causality="local" variability="continuous" derivative="1" unit="m/s"/>
    <Float64 name="v" valueReference="3" causality="output" variability="continuous" initial="exact" start="0" unit="m/s"/>
    <Float64 name="der(v)" valueReference="4" causality="local" variability="continuous" derivative="3" unit="m/s2"/>
    <Float64 name="g" valueReference="5" causality="parameter" variability="fixed" start="9.81" unit="m/s2"/>
    <Float64 name="e" valueReference="6" causality="parameter" variability="tunable" start="0.7" min="0" max="1" unit="1"/>
    <Float64 name="v_min" valueReference="7" causality="local" variability="constant" start="0.1" unit="m/s"/>
    <Float64 name="t_kick" valueReference="8" causality="parameter" variability="fixed" start="-1" unit="s"/>
    <Float64 name="dv_kick" valueReference="9" causality="parameter" variability="fixed" start="0" unit="m/s"/>
    <Int32 name="bounces" valueReference="10" causality="output" variability="discrete" initial="exact" start="0"/>
    <Int32 name="kicks" valueReference="11" causality="output" variability="discrete" initial="exact" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/><Output valueReference="3" dependencies=""/>
    <Output valueReference="10" dependencies=""/><Output valueReference="11" dependencies=""/>
    <ContinuousStateDerivative valueReference="2"/><ContinuousStateDerivative valueReference="4"/>
    <InitialUnknown valueReference="2"/><InitialUnknown valueReference="4"/>
    <EventIndicator valueReference="1"/>
  </ModelStructure>
</fmiModelDescription>
"""


def bouncing_ball(out_dir: Path, fmi3: bool, zeno: bool = False) -> Path:
    """zeno: the ball never comes to rest (no v_min), so its bounces come ever closer
    in time -- a chattering event indicator."""
    name = ("BouncingBall3" if fmi3 else "BouncingBall2") + ("Zeno" if zeno else "")
    return build(out_dir, name, "bouncing_ball.c", BALL_3 if fmi3 else BALL_2, fmi3,
                 defines=("ZENO",) if zeno else ())


ARRAYS_3 = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Arrays" instantiationToken="{guid}"
    generationTool="proxops tests" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="{id}" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions><Unit name="1"><BaseUnit/></Unit></UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3" min="1" max="16"/>
    <Float64 name="u" valueReference="2" causality="input" variability="continuous" start="1 2 3" unit="1">
      <Dimension valueReference="1"/></Float64>
    <Float64 name="y" valueReference="3" causality="output" variability="continuous" unit="1">
      <Dimension valueReference="1"/></Float64>
    <Float64 name="sum_u" valueReference="4" causality="output" variability="continuous" unit="1"/>
    <String name="label" valueReference="5" causality="output" variability="discrete"/>
    <Binary name="blob" valueReference="6" causality="output" variability="discrete"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3" dependencies="2"/>
    <Output valueReference="4" dependencies="2"/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <InitialUnknown valueReference="3" dependencies="2"/>
    <InitialUnknown valueReference="4" dependencies="2"/>
    <InitialUnknown valueReference="5" dependencies=""/>
    <InitialUnknown valueReference="6" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
"""


def arrays(out_dir: Path) -> Path:
    return build(out_dir, "Arrays3", "arrays3.c", ARRAYS_3, fmi3=True)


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


CLOCKS_3 = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Clocks" instantiationToken="{guid}"
    generationTool="proxops tests" variableNamingConvention="structured">
  <ScheduledExecution modelIdentifier="{id}"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Clock name="tick" valueReference="1" causality="input" intervalVariability="constant"
        intervalDecimal="0.1"/>
    <Int32 name="count" valueReference="2" causality="output" variability="discrete" clocks="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2"/>
  </ModelStructure>
</fmiModelDescription>
"""


def clocks(out_dir: Path) -> Path:
    return build(out_dir, "Clocks3", "clocks3.c", CLOCKS_3, fmi3=True)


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
