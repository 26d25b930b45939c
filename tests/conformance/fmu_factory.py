"""Build real test FMUs for the conformance tests: a small C FMI 2.0 co-simulation
FMU compiled by the project's C FMU pipeline (proxops.contract.cfmu), in good and deliberately broken
variants, and helpers that rewrite an archive (its modelDescription or members).
"""
from __future__ import annotations

import zipfile
from pathlib import Path

from lxml import etree

from proxops.contract import cfmu

HERE = Path(__file__).parent
C_SOURCE = HERE / "fmus" / "lag_fmi2.c"
CFLAGS = ("-shared", "-fPIC", "-O1", "-std=gnu99", "-Wall")
GUID = "{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
MODEL_IDENTIFIER = "lag"

MODEL_DESCRIPTION = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="lag" guid="{GUID}"
    description="first-order lag, for the conformance tests" generationTool="proxops tests"
    variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="tau" valueReference="0" causality="parameter" variability="fixed">
      <Real start="0.5" unit="s" min="1e-9"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous">
      <Real start="1.0" unit="m"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/></ScalarVariable>
    <ScalarVariable name="x0" valueReference="3" causality="parameter" variability="fixed">
      <Real start="0.0" unit="m"/></ScalarVariable>
    <ScalarVariable name="bias" valueReference="4" causality="parameter" variability="fixed">
      <Real start="0.0" unit="m"/></ScalarVariable>
    <ScalarVariable name="n_steps" valueReference="0" causality="output" variability="discrete" initial="calculated">
      <Integer/></ScalarVariable>
    <ScalarVariable name="positive" valueReference="0" causality="output" variability="discrete" initial="calculated">
      <Boolean/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="4 5"/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies="4 5"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def compile_binary(out: Path, defines: tuple[str, ...] = (), source: Path = C_SOURCE,
                   link: tuple[str, ...] = (), libs: tuple[str, ...] = ("m",)) -> Path:
    """Compile lag_fmi2.c (or a variant ``source``) into a shared library with
    -D<define> for each variant switch; ``link``: extra linker flags before ``libs``."""
    return cfmu.compile_library("lag test FMU", [source], out, defines=defines, cflags=CFLAGS + link, libs=libs)


def pack_fmu(path: Path, binary: Path, model_description: str | bytes = MODEL_DESCRIPTION,
             extra: dict[str, bytes] | None = None) -> Path:
    """Write an FMU archive with the standard layout."""
    return cfmu.pack_fmu(path, model_description, identifier=MODEL_IDENTIFIER, fmi_version=2, library=binary,
                         files={"sources/lag_fmi2.c": C_SOURCE, **(extra or {})})


def edit_model_description(src: Path, dst: Path, edit) -> Path:
    """Copy an FMU, applying ``edit(root_element)`` to its modelDescription (lxml tree)."""
    with zipfile.ZipFile(src) as zin:
        root = etree.fromstring(zin.read("modelDescription.xml"))
        edit(root)
        md = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
        return rewrite_archive(src, dst, {"modelDescription.xml": md})


def rewrite_archive(src: Path, dst: Path, replace: dict[str, bytes | None]) -> Path:
    """Copy an FMU archive, replacing (bytes) or dropping (None) the named members."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            if info.filename in replace:
                continue
            zout.writestr(info, zin.read(info))
        for name, data in replace.items():
            if data is not None:
                zout.writestr(name, data)
    return dst


def variable(root, name: str):
    """The <ScalarVariable> element called ``name``."""
    (element,) = root.xpath(f"ModelVariables/ScalarVariable[@name='{name}']")
    return element


MODEL_DESCRIPTION_FMI3 = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="lag3" instantiationToken="{8c4e810f-3df3-4a00-8276-176fa3c9f003}"
    variableNamingConvention="structured">
  <CoSimulation modelIdentifier="lag" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="tau" valueReference="1" causality="parameter" variability="fixed" start="0.5" unit="s"/>
    <Float64 name="u" valueReference="2" causality="input" start="1.0" unit="m"/>
    <Float64 name="y" valueReference="3" causality="output" unit="m"/>
    <Int32 name="n_steps" valueReference="4" causality="output"/>
    <Float64 name="r" valueReference="5" causality="output" unit="m"><Dimension start="3"/></Float64>
    <UInt64 name="n" valueReference="7" causality="structuralParameter" variability="fixed" start="2"/>
    <Float64 name="s" valueReference="6" causality="output" unit="m"><Dimension valueReference="7"/></Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3"/>
    <Output valueReference="4"/>
    <Output valueReference="5"/>
    <Output valueReference="6"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
  </ModelStructure>
</fmiModelDescription>
"""


def pack_fmi3_static(path: Path, binary: Path, model_description: str = MODEL_DESCRIPTION_FMI3) -> Path:
    """An FMI 3.0 archive for static checks only (the binary is the FMI 2.0 one)."""
    return cfmu.pack_fmu(path, model_description, identifier=MODEL_IDENTIFIER, fmi_version=3, library=binary)
