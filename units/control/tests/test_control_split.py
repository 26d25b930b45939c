"""The wheel/thruster torque split (units/control/split.py): wheels first, a
thruster dead band with hysteresis that does not chatter on a noisy demand
near the wheel limit, wheel momentum dumping; and in a closed attitude loop
with the real PWPF thrusters, what the dead band costs in propellant."""
import numpy as np
import pytest

from proxops.units.common.tests.scenario_data import thruster_params
from proxops.units.control.split import SplitConfig, TorqueSplit
from proxops.units.thrusters.model import ThrusterAssembly

L = 0.05  # N m, SC2 wheel limit per axis
DEAD_BAND = SplitConfig(thr_torque_on_Nm=0.02, thr_torque_off_Nm=0.0)


def _rate_noise(rng, n, rms, dt=0.01, bandwidth_rad_s=3.0) -> np.ndarray:
    """White noise through the navigation's 3 rad/s first-order rate filter."""
    a = 1.0 - np.exp(-bandwidth_rad_s * dt)
    white = rng.normal(0.0, rms * np.sqrt((2.0 - a) / a), (n, 3))
    out = np.zeros((n, 3))
    for k in range(1, n):
        out[k] = out[k - 1] + a * (white[k] - out[k - 1])
    return out


def _switches(split: TorqueSplit, demands) -> np.ndarray:
    """Per axis, how often the thruster torque command goes from zero to non-zero
    or back."""
    on = np.array([split.split(M)[1] != 0.0 for M in demands])
    return np.sum(on[1:] != on[:-1], axis=0)


def test_plain_clip_fills_the_wheels_first_and_thrusters_take_the_rest():
    split = TorqueSplit(L)
    tau_rw, tau_thr = split.split([0.02, -0.3, 0.07])
    np.testing.assert_allclose(tau_rw, [0.02, -0.05, 0.05])
    np.testing.assert_allclose(tau_thr, [0.0, -0.25, 0.02])
    tau_rw, tau_thr = split.split([0.02, -0.3, 0.07], thrusters_allowed=False)
    np.testing.assert_allclose(tau_rw, [0.02, -0.05, 0.05])
    np.testing.assert_array_equal(tau_thr, 0.0)


def test_dead_band_does_not_chatter_on_a_noisy_demand_near_the_wheel_limit():
    rng = np.random.default_rng(3)
    # a slow demand about the wheel limit with the filtered rate noise through
    # Kd H on top (0.2 L rms): the excess hovers about zero
    t = np.arange(6000) * 0.01
    mean = L * (1.0 + 0.3 * np.sin(2 * np.pi * t / 20.0))
    demands = mean[:, None] * np.array([1.0, -1.0, 1.1]) + _rate_noise(rng, t.size, 0.2 * L)
    clip = _switches(TorqueSplit(L), demands)
    banded = _switches(TorqueSplit(L, DEAD_BAND), demands)
    assert np.all(clip > 200), clip            # the plain clip switches hundreds of times
    assert np.all(banded <= clip / 8), (banded, clip)


def test_dead_band_passes_a_sustained_demand_and_drops_at_most_its_width():
    split = TorqueSplit(L, DEAD_BAND)
    rng = np.random.default_rng(4)
    for M in rng.uniform(-4 * L, 4 * L, (2000, 3)):
        tau_rw, tau_thr = split.split(M)
        assert np.all(np.abs(tau_rw) <= L)
        shortfall = np.abs(M - tau_rw - tau_thr)
        assert np.all(shortfall <= DEAD_BAND.thr_torque_on_Nm + 1e-15)
        # above the band the thrusters always take the whole excess
        big = np.abs(M) > L + DEAD_BAND.thr_torque_on_Nm
        np.testing.assert_allclose(tau_rw[big] + tau_thr[big], M[big], rtol=0, atol=1e-15)


def test_hysteresis_holds_the_thrusters_on_until_the_excess_is_gone():
    split = TorqueSplit(L, SplitConfig(thr_torque_on_Nm=0.02, thr_torque_off_Nm=0.005))
    seq = [0.06, 0.075, 0.06, 0.056, 0.054, 0.06]   # excess 0.01, 0.025, 0.01, 0.006, 0.004, 0.01
    on = [split.split([M, 0.0, 0.0])[1][0] != 0.0 for M in seq]
    assert on == [False, True, True, True, False, False]


