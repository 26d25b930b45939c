"""The shared FMI glue (contract/cfmu/c/) through the demo FMUs: an FMU state is
refused by another model's build, value counts must match, and the glue's own
symbols stay inside each library."""
import subprocess
import zipfile

import fmpy
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave

from proxops.master import demo


def _slave(path, log):
    md = read_model_description(str(path))
    s = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="g")
    s.instantiate(loggingOn=True, logMessage=lambda env, status, cat, msg: log.append(msg.decode()))
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s, {v.name: v.valueReference for v in md.modelVariables}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("glue")
    return {m: demo.build(m, "3.0", out_dir=out, name=f"glue_{m}") for m in ("decay", "gain")}


def test_a_state_of_another_model_is_refused(fmus):
    log = []
    decay, _ = _slave(fmus["decay"], log)
    gain, _ = _slave(fmus["gain"], log)
    blob = decay.serializeFMUState(decay.getFMUState())
    with pytest.raises(Exception):
        gain.deserializeFMUState(blob)
    assert any("not a state of this demo build" in m for m in log)
    state = decay.deserializeFMUState(blob)     # its own model takes it back
    decay.setFMUState(state)
    for s in (decay, gain):
        s.terminate()
        s.freeInstance()


def test_value_count_must_match_the_value_references(fmus):
    log = []
    s, vr = _slave(fmus["decay"], log)
    with pytest.raises(Exception):
        s.getFloat64([vr["y"], vr["u"]], nValues=3)
    assert any("3 values given" in m for m in log)
    with pytest.raises(Exception):
        s.getInt32([vr["y"]])
    assert any("no variables of this type" in m for m in log)
    s.terminate()
    s.freeInstance()


def test_only_fmi_functions_are_exported(fmus):
    with zipfile.ZipFile(fmus["decay"]) as z:
        name = next(n for n in z.namelist() if n.endswith(fmpy.sharedLibraryExtension))
        lib = z.extract(name, fmus["decay"].parent / "unzipped")
    symbols = subprocess.run(["nm", "-D", "--defined-only", lib], capture_output=True, text=True,
                             check=True).stdout.split()[2::3]
    assert symbols and all(s.startswith("fmi3") for s in symbols), [s for s in symbols if not s.startswith("fmi3")]
