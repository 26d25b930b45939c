"""The camera's speed-ups leave every pixel as it was: each shortcut against
the plain computation it replaces."""
import numpy as np
import pytest

from proxops.units.camera import render as rd
from proxops.units.camera.model import CameraModel
from proxops.units.camera.tests import scenario_configs as cameras
from proxops.units.common.frames import R_EARTH


def _inset_by_lines(px, d):
    """Oracle: each vertex as the intersection of its two offset edge lines,
    one vertex at a time (Cramer's rule), no collapse checks."""
    p = np.asarray(px, float)
    n = len(p)
    area2 = sum(p[i, 0] * p[(i + 1) % n, 1] - p[(i + 1) % n, 0] * p[i, 1] for i in range(n))
    sign = 1.0 if area2 > 0 else -1.0
    lines = []
    for i in range(n):
        e = p[(i + 1) % n] - p[i]
        normal = sign * np.array([-e[1], e[0]]) / np.hypot(*e)
        lines.append((p[i] + d * normal, e))
    out = []
    for i in range(n):
        (q0, e0), (q1, e1) = lines[i - 1], lines[i]
        A = np.array([[e0[0], -e1[0]], [e0[1], -e1[1]]])
        s, _ = np.linalg.solve(A, q1 - q0)
        out.append(q0 + s * e0)
    return np.array(out)


def test_inset_matches_edge_line_intersections():
    rng = np.random.default_rng(5)
    for _ in range(200):
        n = int(rng.choice([3, 4, 7, 64]))
        a = np.sort(rng.uniform(0.0, 2.0 * np.pi, n))
        r = rng.uniform(5.0, 300.0)
        poly = np.column_stack((500 + r * np.cos(a), 500 + r * rng.uniform(0.2, 1.0) * np.sin(a)))
        if rng.uniform() < 0.5:
            poly = poly[::-1]  # either winding
        got = rd.inset_convex(poly, 0.75)
        if got is not None:
            assert np.allclose(got, _inset_by_lines(poly, 0.75), rtol=0.0, atol=1e-6)
    # collapses: thinner than twice the inset, and a repeated vertex is dropped
    assert rd.inset_convex(np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 1.0], [0.0, 1.0]]), 0.75) is None
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    assert np.allclose(rd.inset_convex(square, 1.0), [[1.0, 1.0], [9.0, 1.0], [9.0, 9.0], [1.0, 9.0]])


def test_earth_skipped_only_where_the_full_test_paints_nothing(monkeypatch):
    """The coarse-grid shortcut against the full-frame resize and test, for the
    Earth's centre from filling the view to just outside its corners and edges
    (the SC2 body camera's case: the cone test says in view, no pixel is)."""
    model = CameraModel(cameras.sc2_body())
    ren = model.renderer
    cam = model.cfg.camera
    radius = float(np.arcsin(R_EARTH / (R_EARTH + 1210e3)))
    painted = cone_only = 0
    for depression in np.deg2rad([40.0, 70.0, 80.0, 85.0, 88.0, 89.5, 90.0, 90.5]):
        for azimuth in np.deg2rad([0.0, 30.0, 45.0, 90.0, 135.0]):
            c = np.array([np.sin(depression) * np.cos(azimuth), np.sin(depression) * np.sin(azimuth),
                          np.cos(depression)])
            earth = rd.EarthView(c, radius, 0.3)
            fast = np.zeros((cam.height_px, cam.width_px), np.uint8)
            ren._draw_earth(fast, earth)
            with monkeypatch.context() as m:
                m.setattr(rd, "_EARTH_SKIP_MARGIN", np.inf)  # never skip
                full = np.zeros_like(fast)
                ren._draw_earth(full, earth)
            assert np.array_equal(fast, full)
            painted += bool(full.any())
            cone_only += (not full.any()) and c[2] >= np.cos(radius + ren._half_diag_fov)
    assert painted >= 10 and cone_only >= 4  # both sides of the shortcut were taken


def _frames(pipelined: bool, latency_s: float, n: int = 8):
    """n frames 0.2 s apart of a target turning about y_T, blur on (the
    previous view) and tracking on (the last fix seeds the next frame)."""
    from dataclasses import replace
    from proxops.units.camera import testing
    from proxops.units.common import quaternion as quat
    base = cameras.sc2_body()
    model = CameraModel(replace(base, latency_s=latency_s, pipelined=pipelined,
                                optics=replace(base.optics, exposure_s=0.005)))
    outs, in_flight = [], []
    for k in range(n):
        t = 0.2 * k
        p = testing.poses_for(model, np.array([-1.85, 0.02 * k, 0.0]), np.zeros(3),
                              q_O_T=quat.from_axis_angle([0, 1, 0], 0.05 * k))
        outs.append(model.step(t, p, t + 0.2))
        in_flight.append(model._in_flight is not None)
        if k == n // 2:
            outs.append(model.publish(t + 0.2 + latency_s))  # a publish that must collect the frame
    model.close()
    return outs, in_flight


@pytest.mark.parametrize("latency_s", [0.3, 0.4, 0.6])
def test_frames_in_a_worker_thread_give_the_numbers_of_the_stepping_thread(latency_s):
    threaded, in_flight = _frames(True, latency_s)
    plain, none_in_flight = _frames(False, latency_s)
    assert all(in_flight) and not any(none_in_flight)  # the worker path was taken
    assert len(threaded) == len(plain)
    for a, b in zip(threaded, plain):
        assert a.keys() == b.keys()
        for key in a:
            assert np.array_equal(np.asarray(a[key]), np.asarray(b[key])), key
    assert sum(bool(o["valid"]) for o in plain) >= 4  # fixes were published, not only invalid outputs


def test_a_result_due_within_the_step_is_computed_there():
    _, in_flight = _frames(True, 0.2)
    assert not any(in_flight)
