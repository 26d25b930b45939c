"""Thruster assembly model: allocation, PWPF modulation, valves, propellant."""
import dataclasses

import numpy as np
import pytest

from proxops.units.common.tests.scenario_data import thruster_params
from proxops.units.thrusters.model import (
    G0_M_S2, PWPFModulator, PWPFParams, ThrusterAssembly, ThrusterParams, ValveBank,
    WrenchAllocator, corner_xyz_layout, wrench_matrix)


SC2 = thruster_params("sc2")   # scenarios/sc2_leo.toml: 1 N, 220 s, the 1.3 x 1.3 x 1.7 m bus


def ideal_params(**overrides) -> ThrusterParams:
    """SC2's thrusters with the manufacturing errors switched off (``overrides``
    by model field name)."""
    return dataclasses.replace(SC2, thrust_error_sigma=0.0, misalignment_sigma_rad=0.0, **overrides)


def test_layout_has_three_thrusters_per_corner_pointing_inward():
    pos, dirs = corner_xyz_layout((1.3, 1.3, 1.7))
    assert pos.shape == dirs.shape == (24, 3)
    corners = {tuple(p) for p in pos}
    assert len(corners) == 8
    assert np.allclose(np.abs(pos), [0.65, 0.65, 0.85])
    # each force points from the corner towards the inside of the box
    assert np.all(np.einsum("ij,ij->i", pos, dirs) < 0)
    assert np.allclose(np.linalg.norm(dirs, axis=1), 1.0)


def test_wrench_matrix_has_full_rank_for_any_com_inside_the_bus():
    pos, dirs = corner_xyz_layout((1.3, 1.3, 1.7))
    for r_com in ([0, 0, 0], [0.1, -0.2, 0.3]):
        assert np.linalg.matrix_rank(wrench_matrix(pos, dirs, r_com)) == 6


@pytest.fixture(scope="module")
def allocator():
    pos, dirs = corner_xyz_layout((1.3, 1.3, 1.7))
    return WrenchAllocator(wrench_matrix(pos, dirs, [0.02, -0.01, 0.05]), 1.0)


def test_allocation_reproduces_feasible_wrenches_with_non_negative_thrust(allocator):
    rng = np.random.default_rng(42)
    for _ in range(20):
        u_true = rng.uniform(0.0, 0.4, 24)
        w = allocator.B @ u_true
        u, alpha = allocator.allocate(w)
        assert alpha == 1.0
        assert np.all(u >= 0.0) and np.all(u <= 1.0)
        np.testing.assert_allclose(allocator.B @ u, w, atol=1e-8)
        assert u.sum() <= u_true.sum() + 1e-8  # fuel-minimal: never worse than the generator


def test_allocation_of_pure_force_uses_only_thrusters_along_it(allocator):
    u, alpha = allocator.allocate([0.8, 0, 0, 0, 0, 0])
    _, dirs = corner_xyz_layout((1.3, 1.3, 1.7))
    assert alpha == 1.0
    assert np.all(u[dirs[:, 0] <= 0.5] < 1e-9)
    assert u.sum() == pytest.approx(0.8, abs=1e-8)  # the cheapest possible


def test_saturated_allocation_keeps_the_direction_and_flags(allocator):
    w = np.array([10.0, 0.0, -3.0, 0.5, 0.0, 0.2])  # 10 N: beyond 4 x 1 N along x
    u, alpha = allocator.allocate(w)
    assert 0.0 < alpha < 1.0
    assert np.all(u >= 0.0) and np.all(u <= 1.0 + 1e-12)
    np.testing.assert_allclose(allocator.B @ u, alpha * w, atol=1e-7)
    assert alpha * 10.0 <= 4.0 + 1e-9


@pytest.mark.parametrize("w", [[0.0, 0.0, 0.0, 1e9, 0.0, 0.0], [1e12] * 6, [1e6, -1e6, 3e5, 1e4, 0.0, 2e3]])
def test_absurdly_large_commands_still_get_the_best_wrench_along_them(allocator, w):
    # posed on w itself, alpha ~ 1e-9 hides in the solver's tolerance: no thrust at all
    w = np.array(w)
    u, alpha = allocator.allocate(w)
    delivered = allocator.B @ u
    assert np.max(u) == pytest.approx(1.0)           # some thruster at full thrust
    np.testing.assert_allclose(delivered, alpha * w, atol=1e-7 * np.linalg.norm(delivered))
    assert np.dot(delivered, w) > 0.0


def test_allocation_rejects_non_finite_command(allocator):
    with pytest.raises(ValueError, match="not finite"):
        allocator.allocate([np.nan, 0, 0, 0, 0, 0])


def run_modulator(r: float, duration_s: float, params=PWPFParams(), tick_s=1e-3):
    """Valve states of one thruster at every tick for a constant demand r."""
    mod, valves = PWPFModulator(params, 1, tick_s), ValveBank(1, 10, 10)
    return np.array([valves.tick(mod.tick(np.array([r])))[0] for _ in range(round(duration_s / tick_s))])


