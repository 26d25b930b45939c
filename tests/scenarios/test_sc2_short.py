"""Shortened SC2 runs for CI.

* Every real unit (sc2_leo.toml) for the first 4 s of phase A: the whole chain
  sensors -> cameras -> navigation -> guidance -> control -> actuators -> plant runs, its
  estimates and tracking stay within bounds, and the run leaves a complete MCAP
  (every declared channel, decodable camera images, the 3-D frames) and report.
* The benchmark (sc2_leo_ideal.toml) with the approach compressed from 20 s into
  5 s, the capture and 1.5 s of phase B: the phase logic, the capture in the plant
  and the post-capture law end to end.

With every real unit the compressed approach is too fast for the navigation's
G/E filter tuning (it is tuned for the 20 s approach), so the real chain is not
pushed through a compressed capture here; the full nominal run is in
test_full_runs.py (slow).
"""
import base64
import tomllib

import numpy as np
import pytest

from .helpers import SUMMARY_METRICS, decode_image, derive, mcap_channels, parse_report, run

REAL_STOP_S = 4.0
T_POINT_S, T_GRASP_S, BENCH_STOP_S = 3.0, 5.0, 6.5


def _first_seconds(data: dict) -> None:
    data["scenario"]["stop_time"] = REAL_STOP_S
    for p in data["plots"]:
        p.pop("window", None)
    # tracking is judged from the guidance's first reference (none before the
    # first camera fix, which the cameras' latency delays)
    first_ref = "norm(guidance.q_O_C_ref) > 0.5"
    data["requirements"] = [
        {"name": "EE tracks its guidance within 1 cm", "signal": "norm(plant.r_E_O - guidance.r_E_O_ref)",
         "from_first": first_ref, "max": 0.01},
        {"name": "chaser held within 1 cm", "signal": "norm(plant.r_C_O - guidance.r_C_O_ref)",
         "from_first": first_ref, "max": 0.01},
        {"name": "grasp point estimated within 2 cm", "signal": "norm(plant.r_G_O - nav.r_G_O_est)",
         "max": 0.02},
        {"name": "target attitude estimated within 2 deg", "signal": "qangle_deg(plant.q_O_T, nav.q_O_T_est)",
         "window": [0.5, REAL_STOP_S], "max": 2.0},
        # the navigation carries each encoder sample to the end of its own step; in
        # this step order the sample is already current, so q_est leads by qd * dt
        {"name": "joint angles estimated within 3 mrad", "signal": "maxabs(plant.q - nav.q_est)", "max": 3e-3},
        {"name": "no contact", "signal": "plant.contact", "max": 0.5},
        {"name": "commanded joint torques within 10 N m", "signal": "maxabs(control.tau_q_cmd)",
         "max": 10.0},
    ]


def _compressed_capture(data: dict) -> None:
    """The SC2 approach (E 0.3 m short of G on the tumbling target) in 5 s,
    capture, and 1.5 s of phase B; the full run's metrics moved onto this timeline."""
    data["instance"]["guidance"]["parameters"].update(t_point_s=T_POINT_S, t_grasp_s=T_GRASP_S)
    data["scenario"]["stop_time"] = BENCH_STOP_S
    t_b = T_GRASP_S + 0.5
    windows = {(0.0, 20.0): [0.0, T_GRASP_S], (0.0, 20.5): [0.0, t_b], (20.5, 85.0): [t_b, BENCH_STOP_S]}
    for m in data["metrics"] + data["plots"]:
        if "window" in m:
            m["window"] = windows[tuple(m["window"])]
        if m.get("reduce") == "at":
            m["at"] = BENCH_STOP_S
        if m.get("reduce") == "at_first" and "after" in m:   # "60 s into phase B"
            m["after"] = BENCH_STOP_S - t_b
    data["requirements"] = [
        {"name": "target captured", "metric": "captured", "equals": True},
        {"name": "E on G at grasp < 1.5 cm", "metric": "ee_to_grasp_point_at_grasp_m", "max": 0.015},
        {"name": "EE attitude error at grasp < 0.5 deg", "metric": "ee_att_err_at_grasp_deg", "max": 0.5},
        {"name": "no contact before the grasp", "signal": "plant.contact",
         "window": [0.0, T_GRASP_S - 0.1], "max": 0.5},
        {"name": "commanded joint torques within 10 N m", "signal": "maxabs(control.tau_q_cmd)",
         "max": 10.0},
        {"name": "phase B joint error < 1e-3 rad", "signal": "maxabs(plant.q - guidance.q_ref)",
         "window": [t_b, BENCH_STOP_S], "max": 1e-3},
    ]


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sc2_real")
    path = derive("sc2_leo.toml", tmp, _first_seconds)
    return run(path, tmp / "out"), tmp / "out", tomllib.loads(path.read_text())


