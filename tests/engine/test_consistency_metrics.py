"""Filter-consistency metrics: the expression functions qerr (an attitude
estimate's small-rotation error) and nees, and a metric's chi2_dof, whose 95 %
band of chi2(n)/n goes into summary.json and report.html next to the value."""
import json

import numpy as np
import pytest

from proxops.master import scenario as scenario_mod
from proxops.master.errors import ScenarioError
from proxops.master.expressions import Expression
from proxops.master.report import chi2_band, postprocess
from proxops.master.runner import run_scenario


def _hamilton(a, b):
    """Scalar-first quaternion product a b, written out (the oracle of qerr)."""
    w1, v1, w2, v2 = a[0], np.asarray(a[1:]), b[0], np.asarray(b[1:])
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def _exp(dtheta):
    angle = np.linalg.norm(dtheta)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * np.asarray(dtheta) / angle])


def test_qerr_is_the_rotation_from_the_estimate_to_the_truth_in_the_estimates_frame():
    rng = np.random.default_rng(7)
    q_est = rng.standard_normal((50, 4))
    q_est /= np.linalg.norm(q_est, axis=1, keepdims=True)
    dtheta = rng.uniform(-0.3, 0.3, (50, 3))
    q_true = np.array([_hamilton(q, _exp(d)) for q, d in zip(q_est, dtheta)])
    q_true[::2] *= -1.0   # the same attitude, the other sign
    expr = Expression("qerr(a.q, b.q)")
    got = expr.evaluate({("a", "q", None): q_true, ("b", "q", None): q_est})
    assert got == pytest.approx(dtheta, abs=1e-12)
    # one sample (the on-line checks' values): one 3-vector
    one = expr.evaluate({("a", "q", None): q_true[1], ("b", "q", None): q_est[1]})
    assert one == pytest.approx(dtheta[1], abs=1e-12)


def test_nees_sums_the_squared_errors_over_their_variances():
    err = np.array([[1.0, 2.0, 3.0], [0.0, 0.0, 0.5]])
    var = np.array([[1.0, 4.0, 9.0], [1.0, 1.0, 0.25]])
    got = Expression("nees(a.e, a.P) / 3").evaluate({("a", "e", None): err, ("a", "P", None): var})
    assert got == pytest.approx([1.0, 1.0 / 3.0], rel=1e-15)


@pytest.mark.parametrize("dof", [1, 3, 6])
def test_the_band_holds_95_percent_of_chi2_samples_over_dof(dof):
    """Independent of scipy's quantiles: sums of dof squared standard normals."""
    band = chi2_band(dof)
    lo, hi = band["p95"]
    x = np.sum(np.random.default_rng(dof).standard_normal((400_000, dof)) ** 2, axis=1) / dof
    assert band["chi2_dof"] == dof
    assert np.mean(x < lo) == pytest.approx(0.025, abs=0.0015)
    assert np.mean(x > hi) == pytest.approx(0.025, abs=0.0015)


def test_the_band_is_in_the_summary_and_the_report(tmp_path, demo_fmus, scenario_file):
    path = scenario_file({"decay": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1}},
                         stop_time=1.0)
    path.write_text(path.read_text() + '\n[[metrics]]\nname = "y_nis"\nsignal = "decay.y"\n'
                    'reduce = "final"\nchi2_dof = 6\n\n[[metrics]]\nname = "y_plain"\n'
                    'signal = "decay.y"\n')
    run_scenario(path, out_dir=tmp_path / "out", post=postprocess)
    saved = json.loads((tmp_path / "out/summary.json").read_text())
    assert saved["metric_bands"] == {"y_nis": chi2_band(6)}
    lo, hi = chi2_band(6)["p95"]
    html_text = (tmp_path / "out/report.html").read_text()
    assert f"<td>[{lo:.3g}, {hi:.3g}] (chi2(6)/6)</td>" in html_text
    assert "<th>95 % band</th>" in html_text


@pytest.mark.parametrize("value", ["0", "2.5", '"3"', "true"])
def test_a_bad_chi2_dof_is_one_line_naming_the_file_and_the_metric(tmp_path, demo_fmus,
                                                                   scenario_file, value):
    path = scenario_file({"decay": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1}})
    path.write_text(path.read_text() + f'\n[[metrics]]\nname = "y_nis"\nsignal = "decay.y"\n'
                    f"chi2_dof = {value}\n")
    with pytest.raises(ScenarioError) as exc:
        scenario_mod.load(path)
    text = str(exc.value)
    assert "\n" not in text and path.name in text and "[[metrics]] y_nis: chi2_dof must be" in text
