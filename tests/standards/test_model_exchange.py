"""Model exchange with events (FMI 2.0 §3, FMI 3.0 §3): our own BouncingBall in C
(state event on h, a time event with a two-pass event iteration) run by the
master with both integrators, against FMPy's own simulate_fmu with CVode."""
import csv

import fmpy
import numpy as np
import pytest

from proxops.master.errors import ScenarioError
from proxops.master.runner import run_scenario

STOP_S, STEP_S = 3.0, 0.01


def _reference(fmu, start_values):
    r = fmpy.simulate_fmu(str(fmu), stop_time=STOP_S, output_interval=STEP_S,
                          relative_tolerance=1e-10, record_events=False,
                          start_values=start_values, output=["h", "v", "bounces", "kicks"])
    return r


def _ours(tmp_path, scenario_file, fmu, integrator, parameters, tag):
    path = scenario_file({"ball": {"fmu": str(fmu), "step": STEP_S, "interface": "me",
                                   "integrator": integrator, "parameters": parameters}},
                         stop_time=STOP_S, record="formats = ['csv']", name=f"ball_{tag}")
    out = tmp_path / f"out_{tag}"
    _, result = run_scenario(path, out_dir=out)
    assert result.completed, result.error
    rows = list(csv.DictReader((out / "ball.csv").open()))
    return result, rows


@pytest.mark.parametrize("fmi3", [False, True], ids=["fmi2", "fmi3"])
@pytest.mark.parametrize("integrator", ["rk4", {"method": "cvode", "rtol": 1e-10}],
                         ids=["rk4", "cvode"])
@pytest.mark.parametrize("kick", [False, True], ids=["bounces", "bounces+kick"])
def test_bouncing_ball_agrees_with_fmpy_cvode(tmp_path, scenario_file, std_fmus, fmi3,
                                              integrator, kick):
    fmu = std_fmus("bouncing_ball", fmi3=fmi3)
    params = {"t_kick": 2.0, "dv_kick": 3.0} if kick else {}
    ref = _reference(fmu, params)
    tag = f"{'3' if fmi3 else '2'}_{'cv' if isinstance(integrator, dict) else 'rk'}_{int(kick)}"
    result, rows = _ours(tmp_path, scenario_file, fmu, integrator, params, tag)
    t = np.array([float(r["t"]) for r in rows])
    h = np.array([float(r["h"]) for r in rows])
    bounces = np.array([int(float(r["bounces"])) for r in rows])
    ref_h = np.interp(t, ref["time"], ref["h"])
    # every output point of ours lies on FMPy's 0.01 s grid
    assert np.allclose(t, np.round(t / STEP_S) * STEP_S, atol=1e-12)
    err = np.max(np.abs(h - ref_h))
    assert err < 1e-6, f"max |h - h_fmpy| = {err:.3g} m"
    # the ball really bounced (it did not fall through the floor, the old failure)
    assert h.min() > -1e-9
    assert bounces[-1] == ref["bounces"][-1] >= (6 if kick else 11)
    print(f"max |h - h_fmpy| = {err:.3g} m")
    if kick:
        assert int(float(rows[-1]["kicks"])) == 1
        assert h[t > 2.2].max() > 0.3  # lifted off the ground again by the kick


def test_events_are_located_not_stepped_over(tmp_path, scenario_file, std_fmus):
    """One communication step of 0.5 s with one RK4 sub-step: without event
    location the first bounce (at sqrt(2/g) = 0.4515 s) would be missed entirely."""
    fmu = std_fmus("bouncing_ball", fmi3=False)
    path = scenario_file({"ball": {"fmu": str(fmu), "step": 0.5, "interface": "me",
                                   "integrator": {"method": "rk4", "substeps": 1}}},
                         stop_time=1.0, record="formats = ['csv']", name="coarse")
    _, result = run_scenario(path, out_dir=tmp_path / "o")
    assert result.completed, result.error
    rows = list(csv.DictReader((tmp_path / "o/ball.csv").open()))
    g, e = 9.81, 0.7
    t1 = (2 / g) ** 0.5
    v1 = e * g * t1
    # after the bounce: h(t) = v1 (t - t1) - g/2 (t - t1)^2, exact for RK4 (a quadratic)
    for row in rows[1:]:
        t = float(row["t"])
        expected = v1 * (t - t1) - g / 2 * (t - t1) ** 2
        assert float(row["h"]) == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("fmi3", [False, True], ids=["fmi2", "fmi3"])
def test_a_chattering_event_indicator_ends_the_run_at_the_zeno_time(tmp_path, scenario_file,
                                                                    std_fmus, fmi3):
    """A ball that never comes to rest bounces ever faster: its event indicator
    chatters at steps of one ulp of t, never twice at the same time. The guard
    counts events within one tick of the master's time base, so the run ends with
    one message at the Zeno time instead of crawling on."""
    fmu = std_fmus("bouncing_ball", fmi3=fmi3, zeno=True)
    path = scenario_file({"ball": {"fmu": str(fmu), "step": STEP_S, "interface": "me"}},
                         stop_time=5.0, name="zeno")
    _, result = run_scenario(path, out_dir=tmp_path / "o")
    assert not result.completed
    msg = str(result.error)
    assert msg.startswith("instance 'ball', at t = ") and msg.endswith(
        "more than 100 events within 1e-09 s of each other (chattering)"), msg
    # dropped from h0 = 1 m (g = 9.81 m/s2, e = 0.7): the first fall, then flights
    # 2 e^k v1 / g summing to 2 e v1 / (g (1 - e))
    g, e, h0 = 9.81, 0.7, 1.0
    v1 = np.sqrt(2 * g * h0)
    t_zeno = v1 / g + 2 * e * v1 / (g * (1 - e))
    assert result.error.time_s == pytest.approx(t_zeno, abs=1e-3)


def test_interface_and_integrator_keys_are_checked(tmp_path, scenario_file, std_fmus):
    ball = std_fmus("bouncing_ball", fmi3=False)
    path = scenario_file({"ball": {"fmu": str(ball), "step": 0.1, "interface": "cs"}}, name="a")
    with pytest.raises(ScenarioError, match="interface = \"cs\", but the FMU offers only me"):
        run_scenario(path, out_dir=tmp_path / "a")
    path = scenario_file({"ball": {"fmu": str(ball), "step": 0.1,
                                   "integrator": {"method": "cvode", "substeps": 3}}}, name="b")
    with pytest.raises(ScenarioError, match="substeps apply to rk4"):
        run_scenario(path, out_dir=tmp_path / "b")


def test_prefer_model_exchange_when_both_are_offered(tmp_path, scenario_file, demo_fmus):
    """The demo decay FMU offers CS (exact exponential) and ME; interface = "me"
    integrates it with CVode instead, and agrees with exp(-k t) to the tolerance."""
    fmu = demo_fmus("decay", "2.0", interfaces=("cs", "me"))
    path = scenario_file({"d": {"fmu": str(fmu), "step": 0.1, "interface": "me",
                                "integrator": {"method": "cvode", "rtol": 1e-9, "atol": 1e-12},
                                "parameters": {"k": 2.0}}},
                         stop_time=1.0, record="formats = ['csv']", name="both")
    _, result = run_scenario(path, out_dir=tmp_path / "o")
    assert result.completed, result.error
    from proxops.master.me import MEInstance  # noqa: F401  (the instance class used)
    last = list(csv.DictReader((tmp_path / "o/d.csv").open()))[-1]
    assert float(last["y"]) == pytest.approx(np.exp(-2.0), rel=1e-7)
