"""The yardsticks of docs/measure_log_frames.py, which gives docs/master.md's
figures on what each encoder needs to match JPEG quality 90 of the raw frame:
its SSIM against scikit-image's, its rate-distortion function against the
closed forms that bound it, and its scene recovery against a frame rendered
without noise."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import norm
from skimage.metrics import structural_similarity

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def mlf():
    spec = importlib.util.spec_from_file_location("measure_log_frames", ROOT / "docs" / "measure_log_frames.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_ssim_is_scikit_images(mlf):
    rng = np.random.default_rng(3)
    a = np.clip(rng.normal(60, 20, (96, 128)), 0, 255).astype(np.uint8)
    b = np.clip(a + rng.normal(0, 3, a.shape), 0, 255).astype(np.uint8)
    assert mlf.ssim(a, b) == pytest.approx(structural_similarity(a, b, data_range=255), abs=1e-12)
    assert mlf.ssim(a, a) == pytest.approx(1.0, abs=1e-12)


def _entropy(p):
    p = p[p > 0]
    return float(-(p * np.log2(p)).sum())


@pytest.mark.parametrize("beta", [0.15, 0.3, 1.0])
def test_rate_distortion_of_unclipped_noise_lies_between_its_bounds(mlf, beta):
    """Rounded N(0, 4), far from 0 and 255: R(D) is at most the Gaussian's of the
    same variance, 1/2 log2(var / D), and at least the Shannon lower bound
    H(X) - h_max(D) (h_max: entropy of the integer error of largest entropy with
    E e^2 = D, the discrete Gaussian)."""
    sigma = 2.0
    D, R = mlf._blahut_arimoto(128, sigma, beta)
    k = np.arange(-40, 41)
    p = norm.cdf((k + 0.5) / sigma) - norm.cdf((k - 0.5) / sigma)
    var = float((p * k ** 2).sum() / p.sum())
    assert 0.2 < D < var
    lam = np.logspace(-3, 2, 20000)[:, None]
    w = np.exp(-lam * k ** 2)
    d_lam = (w * k ** 2).sum(axis=1) / w.sum(axis=1)
    q = w[np.argmin(abs(d_lam - D))]
    h_max = _entropy(q / q.sum())
    assert _entropy(p / p.sum()) - h_max - 1e-3 <= R <= 0.5 * np.log2(var / D) + 1e-6


def test_clipped_noise_costs_nothing_at_its_variance(mlf):
    """Black space (scene 0, the noise clipped at 0): at a distortion near the
    variance of clip(n, 0) nothing needs sending."""
    xv, p = mlf._source(0, 2.0)
    assert xv.min() == 0 and p[0] == pytest.approx(norm.cdf(0.25), abs=1e-9)
    var = float((p * xv ** 2).sum() - ((p * xv).sum()) ** 2)
    D, R = mlf._blahut_arimoto(0, 2.0, 0.02, iters=2000)
    assert R < 0.01 and D == pytest.approx(var, rel=0.05)
    rb = mlf.RateBound(2.0)
    assert rb.bits(np.zeros((8, 8), np.int64), var) == pytest.approx(0.0, abs=0.05 * 64)
    # a lit frame costs more than a black one at the same distortion
    assert rb.bits(np.full((8, 8), 100), 2.5) > 0.3 * 64


def test_scene_recovered_from_the_raw_frame_and_its_noise(mlf):
    """raw = clip(scene + noise): where nothing clipped, raw - noise is the scene
    exactly; where it clipped at 0, the scene was black (the cameras' space)."""
    import cv2

    from proxops.units.camera.render import ReadNoise

    rng = np.random.default_rng(5)
    scene = np.zeros((64, 64), np.uint8)
    scene[10:50, 20:60] = rng.integers(20, 200, (40, 40))
    noise = ReadNoise(scene.shape, 2.0).draw(400_000_000, 7)
    raw = cv2.add(scene, noise, dtype=cv2.CV_8U)
    assert np.array_equal(mlf.scene_of(raw, noise), scene)
