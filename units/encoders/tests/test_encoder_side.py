"""Encoders on either side of the gear, against the plant's own outputs: the C
plant with harmonic drives (drive_model 1) winds its gears up under a joint torque
step, so the link angle q and the motor angle q_motor (joint side) differ by
tau_gear / k. A joint-side encoder reads q, a motor-side one N q_motor on the motor
shaft with its counts per motor revolution."""
import numpy as np
import pytest

from proxops.units.build import build_unit
from proxops.units.common.tests.fmu_helpers import Driven

from proxops.units.encoders.model import EncoderParams, JointEncoders
from proxops.units.plant.cmodel import load_library
from proxops.units.plant.tests.scenario_plant import plant_parameters, scenario_plant

N_GEAR = 100.0
COUNTS = 2 ** 16                 # coarse on purpose: the gear wind-up spans joint-side counts
QUIET = dict(noise_sigma_rad=0.0, bias_sigma_rad=0.0)


@pytest.fixture(scope="module")
def wound_up_plant():
    """(q, q_motor, tau_gear) of the SC2 plant 0.2 s after 5 N m on every rotor,
    free space, no friction: the gears carry torque, so q_motor != q."""
    plant = scenario_plant(load_library(), gravity=False, gravity_gradient=False, slosh_enabled=False,
                           flex_enabled=False, w_TO_T0=[0.0, 0.0, 0.0], drive_model=1,
                           tau_coulomb=[0.0] * 7, tau_breakaway=[0.0] * 7, b_visc=[0.0] * 7)
    plant.initialize()
    plant.set("tau_q", np.full(7, 5.0))
    for _ in range(20):
        plant.step(0.01)
    return plant.get("q"), plant.get("q_motor"), plant.get("tau_gear")


def _reading(motor_side: bool, angle):
    enc = JointEncoders(EncoderParams(counts_per_rev=COUNTS, motor_side=motor_side, gear_ratio=N_GEAR, **QUIET))
    return enc.initial(angle)["q_meas"]


def test_the_plant_winds_its_gears_up(wound_up_plant):
    q, q_motor, tau_gear = wound_up_plant
    # wind-up ~ the torque through the catalogue's piecewise-linear gear spring (K1 to
    # T1, K2 to T2, K3 above, the scenario's drive data; tau_gear also holds the
    # damper's share c (theta' - q'): a few 1e-6 rad here), many joint-side counts
    p = plant_parameters()
    k1, t1, k2, t2, k3 = (np.asarray(p[n], float) for n in ("k_gear", "T1_gear", "k_gear2", "T2_gear", "k_gear3"))
    tau = np.abs(tau_gear)
    wind_up = np.where(tau <= t1, tau / k1,
                       np.where(tau <= t2, t1 / k1 + (tau - t1) / k2, t1 / k1 + (t2 - t1) / k2 + (tau - t2) / k3))
    np.testing.assert_allclose(q_motor - q, np.sign(tau_gear) * wind_up, rtol=0.05, atol=3e-6)
    assert np.max(np.abs(q_motor - q)) > 2.0 * np.pi / COUNTS


def test_joint_side_reads_the_link_angle(wound_up_plant):
    q, q_motor, _ = wound_up_plant
    count = 2.0 * np.pi / COUNTS
    meas = _reading(False, q)
    np.testing.assert_allclose(meas, count * np.round(q / count), rtol=0, atol=1e-15)
    assert np.all(np.abs(meas - q) <= 0.5 * count + 1e-15)


def test_motor_side_reads_the_motor_shaft_with_its_resolution(wound_up_plant):
    q, q_motor, _ = wound_up_plant
    count_motor = 2.0 * np.pi / COUNTS                 # one count of the motor shaft
    meas = _reading(True, q_motor)
    np.testing.assert_allclose(meas, count_motor * np.round(N_GEAR * q_motor / count_motor) / N_GEAR,
                               rtol=0, atol=1e-15)
    # N times finer at the joint, but it sees the motor's side of the gear, not the link
    assert np.all(np.abs(meas - q_motor) <= 0.5 * count_motor / N_GEAR + 1e-15)
    wound = np.abs(q_motor - q) > count_motor / N_GEAR
    assert np.all(np.abs(meas - q)[wound] > 0.5 * count_motor / N_GEAR)


def test_the_fmu_reads_the_side_its_parameter_names():
    """Through the FMU: joint side follows q, motor side follows q_motor."""
    fmu = build_unit("encoders")
    q, q_motor = np.full(7, 0.3), np.full(7, 0.3 + 1e-3)
    out = {}
    for motor_side in (False, True):
        d = Driven(fmu)
        try:
            for name, value in (("counts_per_rev", 2 ** 20), ("bias_sigma_rad", 0.0), ("noise_sigma_rad", 0.0),
                                ("motor_side", motor_side), ("gear_ratio", N_GEAR)):
                d.set(name, value)
            d.initialise(q=q.tolist(), q_motor=q_motor.tolist())
            d.step(0.0, 0.01)
            out[motor_side] = np.array(d.get("q_meas", 7))
        finally:
            d.close()
    count = 2.0 * np.pi / 2 ** 20
    assert np.all(np.abs(out[False] - q) <= 0.5 * count)
    assert np.all(np.abs(out[True] - q_motor) <= 0.5 * count / N_GEAR)
