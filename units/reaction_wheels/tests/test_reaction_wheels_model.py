"""Reaction-wheel assembly model: distribution, limits, lag, friction, momentum."""
import dataclasses

import numpy as np
import pytest

from proxops.units.common.tests.scenario_data import wheel_params
from proxops.units.reaction_wheels.model import ReactionWheelAssembly, WheelParams, pyramid_axes

SC2 = wheel_params("sc2")   # scenarios/sc2_leo.toml: 0.05 N m, 4 N m s, 0.00637 kg m2 per wheel


def sc2(**overrides) -> WheelParams:
    """SC2's wheels, ``overrides`` by model field name."""
    return dataclasses.replace(SC2, **overrides)


def frictionless(**overrides) -> WheelParams:
    return sc2(coulomb_friction_Nm=0.0, viscous_friction_Nms=0.0, **overrides)


def run(unit, tau_cmd, duration_s, dt_s=0.01, t0_s=0.0):
    n = round(duration_s / dt_s)
    return [unit.step(t0_s + k * dt_s, dt_s, tau_cmd) for k in range(n)]


def test_pyramid_axes_are_unit_and_span_3d():
    A = pyramid_axes(np.deg2rad(35.26))
    assert np.allclose(np.linalg.norm(A, axis=0), 1.0)
    assert np.linalg.matrix_rank(A) == 3


def test_feasible_torque_is_delivered_after_the_motor_lag():
    unit = ReactionWheelAssembly(frictionless())
    tau_cmd = np.array([0.02, -0.01, 0.03])
    out = run(unit, tau_cmd, 0.5)
    # first step: the lag (20 ms time constant) delivers well under the command
    assert np.linalg.norm(out[0]["tau_rw_C"]) < 0.4 * np.linalg.norm(tau_cmd)
    np.testing.assert_allclose(out[-1]["tau_rw_C"], tau_cmd, rtol=1e-6)
    assert not out[-1]["saturated"]


def test_distribution_is_minimum_norm():
    unit = ReactionWheelAssembly(frictionless())
    tau_w, _ = unit.wheel_torque_commands([0.01, 0.02, -0.005])
    # any other exact solution differs by the null space of A, and is longer
    null = np.linalg.svd(unit.A)[2][-1]
    assert abs(np.dot(tau_w, null)) < 1e-12
    np.testing.assert_allclose(-unit.A @ tau_w, [0.01, 0.02, -0.005], atol=1e-12)


def test_torque_saturates_at_the_wheel_limit_keeping_direction():
    params = frictionless()
    unit = ReactionWheelAssembly(params)
    tau_cmd = np.array([1.0, 0.3, -0.2])  # far beyond 4 x 0.05 N m
    out = run(unit, tau_cmd, 0.5)
    assert all(o["saturated"] for o in out)
    tau = out[-1]["tau_rw_C"]
    assert np.linalg.norm(np.cross(tau, tau_cmd)) < 1e-9 * np.linalg.norm(tau_cmd)  # same direction
    # the wheel that limits sees exactly its torque limit: J dOmega/dt
    speeds = np.array([o["wheel_speed"] for o in out])
    wheel_torque = params.inertia_kgm2 * np.diff(speeds, axis=0) / 0.01
    assert np.abs(wheel_torque).max() <= params.torque_max_Nm * (1 + 1e-9)
    assert np.abs(wheel_torque[-1]).max() == pytest.approx(params.torque_max_Nm, rel=1e-6)


def test_momentum_integrates_the_reaction_torque():
    unit = ReactionWheelAssembly(sc2(wheel_speed0_rad_s=(10.0, -20.0, 5.0, 0.0)))
    h0 = unit.idle_outputs()["h_rw_C"]
    rng = np.random.default_rng(3)
    impulse = np.zeros(3)
    for k in range(300):
        tau_cmd = rng.uniform(-0.04, 0.04, 3)
        out = unit.step(k * 0.01, 0.01, tau_cmd)
        impulse += out["tau_rw_C"] * 0.01
    # torque on the bus is minus the rate of change of wheel momentum
    np.testing.assert_allclose(out["h_rw_C"] - h0, -impulse, atol=1e-12)


