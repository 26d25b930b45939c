"""A Python unit whose step fails ends the run as a failure naming the unit's
message, not as a clean end: pythonfmu 0.7 answers fmi2Terminated = true after
any Discard, which the master must not take for the FMU ending the simulation
(an FMU that does end it, Discard without an Error, is tests/standards/test_terminate.py)."""
import pytest

from proxops.master.runner import run_scenario
from proxops.units import build
from proxops.units.common.tests.test_unit_framework import faulty_manifest


@pytest.fixture(scope="module")
def faulty(tmp_path_factory):
    return build.build_manifest(faulty_manifest(), tmp_path_factory.mktemp("faulty"))[0][0]


def test_pythonfmu_says_terminated_after_a_failed_step(faulty):
    """The premise, checked on the library itself (FMPy calls into the FMU)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(str(faulty))
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(faulty)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="f")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s.setReal([vr["fail_at_s"]], [0.0])
    s.enterInitializationMode()
    s.exitInitializationMode()
    with pytest.raises(Exception):
        s.doStep(0.0, 0.01)
    assert s.getBooleanStatus(3) is True   # fmi2Terminated
    s.freeInstance()


def test_a_failed_python_unit_step_fails_the_run(tmp_path, scenario_file, faulty):
    path = scenario_file({"f": {"fmu": str(faulty), "step": 0.01,
                                "parameters": {"fail_at_s": 0.05}}}, stop_time=0.2)
    _, result = run_scenario(path, out_dir=tmp_path / "o")
    assert not result.completed
    assert "deliberate failure for the test" in str(result.error)
    assert "instance 'f'" in str(result.error) and "t = 0.05 s" in str(result.error)
    assert not any("asked to terminate" in w for w in result.warnings)