def test_momentum_dump_unloads_the_wheels_and_keeps_the_total_torque():
    cfg = SplitConfig(rw_dump_on_Nms=2.0, rw_dump_off_Nms=0.5, rw_dump_torque_Nm=0.02)
    split = TorqueSplit(L, cfg)
    h = np.array([2.5, -0.3, -3.0])   # N m s, wheels' momentum relative to the bus
    M = np.array([0.01, 0.0, -0.01])
    dt, steps = 0.1, 0
    while np.any(split.dumping) or steps == 0:
        tau_rw, tau_thr = split.split(M, h_rw_C=h)
        np.testing.assert_allclose(tau_rw + tau_thr, M, atol=1e-15)
        h = h - tau_rw * dt          # the wheels' momentum changes by -tau_rw
        steps += 1
        assert steps < 10000
    assert np.all(np.abs(h[[0, 2]]) <= cfg.rw_dump_off_Nms + 0.03 * dt)
    assert h[1] == pytest.approx(-0.3, abs=1e-12)   # never dumped
    # thrusters not allowed (post-capture): no dump, wheels only
    tau_rw, tau_thr = TorqueSplit(L, cfg).split(M, thrusters_allowed=False, h_rw_C=[3.0, 3, 3])
    np.testing.assert_array_equal(tau_thr, 0.0)
    np.testing.assert_array_equal(tau_rw, M)


@pytest.mark.parametrize("bad, match", [(dict(thr_torque_on_Nm=0.01, thr_torque_off_Nm=0.02), "thr_torque_off_Nm"),
                                        (dict(thr_torque_on_Nm=-1.0), "thr_torque_on_Nm"),
                                        (dict(rw_dump_on_Nms=1.0, rw_dump_off_Nms=1.0), "rw_dump_off_Nms")])
def test_bad_thresholds_are_refused_by_name(bad, match):
    with pytest.raises(ValueError, match=match):
        SplitConfig(**bad)


def _attitude_loop(config: SplitConfig, seconds=30.0, seed=5, amp=(3.0, -2.5, 2.0), noise=2e-4) -> tuple[float, float]:
    """A rigid bus (SC2 inertia, small angles) on a PD law from a noisy rate, a
    slowly varying disturbance about the wheel limit, ideal wheels and the real
    thrusters (allocation, PWPF, valves). Returns (propellant kg, rms attitude
    error rad)."""
    rng = np.random.default_rng(seed)
    n = int(round(seconds / 0.02))
    rate_noise = _rate_noise(rng, n, noise, dt=0.02)
    I = np.array([200.0, 220.0, 160.0])          # kg m2
    kp, kd, dt = 0.04, 0.33, 0.02                 # Table 6 SC2 attitude gains, 50 Hz
    thrusters = ThrusterAssembly(thruster_params("sc2", seed=seed))
    split = TorqueSplit(L, config)
    theta, w = np.zeros(3), np.zeros(3)
    err2 = 0.0
    for k in range(n):
        t = k * dt
        disturbance = L * np.asarray(amp) * np.sin(2 * np.pi * t / 15.0 + np.array([0, 1, 2]))
        w_meas = w + rate_noise[k]              # filtered-rate noise, rad/s
        M = I * (-kp * theta - kd * w_meas) - disturbance   # law with the disturbance fed forward
        tau_rw, tau_thr = split.split(M)
        out = thrusters.step(t, dt, np.zeros(3), tau_thr)
        acc = (tau_rw + out["tau_C"] + disturbance) / I
        theta = theta + w * dt + 0.5 * acc * dt * dt
        w = w + acc * dt
        err2 += float(theta @ theta)
    return thrusters.m_prop_used_kg, float(np.sqrt(err2 / n))


@pytest.mark.parametrize("seed, noise", [(5, 1e-4), (6, 5e-4)])
def test_closed_loop_dead_band_costs_at_most_a_few_percent_of_propellant(seed, noise):
    """Measured, not hoped for: with the real PWPF the dead band does not save
    propellant (the plain clip already gives the thrusters only the torque the
    wheels cannot; a shortfall now is paid back later), it costs 0-5 % here;
    the attitude error stays within 10 % of the clip's."""
    prop_clip, err_clip = _attitude_loop(SplitConfig(), seed=seed, noise=noise)
    prop_band, err_band = _attitude_loop(DEAD_BAND, seed=seed, noise=noise)
    assert prop_clip > 0.0
    assert prop_band <= 1.05 * prop_clip, (prop_band, prop_clip)
    assert err_band <= 1.1 * err_clip, (err_band, err_clip)