@pytest.fixture(scope="module")
def capture_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sc2_capture")
    path = derive("sc2_leo_ideal.toml", tmp, _compressed_capture)
    return run(path, tmp / "out"), tmp / "out", tomllib.loads(path.read_text())


def _all_pass(summary):
    assert summary["completed"], summary["error"]
    assert all({"name", "passed", "value", "limit"} <= set(r) for r in summary["requirements"])
    failed = [r for r in summary["requirements"] if not r["passed"]]
    assert not failed, failed


def test_every_real_unit_runs_the_first_seconds_within_bounds(real_run):
    summary, _, data = real_run
    _all_pass(summary)
    assert summary["sim_time_s"] == pytest.approx(REAL_STOP_S)
    assert summary["warnings"] == []  # no on-line requirement warning either
    assert set(SUMMARY_METRICS) <= set(summary["metrics"])
    assert summary["captured"] is False  # nothing to grasp yet
    assert 0.0 < summary["metrics"]["propellant_kg"] < 0.01  # the real thrusters fired, a little


def test_the_navigation_consistency_is_reported_with_its_chi2_band(real_run):
    """NEES and NIS per run (base/nominal.toml), each in summary.json with its 95 %
    band of chi2(n)/n (scipy.stats.chi2) and in report.html. The relative estimates
    (T/C and G/E filters) are consistent within the band on the first seconds, the
    body-camera NIS well under 1 (its noise model is pessimistic) but not zero: the
    updates are counted."""
    summary, out, _ = real_run
    m, bands = summary["metrics"], summary["metric_bands"]
    names = {"nav_chaser_pos_nees_mean": 3, "nav_target_att_nees_mean": 3,
             "nav_grasp_pos_nees_mean": 3, "nav_grasp_att_nees_mean": 3,
             "nav_chaser_att_nees_mean": 3, "nav_cs_nis_mean": 6, "nav_as_nis_mean": 6,
             "nav_st_nis_mean": 3}
    assert {k: bands[k]["chi2_dof"] for k in names} == names
    for name in ("nav_chaser_pos_nees_mean", "nav_target_att_nees_mean", "nav_grasp_pos_nees_mean",
                 "nav_grasp_att_nees_mean"):
        lo, hi = bands[name]["p95"]
        assert lo < m[name] < hi, (name, m[name], (lo, hi))
    assert 1e-3 < m["nav_cs_nis_mean"] < 1.0
    for name in names:
        assert np.isfinite(m[name]) and m[name] > 0, name
    lo, hi = bands["nav_cs_nis_mean"]["p95"]
    assert f"[{lo:.3g}, {hi:.3g}] (chi2(6)/6)" in (out / "report.html").read_text()


