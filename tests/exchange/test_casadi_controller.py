"""A controller exported by another tool: CasADi's own FMU export (FMI 3.0 model
exchange, scalar variables, deg, deg/s and kN), mapped onto the control slot,
checked in sc2-leo-ideal and run to the end.

Its law is the pythonfmu3 law's (fmus/foreign_ctl3.py) written in CasADi, so the
two FMUs must give the same commands for the same inputs: the oracle for the
export is the other tool's FMU. Its check in sc2-leo-ideal and its whole run are
docs/conformance.md's worked example, executed by test_docs_example.py.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Model

import foreign
from proxops.contract import load_mapping
from proxops.master.conformance import check_fmu
from proxops.units.common.contract import find_contract

pytest.importorskip("casadi")



@pytest.fixture(scope="module")
def casadi_fmu(tmp_path_factory) -> Path:
    return foreign.build_controller_casadi(tmp_path_factory.mktemp("casadi_ctl"))


def test_casadi_export_is_model_exchange_and_lacks_only_its_unit_definitions(tmp_path, casadi_fmu):
    raw = foreign.build_controller_casadi(tmp_path, as_exported=True)
    md = read_model_description(str(raw), validate=False)
    assert md.coSimulation is None and md.modelExchange is not None   # CasADi exports ME only
    as_exported = check_fmu(raw, dynamic=False)
    assert {f.rule for f in as_exported.findings if f.severity == "error"} == {"MD-UNIT-UNDEFINED"}
    assert any("'deg'" in f.message for f in as_exported.findings if f.rule == "MD-UNIT-UNDEFINED")
    repaired = check_fmu(casadi_fmu, dynamic=False)
    assert repaired.passed, repaired.format_table()
    assert not [f for f in repaired.findings if f.rule == "MD-UNIT-UNDEFINED"]


def _casadi_outputs(path: Path, inputs: dict, outputs: dict, time_s: float = 0.0) -> dict:
    """Scalar variables name[1]..name[n]; the outputs after initialisation at ``time_s``."""
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU3Model(guid=md.guid, unzipDirectory=extract(str(path)),
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName="c")
    fmu.instantiate()
    fmu.enterInitializationMode(startTime=time_s)
    for name, values in inputs.items():
        fmu.setFloat64([vr[f"{name}[{k + 1}]"] for k in range(len(values))], values)
    fmu.exitInitializationMode()
    out = {n: list(fmu.getFloat64([vr[f"{n}[{k + 1}]"] for k in range(size)])) for n, size in outputs.items()}
    fmu.terminate()
    fmu.freeInstance()
    return out


def test_casadi_law_commands_what_the_pythonfmu3_law_commands(casadi_fmu, tmp_path):
    ctl3 = foreign.build_controller_fmi3(tmp_path / "ctl3")
    to_ctl3, to_casadi = load_mapping(foreign.CTL_MAP), load_mapping(foreign.CASADI_MAP)
    assert set(to_ctl3) == set(to_casadi)
    ports = {p.name: p for p in find_contract("control").ports if p.name in to_ctl3}
    rng = np.random.default_rng(7)
    mismatches = []
    for trial in range(8):
        # both phases: the laws switch to the stack's model at T_HOLD_S = 20.5 s
        # (the pythonfmu3 law's commands after one step from 0 to time_s)
        time_s = 0.0 if trial < 4 else 21.0
        contract_inputs = {}
        for name, port in ports.items():
            if port.causality != "input":
                continue
            v = rng.normal(size=port.size) * (0.5 if trial % 2 else 20.0)  # large: the 10 N m clip
            contract_inputs[name] = (v / np.linalg.norm(v) if port.size == 4 else v).tolist()
        outputs = {n: p.size for n, p in ports.items() if p.causality == "output"}
        done = foreign.pythonfmu3_outputs(ctl3, {to_ctl3[n]: v for n, v in contract_inputs.items()},
                                          {to_ctl3[n]: k for n, k in outputs.items()}, step_s=time_s)
        assert done.returncode == 0, done.stderr
        by_ctl3 = json.loads(done.stdout)
        by_casadi = _casadi_outputs(casadi_fmu, {to_casadi[n]: v for n, v in contract_inputs.items()},
                                    {to_casadi[n]: k for n, k in outputs.items()}, time_s=time_s)
        for name in outputs:
            a, b = np.array(by_ctl3[to_ctl3[name]]), np.array(by_casadi[to_casadi[name]])
            if not np.allclose(a, b, rtol=1e-12, atol=1e-12):
                mismatches.append((trial, name, a, b))
        joint = np.array(by_casadi[to_casadi["tau_q_cmd"]])
        assert np.any(joint != 0.0)
    assert not mismatches, mismatches