def pulse_widths(states: np.ndarray) -> np.ndarray:
    """Widths (ticks) of the completed pulses (one still open at the end is left out)."""
    edges = np.diff(np.concatenate(([0], states.astype(int))))
    rises, falls = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return falls - rises[:falls.size]


@pytest.mark.parametrize("demand", [0.1, 0.3, 0.6, 0.9])
def test_pwpf_duty_cycle_tracks_constant_demand(demand):
    # tolerance stated in README: |duty - demand| <= 0.03 over a 10 s window after 2 s
    states = run_modulator(demand, 12.0)[2000:]
    assert abs(states.mean() - demand) <= 0.03


@pytest.mark.parametrize("demand", [0.05, 0.2, 0.5, 0.8])
def test_pwpf_respects_minimum_on_time(demand):
    widths = pulse_widths(run_modulator(demand, 6.0))
    assert widths.size > 0
    assert widths.min() >= 20  # ticks of 1 ms = 20 ms


def test_pwpf_dead_zone_below_the_threshold():
    # Km * r < U_on: the filter never reaches the on level
    assert not run_modulator(0.02, 5.0).any()


def test_valve_delays_shift_the_pulse():
    valves = ValveBank(1, 10, 15)
    command = np.zeros(100, dtype=bool)
    command[20:50] = True
    states = np.array([valves.tick(np.array([c]))[0] for c in command])
    on = np.flatnonzero(states)
    assert on[0] == 30 and on[-1] == 64  # opens 10 ticks late, closes 15 ticks late


def test_a_valve_closing_faster_than_it_opens_swallows_short_pulses():
    valves = ValveBank(1, 15, 10)
    command = np.zeros(100, dtype=bool)
    command[20:50] = True   # 30 ticks: delivered, 15 late, 5 ticks shorter
    command[70:74] = True   # 4 ticks, shorter than the delay difference: swallowed
    states = np.array([valves.tick(np.array([c]))[0] for c in command])
    on = np.flatnonzero(states)
    assert on[0] == 35 and on[-1] == 59 and on.size == 25


def run_assembly(params, F_cmd, tau_cmd, duration_s, dt_s=0.01):
    unit = ThrusterAssembly(params)
    n = round(duration_s / dt_s)
    out = [unit.step(k * dt_s, dt_s, F_cmd, tau_cmd) for k in range(n)]
    return unit, out


def test_delivered_impulse_tracks_a_constant_force_command():
    F_cmd = np.array([0.0, 0.6, -0.3])
    unit, out = run_assembly(ideal_params(), F_cmd, np.zeros(3), 12.0)
    F = np.array([o["F_C"] for o in out[200:]])
    tau = np.array([o["tau_C"] for o in out[200:]])
    # window mean within 3 % of the thrust of one thruster per axis
    np.testing.assert_allclose(F.mean(axis=0), F_cmd, atol=0.03)
    np.testing.assert_allclose(tau.mean(axis=0), 0.0, atol=0.03)
    # instantaneous force is a pulse train, never a continuous level
    assert np.ptp(F[:, 1]) > 0.5


def test_torque_command_is_delivered_about_the_nominal_com():
    params = ideal_params(r_com_C=(0.05, -0.02, 0.1))
    # large enough that every allocated level is above the PWPF's low-demand region
    tau_cmd = np.array([0.8, -0.5, 0.6])
    _, out = run_assembly(params, np.zeros(3), tau_cmd, 12.0)
    tau = np.array([o["tau_C"] for o in out[200:]]).mean(axis=0)
    F = np.array([o["F_C"] for o in out[200:]]).mean(axis=0)
    # levels here are 0.14..0.32 of full thrust, where the PWPF duty cycle runs
    # up to ~0.015 above the demand: within 10 % (README.md, PWPF linearity)
    np.testing.assert_allclose(tau, tau_cmd, rtol=0.10)
    np.testing.assert_allclose(F, 0.0, atol=0.03)


def test_propellant_follows_isp():
    unit, out = run_assembly(ideal_params(), np.array([0.5, 0, 0]), np.zeros(3), 5.0)
    impulse = sum(np.linalg.norm(o["F_C"]) * 0.01 for o in out)  # single axis: no cancellation
    assert out[-1]["m_prop_used"] == pytest.approx(impulse / (SC2.isp_s * G0_M_S2), rel=1e-9)
    assert out[-1]["m_prop_used"] > 0