def test_mcap_has_every_channel_decodable_images_and_the_frames(real_run):
    _, out, data = real_run
    channels = mcap_channels(out / "run.mcap")
    interval = data["record"]["interval"]
    for inst, spec in data["instance"].items():
        assert f"/{inst}" in channels, inst
        # one message per recording interval, or per step of a slower instance
        assert len(channels[f"/{inst}"]) >= round(REAL_STOP_S / max(interval, spec["step"])), inst
    for spec in data["images"]:
        images = channels.get(f"/{spec['instance']}/image", [])
        assert len(images) >= REAL_STOP_S / 0.2, spec["instance"]  # 5 Hz cameras
        for msg in images[:: max(1, len(images) // 4)]:
            img = decode_image(msg)
            assert img.shape[:2] == (1024, 1024) and msg.frame_id == spec["frame_id"]
            assert msg.format == "jpeg" and msg.data[:2] == b"\xff\xd8"  # raw JPEG, not base64
            assert img.std() > 1.0  # a scene, not a blank frame
    tf = channels["/tf"]
    assert {t["child"] for t in data["transforms"]} <= {t.child_frame_id for t in tf[0].transforms}
    # on the record grid, from the initial state on
    stamps = [m.transforms[0].timestamp for m in tf]
    assert [s.seconds * 10**9 + s.nanos for s in stamps[:3]] == [0, 10**8, 2 * 10**8]
    last = {t.child_frame_id: t for t in tf[-1].transforms}
    q = last["C"].rotation
    assert np.linalg.norm([q.w, q.x, q.y, q.z]) == pytest.approx(1.0, abs=1e-9)
    # the frames are the plant's truth: E and C about an arm's length apart
    e, c = last["E"].translation, last["C"].translation
    assert 0.5 < np.linalg.norm([getattr(e, k) - getattr(c, k) for k in "xyz"]) < 2.5


def test_report_renders_with_its_plots(real_run):
    _, out, data = real_run
    report = parse_report(out / "report.html")
    # the plots, then the scene section's pictures (6 camera frames, a 3-D
    # snapshot, an animation: tests/foxglove/test_report_media.py)
    assert len(report.images) == len(data["plots"]) + 8
    for src in report.images[:len(data["plots"])]:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    for spec in data["plots"]:
        assert (out / "plots" / f"{spec['name']}.png").stat().st_size > 1000
    assert report.rows.count("pass") == len(data["requirements"])


@pytest.mark.slow  # two more runs of every real unit: ~50 s
def test_same_seed_same_numbers_other_seed_other_noise(real_run, tmp_path):
    """Every noisy unit draws from its seed (derived from the scenario seed): a rerun
    is bit-identical, another scenario seed changes the sensor noise."""
    _, out, _ = real_run
    path = out.parent / "sc2_leo.toml"
    first = mcap_channels(out / "run.mcap")
    again = mcap_channels(_short_copy(path, tmp_path / "again", seed=None))
    other = mcap_channels(_short_copy(path, tmp_path / "other", seed=7))
    n = len(again["/nav"])
    assert [m["r_G_O_est"] for m in first["/nav"][:n]] == [m["r_G_O_est"] for m in again["/nav"]]
    assert [m["q_meas"] for m in first["/encoders"][:n]] == [m["q_meas"] for m in again["/encoders"]]
    assert [m["w_meas_C"] for m in first["/imu"][:n]] != [m["w_meas_C"] for m in other["/imu"][:n]]


def _short_copy(path, out, seed):
    """The same scenario for 1 s (a prefix of the 4 s run), optionally another seed."""
    run(path, out, overrides={"stop_time": 1.0, "seed": seed})
    return out / "run.mcap"


def test_compressed_capture_and_phase_b_end_to_end(capture_run):
    summary, _, _ = capture_run
    _all_pass(summary)
    m = summary["metrics"]
    assert summary["captured"] is True
    assert m["capture_time_s"] == pytest.approx(T_GRASP_S, abs=0.11)
    assert m["phase_b_joint_err_final_rad"] < 1e-3
    assert m["joint_torque_cmd_max_B_Nm"] < 10.0