def test_friction_opposes_spin_and_decelerates_free_wheels():
    params = sc2(wheel_speed0_rad_s=(100.0, -100.0, 50.0, 0.0))
    unit = ReactionWheelAssembly(params)
    out = run(unit, np.zeros(3), 2.0)
    speeds = out[-1]["wheel_speed"]
    assert 0 < speeds[0] < 100.0 and -100.0 < speeds[1] < 0 and 0 < speeds[2] < 50.0
    assert speeds[3] == pytest.approx(0.0, abs=1e-12)
    # Coulomb + viscous over 2 s
    expected_drop = (params.coulomb_friction_Nm + params.viscous_friction_Nms * 100.0) * 2.0 / params.inertia_kgm2
    assert 100.0 - speeds[0] == pytest.approx(expected_drop, rel=0.02)


def test_speed_limit_stops_further_spin_up_and_flags():
    params = frictionless()
    vmax = params.momentum_max_Nms / params.inertia_kgm2
    unit = ReactionWheelAssembly(frictionless(wheel_speed0_rad_s=(vmax - 0.5, 0.0, 0.0, 0.0)))
    axis0 = unit.A[:, 0]
    out = run(unit, -0.05 * axis0, 1.0)  # torque on bus along -a0 spins wheel 0 up
    speeds = np.array([o["wheel_speed"][0] for o in out])
    assert speeds.max() <= vmax + 0.01
    assert out[-1]["saturated"]


def test_outputs_do_not_depend_on_the_communication_step():
    a = ReactionWheelAssembly(sc2(wheel_speed0_rad_s=(30.0, 0.0, -30.0, 5.0)))
    b = ReactionWheelAssembly(sc2(wheel_speed0_rad_s=(30.0, 0.0, -30.0, 5.0)))
    run(a, [0.01, 0.02, -0.03], 1.0, dt_s=0.01)
    out_b = run(b, [0.01, 0.02, -0.03], 1.0, dt_s=0.002)
    np.testing.assert_allclose(a.speed_rad_s, out_b[-1]["wheel_speed"], rtol=1e-12, atol=1e-12)


def test_bad_parameters_and_inputs_are_named():
    with pytest.raises(ValueError, match="torque_max_Nm"):
        ReactionWheelAssembly(sc2(torque_max_Nm=0.0))
    with pytest.raises(ValueError, match="tau_rw_cmd_C"):
        ReactionWheelAssembly(sc2()).step(0.0, 0.01, [np.inf, 0.0, 0.0])


def test_bus_torque_is_the_motor_limit_plus_the_bearing_friction():
    """A command at the wheel limit on y_C with the wheels spinning (speeds as in
    SC2 at its largest wheel torque, README): each motor stays within its limit,
    and the bus gets the command plus the bearings' friction reaction, so
    |tau_rw_C| on y_C exceeds torque_max_Nm by that friction."""
    params = sc2(wheel_speed0_rad_s=(-11.0, -9.0, 14.0, 13.0))
    unit = ReactionWheelAssembly(params)
    tau_cmd = np.array([0.0, -params.torque_max_Nm, 0.0])
    out = run(unit, tau_cmd, 0.3)   # 15 motor time constants: the lag has settled
    assert np.abs(unit.motor_torque_Nm).max() <= params.torque_max_Nm
    # independent oracle: friction on each wheel at mid-step speed, reacted on the bus
    w_mid = 0.5 * (np.array(out[-2]["wheel_speed"]) + np.array(out[-1]["wheel_speed"]))
    friction_on_wheels = -(params.coulomb_friction_Nm * np.sign(w_mid)
                           + params.viscous_friction_Nms * w_mid)
    expected = tau_cmd - unit.A @ friction_on_wheels
    np.testing.assert_allclose(out[-1]["tau_rw_C"], expected, atol=1e-7)
    assert abs(out[-1]["tau_rw_C"][1]) > params.torque_max_Nm + 1e-3   # 1.2 mN m over
    bound = 4 * np.sin(params.elevation_rad) * (params.coulomb_friction_Nm
                                                + params.viscous_friction_Nms * np.abs(w_mid).max())
    assert abs(out[-1]["tau_rw_C"][1]) - params.torque_max_Nm <= bound
