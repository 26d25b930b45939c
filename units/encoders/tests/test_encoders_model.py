"""Joint encoder model: quantisation, constant bias, rate by differencing."""
import numpy as np
import pytest

from proxops.units.common.tests.scenario_data import instance_values
from proxops.units.encoders.model import EncoderParams, JointEncoders
from proxops.units.encoders.slave import SYSTEM_PARAMETERS


def resolute(scenario: str = "sc2", **changes) -> EncoderParams:
    """The scenario's encoder (its [system.drives] on the encoders instance)."""
    given = instance_values(scenario, "encoders")
    return EncoderParams(**{**{name: given[name] for name in SYSTEM_PARAMETERS}, **changes})


Q0 = np.array([0.1, -0.7, 1.3, 0.0, 2.5, -3.0, 0.456789])


def test_output_is_a_multiple_of_the_count_plus_the_bias():
    enc = JointEncoders(EncoderParams(counts_per_rev=2 ** 17, bias_rad=(1e-4, -2e-4, 0, 0, 3e-5, 0, 0),
                                      bias_sigma_rad=2e-5, noise_sigma_rad=0.0, seed=3))
    delta = 2 * np.pi / 2 ** 17
    rng = np.random.default_rng(0)
    for k in range(50):
        q = Q0 + rng.uniform(-0.01, 0.01, 7)
        q_meas = enc.step(k * 0.01, 0.01, q)["q_meas"]
        counts = (q_meas - enc.bias) / delta
        np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
        assert np.all(np.abs(q_meas - enc.bias - q) <= delta / 2 + 1e-12)
    # the explicit bias is part of the constant bias
    assert enc.bias[1] == pytest.approx(-2e-4, abs=1e-4)


def test_rate_is_the_difference_of_successive_readings():
    enc = JointEncoders(EncoderParams(counts_per_rev=2 ** 17, bias_sigma_rad=0.0, noise_sigma_rad=0.0))
    qd_true = np.linspace(-0.05, 0.05, 7)
    enc.initial(Q0)
    outs = [enc.step(k * 0.01, 0.01, Q0 + qd_true * k * 0.01) for k in range(1, 201)]
    q_meas = np.array([o["q_meas"] for o in outs])
    qd_meas = np.array([o["qd_meas"] for o in outs])
    np.testing.assert_allclose(qd_meas[1:], np.diff(q_meas, axis=0) / 0.01)
    # quantisation makes single differences noisy, their mean is the true rate
    np.testing.assert_allclose(qd_meas[1:].mean(axis=0), qd_true, atol=5e-4)
    # each reading is within half a count, so each difference is within one count per dt
    assert np.abs(qd_meas - qd_true).max() <= 2 * np.pi / 2 ** 17 / 0.01 + 1e-12


def test_bias_is_constant_and_seeded():
    a, b, c = (JointEncoders(resolute(seed=s)) for s in (1, 1, 2))
    np.testing.assert_array_equal(a.bias, b.bias)
    assert not np.allclose(a.bias, c.bias)
    quiet = JointEncoders(resolute(seed=1, noise_sigma_rad=0.0))
    first = quiet.step(0.0, 0.01, Q0)["q_meas"]
    again = quiet.step(0.01, 0.01, Q0)["q_meas"]
    np.testing.assert_array_equal(first, again)


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="encoder input q"):
        JointEncoders(resolute()).step(0.0, 0.01, np.zeros(6))
    with pytest.raises(ValueError, match="counts_per_rev"):
        JointEncoders(resolute(counts_per_rev=1))


def test_rate_filter_reduces_the_quantisation_noise_and_keeps_the_mean():
    qd_true = np.linspace(-0.03, 0.03, 7)

    def rates(tau_s):
        enc = JointEncoders(EncoderParams(counts_per_rev=2 ** 17, bias_sigma_rad=0.0, noise_sigma_rad=0.0,
                                          rate_filter_tau_s=tau_s))
        enc.initial(Q0)
        return np.array([enc.step(k * 0.01, 0.01, Q0 + qd_true * k * 0.01)["qd_meas"] for k in range(1, 3001)])

    raw, filtered = rates(0.0)[500:], rates(0.1)[500:]
    assert (filtered - qd_true).std() < 0.3 * (raw - qd_true).std()
    np.testing.assert_allclose(filtered.mean(axis=0), qd_true, atol=2e-4)


@pytest.mark.parametrize("scenario", ["sc1", "sc2"])
def test_the_scenarios_encoder_is_the_named_encoder(scenario):
    """Both scenarios give the datasheet's figures (README.md): 26 of 32 bits,
    +-5.49 arcsec as 3 sigma, 10 nm RMS jitter on a 26 mm ring radius."""
    p = resolute(scenario)
    assert p.counts_per_rev == 2 ** 26
    assert p.bias_sigma_rad == pytest.approx(np.deg2rad(5.49 / 3600.0) / 3.0, rel=1e-12)
    assert p.noise_sigma_rad == pytest.approx(10e-9 / 26e-3, rel=1e-12)


def test_jitter_has_its_standard_deviation_and_is_seeded():
    q = np.full(7, 0.3)
    enc = JointEncoders(resolute(bias_sigma_rad=0.0, seed=5))
    readings = np.array([enc.read(q) for _ in range(4000)])
    sigma = enc.p.noise_sigma_rad
    # 26-bit counts (9.4e-8 rad) are a quarter of the jitter: quantisation adds delta^2/12
    expected = np.sqrt(sigma ** 2 + enc.count_rad ** 2 / 12)
    assert readings.std(axis=0) == pytest.approx(np.full(7, expected), rel=0.05)
    np.testing.assert_allclose(readings.mean(axis=0), q, atol=4 * sigma / np.sqrt(4000) + enc.count_rad)
    again = JointEncoders(resolute(bias_sigma_rad=0.0, seed=5))
    np.testing.assert_array_equal(np.array([again.read(q) for _ in range(4000)]), readings)
    other = JointEncoders(resolute(bias_sigma_rad=0.0, seed=6))
    assert not np.array_equal(other.read(q), readings[0])
