"""Builders of the foreign units the exchange tests plug into our scenarios: FMUs
made the way a partner would make them, with none of the project's unit code.

* ``build_imu_c``: an IMU in plain C (FMI 2.0, its own hand-written FMI
  functions) compiled by the project's C FMU pipeline (proxops.contract.cfmu);
  its own names, its gyro in deg/s.
* ``build_controller_fmi3``: a pythonfmu3 (FMI 3.0) controller with Float64
  array ports in deg and kN (fmus/foreign_ctl3.py), packed with the build-time
  numpy fix of ``proxops.units.build.build_pythonfmu3``.
* ``build_guidance_fmi3``: a pythonfmu3 (FMI 3.0) guidance with Float64 array
  ports in deg and its own arm model (fmus/foreign_guidance3.py).
* ``build_controller_casadi``: the same law written in CasADi and exported by
  CasADi's own FMU export (fmus/casadi_ctl.py, FMI 3.0 model exchange), run as
  the partner would run it, in its own process.
"""
from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

from proxops.contract import cfmu
from proxops.units.build import build_pythonfmu3

HERE = Path(__file__).parent / "fmus"
IMU_MAP = HERE / "imu_c_map.toml"
CTL_MAP = HERE / "foreign_ctl3_map.toml"
CTL_SCRIPT = HERE / "foreign_ctl3.py"
GUIDANCE_SCRIPT = HERE / "foreign_guidance3.py"
GUIDANCE_MAP = HERE / "foreign_guidance3_map.toml"
CASADI_SCRIPT = HERE / "casadi_ctl.py"
CASADI_MAP = HERE / "casadi_ctl_map.toml"

IMU_GUID = "{4f1d5a2e-7c1b-4d0e-9a57-1c0ffee10000}"

_DEG_S = 0.017453292519943295


def _imu_model_description() -> str:
    rows = []
    names = [(f"rate_true[{k}]", "input", "deg/s") for k in (1, 2, 3)] + \
            [(f"acc_true[{k}]", "input", "m/s2") for k in (1, 2, 3)] + \
            [(f"gyro[{k}]", "output", "deg/s") for k in (1, 2, 3)] + \
            [(n, "output", "m/s2") for n in ("ax", "ay", "az")]
    for vr, (name, causality, unit) in enumerate(names):
        if causality == "input":
            rows.append(f'<ScalarVariable name="{name}" valueReference="{vr}" causality="input" '
                        f'variability="continuous"><Real start="0" unit="{unit}"/></ScalarVariable>')
        else:
            rows.append(f'<ScalarVariable name="{name}" valueReference="{vr}" causality="output" '
                        f'variability="continuous" initial="exact"><Real start="0" unit="{unit}"/>'
                        '</ScalarVariable>')
    rows.append('<ScalarVariable name="gyro_bias" valueReference="12" causality="parameter" '
                'variability="fixed"><Real start="0" unit="deg/s"/></ScalarVariable>')
    rows.append('<ScalarVariable name="seed" valueReference="0" causality="parameter" '
                'variability="fixed"><Integer start="0"/></ScalarVariable>')
    outputs = "".join(f'<Unknown index="{i}" dependencies=""/>' for i in range(7, 13))
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="partner_imu" guid="{IMU_GUID}"
    description="a partner's IMU in plain C: sampled rate (deg/s) and specific force"
    generationTool="hand-written C" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="partner_imu" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="deg/s"><BaseUnit rad="1" s="-1" factor="{_DEG_S}"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    {chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure><Outputs>{outputs}</Outputs></ModelStructure>
</fmiModelDescription>
"""


def build_imu_c(out_dir: Path) -> Path:
    return cfmu.build_fmu(out_dir / "partner_imu.fmu", _imu_model_description(), identifier="partner_imu",
                          fmi_version=2, sources=[HERE / "imu_c.c"], libs=(),
                          cflags=("-shared", "-fPIC", "-O1", "-std=c99", "-Wall", "-Werror"),
                          files={"sources/imu_c.c": HERE / "imu_c.c"})


def build_controller_fmi3(out_dir: Path, **constants) -> Path:
    """The pythonfmu3 controller; ``constants`` (e.g. JOINT_KD=5.0) rewrite its
    module constants in a copy with its own module/class name (variants)."""
    script = CTL_SCRIPT
    if constants:
        suffix = "_".join(f"{k.lower()}{str(v).replace('.', 'p')}" for k, v in sorted(constants.items()))
        name = f"foreign_ctl3_{suffix}"
        text = CTL_SCRIPT.read_text().replace("class foreign_ctl3(", f"class {name}(")
        for key, value in constants.items():
            lines = [f"{key} = {value!r}" if ln.startswith(f"{key} = ") else ln for ln in text.splitlines()]
            text = "\n".join(lines) + "\n"
        script = out_dir / f"{name}.py"
        out_dir.mkdir(parents=True, exist_ok=True)
        script.write_text(text)
    return build_pythonfmu3(script, out_dir)


def build_guidance_fmi3(out_dir: Path) -> Path:
    return build_pythonfmu3(GUIDANCE_SCRIPT, out_dir)


def build_controller_casadi(out_dir: Path, as_exported: bool = False) -> Path:
    """casadi_ctl.fmu in ``out_dir``; ``as_exported``: without the script's repair of
    the unit definitions CasADi leaves out."""
    args = [sys.executable, str(CASADI_SCRIPT), str(out_dir)] + (["--as-exported"] if as_exported else [])
    done = subprocess.run(args, capture_output=True, text=True)  # stderr: gcc's warnings on CasADi's C
    if done.returncode != 0:
        raise RuntimeError(f"{CASADI_SCRIPT.name} failed: {done.stderr[-2000:]}")
    return Path(done.stdout.strip().splitlines()[-1])


# one pythonfmu3 FMU per process: pythonfmu3 FMUs import the pythonfmu3 package they
# carry, and the first one imported in a process would serve the second
_PYTHONFMU3_RUN = textwrap.dedent("""
    import json, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave
    path, inputs, outputs, step = sys.argv[1], *map(json.loads, sys.argv[2:5])
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="i")
    fmu.instantiate()
    fmu.enterInitializationMode()
    for name, values in inputs.items():
        fmu.setFloat64([vr[name]], values)
    fmu.exitInitializationMode()
    if step:
        fmu.doStep(0.0, step)
    print(json.dumps({n: list(fmu.getFloat64([vr[n]], nValues=k)) for n, k in outputs.items()}))
""")


def pythonfmu3_outputs(fmu: Path, inputs: dict, outputs: dict, step_s: float = 0.0):
    """Set Float64 array ``inputs`` {name: values} during initialisation, optionally
    step once, and read ``outputs`` {name: length}, in a process of its own. The
    completed process; its stdout is the JSON {name: values}."""
    return subprocess.run([sys.executable, "-c", _PYTHONFMU3_RUN, str(fmu), json.dumps(inputs),
                           json.dumps(outputs), json.dumps(step_s)], capture_output=True, text=True)
