"""The shared FMI glue's corners of the standard, driven call by call through
FMPy (an importer independent of the master) on the small C models that use
them: the ball's event indicator and two-pass event iteration (FMI 2.0 and 3.0),
the arrays' configuration mode with UInt64, String and Binary access, the
clocks' Scheduled Execution (clock activation). FMPy's own validation passes
on every small FMU."""
from ctypes import c_double

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model, FMU3ScheduledExecution, FMU3Slave
from fmpy.validation import validate_fmu


def _open(cls, path, log=None):
    md = read_model_description(str(path))
    interface = md.modelExchange or md.coSimulation or md.scheduledExecution
    fmu = cls(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=interface.modelIdentifier,
              instanceName="corner")
    if log is None:
        fmu.instantiate()
    else:
        fmu.instantiate(loggingOn=True, logMessage=lambda env, status, cat, msg: log.append(msg.decode()))
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


@pytest.mark.parametrize("kind", ["bouncing_ball", "arrays", "clocks", "stair", "probe"])
def test_fmpy_validates_the_small_fmus(std_fmus, kind):
    versions = [False, True] if kind == "bouncing_ball" else [None]
    for fmi3 in versions:
        fmu = std_fmus(kind, fmi3=fmi3) if fmi3 is not None else std_fmus(kind)
        assert validate_fmu(str(fmu)) == [], fmu.name


@pytest.mark.parametrize("fmi3", [False, True], ids=["fmi2", "fmi3"])
def test_ball_event_iteration_and_indicator(std_fmus, fmi3):
    """A kick due at t = 0: the first pass of the event iteration only asks for
    another, the second applies it (v = dv_kick) and says the states changed.
    Then the ball is put below the floor moving down: the indicator (h) is
    negative and the next pass bounces it (v := -e v)."""
    ball, vr = _open(FMU3Model if fmi3 else FMU2Model, std_fmus("bouncing_ball", fmi3=fmi3))
    set_real = ball.setFloat64 if fmi3 else ball.setReal
    get_real = ball.getFloat64 if fmi3 else ball.getReal
    get_int = ball.getInt32 if fmi3 else ball.getInteger
    update = ball.updateDiscreteStates if fmi3 else ball.newDiscreteStates
    if not fmi3:
        ball.setupExperiment(startTime=0.0)
    set_real([vr["t_kick"], vr["dv_kick"]], [0.0, 3.0])
    ball.enterInitializationMode()
    ball.exitInitializationMode()
    needed, terminate, _, changed, next_defined, _ = update()
    assert (needed, changed, terminate) == (True, False, False)
    assert get_int([vr["kicks"]]) == [0]
    needed, _, _, changed, next_defined, _ = update()
    assert (needed, changed, next_defined) == (False, True, False)   # kicked: no time event left
    assert get_int([vr["kicks"]]) == [1] and get_real([vr["v"]]) == [3.0]

    ball.enterContinuousTimeMode()
    ball.setContinuousStates((c_double * 2)(-0.01, -2.0), 2)
    z = (c_double * 1)()
    ball.getEventIndicators(z, 1)
    assert z[0] == -0.01
    ball.enterEventMode()
    needed, _, _, changed, _, _ = update()
    assert not needed and changed
    assert get_int([vr["bounces"]]) == [1]
    assert get_real([vr["v"]]) == [pytest.approx(0.7 * 2.0)]
    with pytest.raises(Exception):
        ball.getEventIndicators((c_double * 2)(), 2)   # the ball has one
    ball.terminate()
    ball.freeInstance()


def test_arrays_configuration_mode_uint64_string_binary(std_fmus):
    log = []
    arr, vr = _open(FMU3Slave, std_fmus("arrays"), log)
    with pytest.raises(Exception):
        arr.setUInt64([vr["n"]], [5])          # a structural parameter: configuration mode only
    assert any("set it in configuration mode" in m for m in log), log
    arr.enterConfigurationMode()
    with pytest.raises(Exception):
        arr.setUInt64([vr["n"]], [17])
    assert any("n must be 1..16" in m for m in log), log
    arr.setUInt64([vr["n"]], [5])
    arr.exitConfigurationMode()
    arr.enterInitializationMode()
    arr.setFloat64([vr["u"]], [1.0, 2.0, 3.0, 4.0, 10.0])
    arr.exitInitializationMode()
    arr.doStep(0.0, 0.1)
    assert arr.getUInt64([vr["n"]]) == [5]
    assert arr.getFloat64([vr["y"]], nValues=5) == [1.0, 2.0, 3.0, 4.0, 10.0]
    assert arr.getFloat64([vr["sum_u"], vr["time"]]) == [20.0, 0.1]
    assert arr.getString([vr["label"]]) == ["n=5"]
    assert arr.getBinary([vr["blob"]]) == [bytes(range(5))]
    with pytest.raises(Exception):
        arr.getFloat64([vr["y"]], nValues=3)   # y has n = 5 elements now
    arr.terminate()
    arr.freeInstance()


def test_clock_activation_runs_the_partition(std_fmus):
    """Scheduled Execution (FMI 3.0 §5): each activation of the input clock
    `tick` runs its partition once; another value reference is refused."""
    log = []
    clocks, vr = _open(FMU3ScheduledExecution, std_fmus("clocks"), log)
    clocks.enterInitializationMode()
    clocks.exitInitializationMode()
    for k in range(1, 6):
        clocks.activateModelPartition(vr["tick"], 0.1 * k)
    assert clocks.getInt32([vr["count"]]) == [5]
    assert clocks.getFloat64([vr["time"]]) == [pytest.approx(0.5)]
    with pytest.raises(Exception):
        clocks.activateModelPartition(vr["count"], 0.6)
    assert any("is not an input clock" in m for m in log), log
    clocks.terminate()
    clocks.freeInstance()
