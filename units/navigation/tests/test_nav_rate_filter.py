"""The body-rate filter against its closed forms (rate_filter.py docstring):
steady-state gain, output noise variance, lag of a rate ramp, bandwidth; and
the navigation unit handing the filtered, bias-compensated rate on."""
import numpy as np
import pytest

from proxops.units.navigation import synthetic as syn
from proxops.units.navigation.model import Navigation
from proxops.units.navigation.tests.scenario_params import nav_parameters
from proxops.units.navigation.rate_filter import RateFilter, steady_state

N = (0.15 * np.pi / 180.0 / 60.0) ** 2  # STIM300 ARW^2, rad2/s
DT = 0.01
W_C = 3.0  # rad/s, bandwidth under test
Q = N * W_C ** 2


def test_gain_converges_to_the_riccati_solution():
    f = RateFilter(Q, N, DT)
    f.update(np.zeros(3))
    for _ in range(2000):
        f.predict(DT)
        f.update(np.zeros(3))
    ss = steady_state(Q, N, DT)
    assert f.kf.K[0, 0] == pytest.approx(ss["K"], rel=1e-9)
    assert f.variance()[0] == pytest.approx(ss["P_plus"], rel=1e-9)
    # bandwidth: -ln(1 - K)/dt, close to sqrt(q/N) when K << 1
    assert ss["bandwidth_rad_s"] == pytest.approx(W_C, rel=0.05)
    assert f.bandwidth_rad_s == pytest.approx(W_C, rel=1e-12)


def test_output_noise_matches_the_closed_form():
    rng = np.random.default_rng(3)
    sigma = np.sqrt(N / DT)  # 0.44 mrad/s at 100 Hz
    f = RateFilter(Q, N, DT)
    out = []
    for k in range(60000):
        if k:
            f.predict(DT)
        f.update(rng.normal(0.0, sigma, 3))
        out.append(f.w)
    out = np.array(out[5000:])
    ss = steady_state(Q, N, DT)
    var = np.var(out, axis=0)
    assert np.allclose(var, ss["noise_var"], rtol=0.15)
    # the point of the filter: noise down by sqrt(K / (2 - K)), 8x at 3 rad/s
    assert np.sqrt(np.mean(var)) < sigma / 6.0


def test_ramp_lag_matches_the_closed_form():
    a = 1e-3  # rad/s2
    f = RateFilter(Q, N, DT)
    for k in range(3000):
        if k:
            f.predict(DT)
        f.update(np.full(3, a * k * DT))
    lag = a * (2999 * DT) - f.w[0]
    assert lag == pytest.approx(a * steady_state(Q, N, DT)["delay_s"], rel=1e-6)


def test_bias_correction_moves_the_output_at_once():
    f = RateFilter(Q, N, DT)
    f.update(np.array([1e-3, 0.0, 0.0]))
    f.correct_bias(np.array([2e-4, 0.0, 0.0]))
    assert f.w[0] == pytest.approx(8e-4)


def test_zero_psd_is_the_raw_sample():
    f = RateFilter(0.0, N, DT)
    for z in (np.array([1.0, 2.0, 3.0]), np.array([-1.0, 0.5, 0.0])):
        f.predict(DT)
        f.update(z)
        assert np.array_equal(f.w, z)


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="rate_acc_psd"):
        RateFilter(-1.0, N, DT)
    with pytest.raises(ValueError, match="gyro_sample_time_s"):
        RateFilter(Q, N, 0.0)


