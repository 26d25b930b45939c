"""The reaction_wheels FMU: validates, fits its slot, saturates, integrates momentum."""
import numpy as np

from proxops.units.common.tests.fmu_helpers import Driven, driven_instance, fmu_fixtures
from proxops.units.common.tests.scenario_data import instance_values
from proxops.units.common.tests.twin_checks import check_fmu_fits_slot
from proxops.units.reaction_wheels.slave import SYSTEM_PARAMETERS


fmu, unit = fmu_fixtures("reaction_wheels", "sc1", "wheels")   # SC1's wheels: 0.5 N m, 50 N m s


def test_validates_and_fits_the_reaction_wheels_slot(fmu):
    check_fmu_fits_slot(fmu, "reaction_wheels")


def test_torque_saturates_and_momentum_integrates(unit):
    unit.set("coulomb_friction_Nm", 0.0)  # so the delivered torque keeps the direction exactly
    unit.initialise()
    h0 = np.array(unit.get("h_rw_C", 3))
    impulse = np.zeros(3)
    tau_cmd = np.array([3.0, -1.0, 0.5])  # beyond the assembly's authority
    unit.set("tau_rw_cmd_C", tau_cmd.tolist())
    for k in range(100):
        unit.step(k * 0.01, 0.01)
        impulse += np.array(unit.get("tau_rw_C", 3)) * 0.01
    tau = np.array(unit.get("tau_rw_C", 3))
    assert unit.get("saturated") == [True]
    assert np.linalg.norm(np.cross(tau, tau_cmd)) < 1e-3 * np.linalg.norm(tau) * np.linalg.norm(tau_cmd)
    assert np.linalg.norm(tau) < np.linalg.norm(tau_cmd)
    np.testing.assert_allclose(np.array(unit.get("h_rw_C", 3)) - h0, -impulse, atol=1e-9)
    speeds = np.array(unit.get("wheel_speed", 4))
    assert np.abs(speeds).max() > 0.0


def test_initial_wheel_speeds_give_the_initial_momentum(fmu):
    J = instance_values("sc2", "wheels")["wheel_inertia_kgm2"]
    for speeds, expect_zero in (([100.0, -100.0, 100.0, -100.0], True), ([100.0, 0.0, 0.0, 0.0], False)):
        d = driven_instance(fmu, "sc2", "wheels")
        try:
            d.set("wheel_speed0", speeds)
            d.initialise()
            h = np.array(d.get("h_rw_C", 3))
            assert d.get("wheel_speed", 4) == speeds
        finally:
            d.close()
        if expect_zero:  # alternating speeds are the null space of the pyramid
            np.testing.assert_allclose(h, 0.0, atol=1e-12)
        else:            # one wheel: J Omega along its axis (45 deg azimuth, 35.26 deg elevation)
            np.testing.assert_allclose(h, J * 100.0 * np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0), rtol=1e-9)


def test_start_values_describe_no_spacecraft(fmu):
    """The spacecraft's parameters start at neutral values (a 1 N m, 1 N m s wheel of
    1 kg m2), no scenario's: a run that forgot one would not pass for SC1 or SC2."""
    d = Driven(fmu)
    try:
        start = {name: d.get(name)[0] for name in SYSTEM_PARAMETERS}
    finally:
        d.close()
    assert start == {name: 1.0 for name in SYSTEM_PARAMETERS}
    for sc in ("sc1", "sc2"):
        given = {name: instance_values(sc, "wheels")[name] for name in SYSTEM_PARAMETERS}
        assert all(given[name] != start[name] for name in SYSTEM_PARAMETERS), (sc, given)
