"""The joint_motors FMU: validates, fits its slot, lags, overshoots, saturates."""
import numpy as np
import pytest

from proxops.units.build import build_unit
from proxops.units.common.tests.fmu_helpers import Driven
from proxops.units.common.tests.scenario_data import instance_values
from proxops.units.common.tests.twin_checks import check_fmu_fits_slot
from proxops.units.joint_motors.slave import SYSTEM_PARAMETERS
from proxops.units.joint_motors.tests.maxon import EC45_FLAT


@pytest.fixture(scope="module")
def fmu():
    return build_unit("joint_motors")


@pytest.fixture
def unit(fmu):
    """The FMU with SC2's motor (the scenario's [system.drives] on its motors
    instance); no position loop."""
    d = Driven(fmu)
    given = instance_values("sc2", "motors")
    for name in SYSTEM_PARAMETERS:
        d.set(name, given[name])
    yield d
    d.close()


def test_validates_and_fits_the_joint_motors_slot(fmu):
    check_fmu_fits_slot(fmu, "joint_motors")


def test_step_response_through_the_fmu(unit):
    cmd = [5.0, -5.0, 10.0, -10.0, 30.0, -30.0, 1.0]
    unit.initialise(tau_q_cmd=cmd)
    assert unit.get("tau_q", 7) == [0.0] * 7  # nothing delivered before the first step
    dt = 5e-4
    tau = []
    for k in range(100):
        unit.step(k * dt, dt)
        tau.append(unit.get("tau_q", 7))
    tau = np.array(tau)
    assert np.abs(tau).max() <= 10.0
    assert tau[0, 0] < 0.5 * 5.0                      # lag
    assert tau[:, 0].max() > 1.05 * 5.0               # overshoot
    np.testing.assert_allclose(tau[-1], np.clip(cmd, -10, 10), rtol=0.02)


def test_at_10ms_steps_the_first_step_shows_the_lag(unit):
    unit.initialise(tau_q_cmd=[4.0] * 7)
    unit.step(0.0, 0.01)
    first = unit.get("tau_q", 7)[0]
    unit.step(0.01, 0.01)
    assert first < 0.9 * 4.0 and unit.get("tau_q", 7)[0] == pytest.approx(4.0, rel=0.01)


WINDING_AND_LOOP = ("resistance_ohm", "inductance_H", "torque_constant_Nm_A", "back_emf_V_s_rad", "kp_V_A", "ki_V_As")


def test_start_values_describe_no_motor(fmu):
    """The winding and its current-loop gains start at a neutral motor's (1 ohm,
    1 mH, 1 N m/A, no back-EMF; gains 0.1 V/A, 100 V/(A s)), no scenario's: a
    run that forgot one would not pass for SC1 or SC2."""
    d = Driven(fmu)
    try:
        start = {name: d.get(name)[0] for name in WINDING_AND_LOOP}
    finally:
        d.close()
    assert start == dict(resistance_ohm=1.0, inductance_H=1e-3, torque_constant_Nm_A=1.0, back_emf_V_s_rad=0.0,
                         kp_V_A=0.1, ki_V_As=100.0)
    for sc in ("sc1", "sc2"):
        given = instance_values(sc, "motors")
        assert all(given[name] != start[name] for name in WINDING_AND_LOOP), (sc, given)


@pytest.mark.parametrize("sc", ["sc1", "sc2"])
def test_scenarios_drive_the_datasheet_motor(sc):
    """Both scenarios' motors are the maxon EC 45 flat 70 W, 36 V winding of the
    README with the gains tuned on it (tests/maxon.py, from the catalogue)."""
    given = instance_values(sc, "motors")
    for name in WINDING_AND_LOOP:
        assert given[name] == pytest.approx(EC45_FLAT[name], rel=1e-12), name