@pytest.mark.parametrize("psd", [0.0, Q])
def test_navigation_outputs_the_filtered_rate(psd):
    """On the synthetic scene (gyro with ARW and bias, star tracker), the output
    rate error is the raw sample's without the filter and the closed form's with it."""
    dt = 0.1  # the synthetic scene's navigation step (its gyro sample time too)
    p = nav_parameters(rate_acc_psd=psd, gyro_sample_time_s=dt)
    inputs, truths = syn.scene(p, syn.SceneConfig(), 30.0, seed=2)
    nav = Navigation(p)
    outs = [nav.initial(0.0, inputs[0])]
    for k in range(len(inputs) - 1):
        outs.append(nav.step(k * dt, dt, inputs[k + 1]))
    err = np.array([o["w_CO_C_est"] - t["w_CO_C"] for o, t in zip(outs, truths) if t["t"] >= 10.0])
    rms = np.sqrt(np.mean(err ** 2))
    raw = np.sqrt(N / dt)
    if psd == 0.0:
        assert rms == pytest.approx(raw, rel=0.2)
    else:  # at dt = 0.1 s, K = 0.26: noise x sqrt(K / (2 - K)) = 0.39
        ss = steady_state(psd, N, dt)
        assert rms == pytest.approx(np.sqrt(ss["noise_var"]), rel=0.25)
        assert rms < raw / 2.0


def _nis_run(scale):
    DEG = np.pi / 180.0
    cfg = syn.SceneConfig()
    p = nav_parameters(cs_sigma_r_S=np.array([0.002, 0.002, 0.005]) * scale,
                           cs_sigma_att=np.full(3, 0.2 * DEG * scale), camera_sigma_scale=0.0)
    inputs, _ = syn.scene(p, cfg, 40.0, seed=4)
    nav = Navigation(p)
    out = nav.initial(0.0, inputs[0])
    for k in range(len(inputs) - 1):
        out = nav.step(k * 0.1, 0.1, inputs[k + 1])
    return out


def test_nis_outputs_measure_the_filter_consistency():
    """Body-camera NIS (d^2/6 per frame): about 1 when the filter's camera noise
    is the scene's, about 1/4 when the filter assumes twice the noise."""
    honest, cautious = _nis_run(1.0), _nis_run(2.0)
    assert honest["cs_n_updates"] > 50
    assert 0.6 < honest["cs_nis_mean"] < 1.6
    assert cautious["cs_nis_mean"] == pytest.approx(honest["cs_nis_mean"] / 4.0, rel=0.35)
    assert honest["st_n_updates"] > 300 and 0.6 < honest["st_nis_mean"] < 1.6


def test_initial_estimation_errors_are_applied_and_pulled_in():
    """T/C starts 5 cm and 3 deg off the first frame, the gyro bias estimate
    starts 0.01 deg/s off: the first output carries the errors, the later
    ones are back at the nominal run's level."""
    DEG = np.pi / 180.0
    from proxops.units.common import quaternion as quat
    cfg = syn.SceneConfig()
    runs = {}
    for name, kw in (("nominal", {}),
                     ("off", dict(tc_init_error_r_S=np.array([0.05, 0.0, 0.0]),
                                  tc_init_error_att_F=np.array([0.0, 3.0 * DEG, 0.0]),
                                  init_gyro_bias_C=np.array([0.01 * DEG, 0.0, 0.0])))):
        p = nav_parameters(**kw)
        inputs, truths = syn.scene(p, cfg, 30.0, seed=5)
        nav = Navigation(p)
        outs = [nav.initial(0.0, inputs[0])]
        for k in range(len(inputs) - 1):
            outs.append(nav.step(k * 0.1, 0.1, inputs[k + 1]))
        first = next(i for i, o in enumerate(outs) if o["tc_valid"])
        att = [quat.angle_between(o["q_O_T_est"], t["q_O_T"]) for o, t in zip(outs, truths)]
        pos = [np.linalg.norm(o["r_C_O_est"] - t["r_C_O"]) for o, t in zip(outs, truths)]
        runs[name] = (first, att, pos, nav)
    f, att_off, pos_off, nav = runs["off"]
    _, att_nom, pos_nom, _ = runs["nominal"]
    assert pos_off[f] > 0.04 and att_off[f] > 2.5 * DEG
    assert pos_nom[f] < 0.03 and att_nom[f] < 1.5 * DEG
    late = slice(200, None)  # t >= 20 s
    assert max(pos_off[late]) < 1.5 * max(pos_nom[late]) + 2e-3
    assert max(att_off[late]) < 1.5 * max(att_nom[late]) + 0.05 * DEG