def test_outputs_do_not_depend_on_the_communication_step():
    F_cmd, tau_cmd = np.array([0.3, 0.0, 0.2]), np.array([0.0, 0.1, 0.0])
    a, out_a = run_assembly(SC2, F_cmd, tau_cmd, 4.0, dt_s=0.01)
    b, out_b = run_assembly(SC2, F_cmd, tau_cmd, 4.0, dt_s=0.004)
    np.testing.assert_allclose(a.on_time_total_s, b.on_time_total_s, atol=1e-9)
    assert out_a[-1]["m_prop_used"] == pytest.approx(out_b[-1]["m_prop_used"], rel=1e-9)


def test_saturation_is_flagged_and_force_bounded():
    _, out = run_assembly(ideal_params(), np.array([20.0, 0, 0]), np.zeros(3), 1.0)
    assert all(o["saturated"] for o in out)
    assert max(np.linalg.norm(o["F_C"]) for o in out) <= 4.0 + 1e-9


def test_thrust_errors_come_from_the_seed():
    a, b, c = (ThrusterAssembly(dataclasses.replace(SC2, seed=s)) for s in (1, 1, 2))
    np.testing.assert_array_equal(a.force_vectors_C, b.force_vectors_C)
    assert not np.allclose(a.force_vectors_C, c.force_vectors_C)
    magnitudes = np.linalg.norm(a.force_vectors_C, axis=1)
    assert 0.9 < magnitudes.min() and magnitudes.max() < 1.1


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="u_off"):
        ThrusterAssembly(dataclasses.replace(SC2, pwpf=PWPFParams(u_on=0.1, u_off=0.2)))
    with pytest.raises(ValueError, match="bus size"):
        ThrusterAssembly(dataclasses.replace(SC2, bus_size_m=(1.0, -1.0, 1.0)))


def test_a_known_failed_thruster_is_avoided_and_the_wrench_still_delivered():
    F_cmd = np.array([0.5, 0.0, 0.0])
    _, dirs = corner_xyz_layout((1.3, 1.3, 1.7))
    healthy = ThrusterAssembly(ideal_params())
    healthy.command(F_cmd, np.zeros(3))
    used = int(np.argmax(healthy.levels_N)) + 1  # a thruster the healthy allocation relies on
    unit, out = run_assembly(ideal_params(failed_thruster=used, failure_known=True), F_cmd, np.zeros(3), 12.0)
    assert unit.levels_N[used - 1] == 0.0
    np.testing.assert_allclose(np.array([o["F_C"] for o in out[200:]]).mean(axis=0), F_cmd, atol=0.03)
    np.testing.assert_allclose(np.array([o["tau_C"] for o in out[200:]]).mean(axis=0), 0.0, atol=0.03)


def test_an_unknown_failed_thruster_spoils_the_wrench():
    F_cmd = np.array([0.5, 0.0, 0.0])
    healthy = ThrusterAssembly(ideal_params())
    healthy.command(F_cmd, np.zeros(3))
    used = int(np.argmax(healthy.levels_N)) + 1
    _, out = run_assembly(ideal_params(failed_thruster=used), F_cmd, np.zeros(3), 12.0)
    F = np.array([o["F_C"] for o in out[200:]]).mean(axis=0)
    tau = np.array([o["tau_C"] for o in out[200:]]).mean(axis=0)
    assert F[0] < 0.5 - 0.1 or np.linalg.norm(tau) > 0.1  # lost thrust and/or a parasitic torque
    with pytest.raises(ValueError, match="failed_thruster"):
        ThrusterAssembly(ideal_params(failed_thruster=25))


def test_closed_loop_position_and_attitude_hold_through_the_real_thrusters():
    """SC2 bus (372 kg, [200, 200, 140] kg m2) on a PD at 10 Hz with truth feedback,
    everything through PWPF, valve delays and thrust errors: a 5 cm offset is
    removed and the residual limit cycle stays at the millimetre / milliradian level."""
    m_kg, I_kgm2 = 372.0, np.array([200.0, 200.0, 140.0])
    unit = ThrusterAssembly(dataclasses.replace(SC2, seed=1))
    r, v = np.array([0.05, -0.03, 0.02]), np.zeros(3)
    angle, w = np.zeros(3), np.zeros(3)
    dt, wn, wa, zeta = 0.01, 0.2, 0.3, 0.8
    history = []
    for k in range(6000):
        if k % 10 == 0:
            F_cmd = -m_kg * (wn ** 2 * r + 2 * zeta * wn * v)
            tau_cmd = -I_kgm2 * (wa ** 2 * angle + 2 * zeta * wa * w)
        out = unit.step(k * dt, dt, F_cmd, tau_cmd)
        v += out["F_C"] / m_kg * dt
        r += v * dt
        w += out["tau_C"] / I_kgm2 * dt  # small angles: rates integrate to angles
        angle += w * dt
        history.append(np.concatenate((r, angle)))
    last = np.abs(np.array(history)[-2000:])
    assert last[:, :3].max() < 0.01      # m
    assert last[:, 3:].max() < 0.005     # rad
    assert 0.0 < unit.m_prop_used_kg < 0.01
