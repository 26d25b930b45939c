"""Renderer: determinism, sensor noise, visibility and painter's order."""
import threading
from dataclasses import replace

import numpy as np
import pytest

from proxops.units.camera import markers as mk, render as rd, testing
from proxops.units.camera.tests import scenario_configs as cameras
from proxops.units.camera.model import CameraModel


@pytest.fixture(scope="module")
def model():
    return CameraModel(cameras.sc2_body())


def _view(model, camera_T, look_T=(0.0, 0.0, 0.0)):
    return model.view(testing.poses_for(model, np.asarray(camera_T, float), np.asarray(look_T, float)))


def test_same_seed_same_bits_other_seed_other_noise(model):
    view = _view(model, [-2.5, 0.1, 0.0])
    a = model.renderer.render(view, t_ns=200_000_000, seed=5)
    b = model.renderer.render(view, t_ns=200_000_000, seed=5)
    c = model.renderer.render(view, t_ns=200_000_000, seed=6)
    d = model.renderer.render(view, t_ns=400_000_000, seed=5)
    assert a.dtype == np.uint8 and a.shape == (1024, 1024)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c) and not np.array_equal(a, d)


def test_noise_drawn_ahead_in_a_worker_thread_is_the_frames_own(model):
    """The read noise a worker thread draws one frame ahead is bit for bit the
    noise the frame would draw itself; a wrong guess of the image time is
    discarded and changes nothing."""
    view = _view(model, [-2.5, 0.1, 0.0])
    alone = model.renderer.render(view, t_ns=200_000_000, seed=5)
    noise = model.renderer.read_noise
    model.renderer.prefetch_noise(200_000_000, 5)
    worker = noise._pending[1]
    ahead = model.renderer.render(view, t_ns=200_000_000, seed=5)
    assert noise._pending is None and worker._thread.ident != threading.get_ident()
    assert np.array_equal(worker.result(), noise.draw(200_000_000, 5))
    model.renderer.prefetch_noise(400_000_000, 5)  # another frame comes instead
    wrong_guess = model.renderer.render(view, t_ns=200_000_000, seed=5)
    assert np.array_equal(alone, ahead) and np.array_equal(alone, wrong_guess)
    assert not np.array_equal(alone, model.renderer.render(view, t_ns=400_000_000, seed=5))


def test_read_noise_has_the_configured_sigma(model):
    view = _view(model, [-2.5, 0.0, 0.0])
    clean = model.renderer.render_clean(view).astype(float)
    noisy = model.renderer.render(view, 0, seed=1).astype(float)
    unsaturated = (clean > 20) & (clean < 235)
    sigma = np.std((noisy - clean)[unsaturated])
    assert abs(sigma - model.cfg.optics.read_noise_dn) < 0.1 * model.cfg.optics.read_noise_dn


def test_empty_sky_when_target_behind_camera(model):
    view = _view(model, [-2.5, 0.0, 0.0], look_T=[-5.0, 0.0, 0.0])
    assert model.renderer.render_clean(view).max() == 0


def test_only_front_faces_are_drawn(model):
    """From -x_T on the axis only the -x_T face is visible: the image of the
    bus is the projected -x_T square (back faces culled, no bleed)."""
    bus = cameras.sc2_body().geometry.bus_size_m
    bare = CameraModel(cameras.sc2_body(geometry=mk.TargetGeometry(bus, np.zeros(2), 0.0)))
    view = _view(bare, [-3.0, 0.0, 0.0])
    img = bare.renderer.render_clean(view)
    face = bare.renderer.faces["-x"]
    px = bare.renderer.camera.project(view.to_S(face.corners_T()))
    lo, hi = px.min(axis=0), px.max(axis=0)
    ys, xs = np.nonzero(img > 0)
    assert xs.min() >= lo[0] - 1 and xs.max() <= hi[0] + 1
    assert ys.min() >= lo[1] - 1 and ys.max() <= hi[1] + 1
    assert (img > 0).sum() > 0.95 * np.prod(hi - lo)


def test_panel_hides_the_bus_behind_it(model):
    """Painter's order by the separating plane: from (0, 4, 1) T the +y panel
    lies in front of the lower +y face."""
    camera_T = np.array([0.0, 4.0, 1.0])
    hidden_T = np.array([0.0, 0.5, -0.4])
    view = _view(model, camera_T, look_T=hidden_T)
    img = model.renderer.render_clean(view)
    u, v = np.round(model.renderer.camera.project(view.to_S(hidden_T[None, :]))[0]).astype(int)
    seen = img[v, u]
    panel = model.renderer.panels[0]
    panel_side = panel.n_T @ (camera_T - panel.centre_T) >= 0
    albedo = rd.ALBEDO_CELLS if panel_side else rd.ALBEDO_PANEL_BACK
    n_seen = panel.n_T if panel_side else -panel.n_T
    expected_panel = albedo * model.renderer._shade(n_seen, view) * model.cfg.optics.full_sun_dn
    expected_bus = rd.ALBEDO_BUS * model.renderer._shade(np.array([0.0, 1.0, 0.0]), view) * model.cfg.optics.full_sun_dn
    assert abs(seen - expected_panel) <= 1.5 and abs(expected_panel - expected_bus) > 5


def test_lens_distortion_moves_features_outward():
    cfg = cameras.sc2_body(camera=rd.PinholeCamera(dist_coeffs=np.array([0.1, 0.0, 0.0, 0.0, 0.0])))
    distorted, ideal = CameraModel(cfg), CameraModel(cameras.sc2_body())
    view = _view(ideal, [-2.0, 0.0, 0.0], look_T=[-0.5, 0.35, 0.35])
    a = ideal.renderer.render_clean(view) > 50
    b = distorted.renderer.render_clean(view) > 50
    assert a.sum() != b.sum()


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="fov_x_rad"):
        rd.PinholeCamera(fov_x_rad=4.0)
    with pytest.raises(ValueError, match="bus_size_m"):
        mk.TargetGeometry(bus_size_m=np.array([1.0, -1.0, 1.0]), panel_size_m=np.zeros(2), beam_length_m=0.0)


def _layout(name: str, **changes) -> mk.MarkerLayout:
    """The scenario's layout of camera ``name`` with fields replaced."""
    return replace(cameras.config(name).markers, **changes)


@pytest.mark.parametrize("changes, parameter, words", [
    ({"kind": "qr"}, "marker_kind", "aruco"),
    ({"count": 11}, "marker_count", "1..10"),
    ({"count": 0}, "marker_count", "1..10"),
    ({"ab_m": np.zeros(7)}, "marker_ab_m", "20 finite numbers"),
    ({"size_m": np.full(10, np.nan)}, "marker_size_m", "finite"),
    ({"size_m": np.r_[0.2, 0.2, 0.0, np.full(7, 0.1)]}, "marker_size_m", "row 3"),
    ({"n_T": np.tile([-1.0, 0.0, 0.0], 10) + np.r_[0.0, 0.0, 0.0, 0.0, 0.1, 0.0, np.zeros(24)]},
     "marker_n_T", "row 2"),
    ({"ids": np.r_[0, 1, 2, 3, 3, np.zeros(5)]}, "marker_id", "distinct"),
    ({"ids": np.r_[0, 1, 2, 3, 50, np.zeros(5)]}, "marker_id", "0..49"),
    ({"plate_m": np.array([0.0, 0.0, -0.1])}, "marker_plate_m", ">= 0"),
])
def test_malformed_layout_is_refused_naming_the_parameter(changes, parameter, words):
    with pytest.raises(ValueError) as err:
        _layout("sc2_body", **changes)
    message = str(err.value)
    assert message.startswith(parameter + ":") and words in message and "\n" not in message


def test_scenario_layouts_are_the_paper_features():
    """Each paper camera's layout, read from its scenario file, is what paper §4
    describes, checked on the built features in T (not on the table's numbers)."""
    sc2 = cameras.sc2_body()
    ms = sc2.markers.marker_set(sc2.geometry)
    assert ms.kind == mk.ARUCO and sorted(m.marker_id for m in ms.aruco) == [0, 1, 2, 3, 4]
    half = 0.5 * sc2.geometry.bus_size_m
    for m in ms.aruco:
        side = np.ptp(m.corners_T, axis=0)  # the square's extent: 0 along the face normal
        axis = int(np.argmin(side))
        assert np.all(np.abs(m.corners_T[:, axis]) == half[axis])  # on a bus face
        assert sorted(side)[1:] == pytest.approx([m.size_m, m.size_m], abs=1e-15)
    assert sorted({m.face for m in ms.aruco if m.size_m == 0.2}) == ["+x", "+z", "-x", "-z"]
    arm = cameras.sc2_arm().markers  # one layout, both cameras
    assert all(np.array_equal(getattr(arm, f), getattr(sc2.markers, f)) for f in vars(arm))
    sc1 = cameras.sc1_body()
    retro = sc1.markers.marker_set(sc1.geometry)
    pts = retro.points_T()
    face_x = -0.5 * sc1.geometry.bus_size_m[0]
    assert retro.kind == mk.REFLECTOR and len(pts) == 10
    assert np.sum(pts[:, 0] == face_x) == 9 and np.sum(pts[:, 0] == face_x - 0.25) == 1  # one on a post
    assert np.all(np.abs(pts[:, 1:]) <= 0.4)
    sc1a = cameras.sc1_arm()
    circles = sc1a.markers.marker_set(sc1a.geometry)
    assert circles.kind == mk.CIRCLE and [p.radius_m for p in circles.points] == [0.010, 0.015, 0.020]
    (face, plate), = circles.plates
    centre = plate.mean(axis=0)
    assert face == "-x" and centre[1:] == pytest.approx(sc1a.r_G_T[1:] + [0.12, 0.0], abs=1e-15)
    for p in circles.points:  # inside the plate
        assert np.all(np.abs(p.centre_T[1:] - centre[1:]) + p.radius_m < np.ptp(plate[:, 1:], axis=0) / 2)


def test_small_marker_sits_beside_the_grapple_and_clear_of_the_big_one():
    cfg = cameras.sc2_body()  # a 1 m bus: the -x face at x_T = -0.5 m
    ms = cfg.markers.marker_set(cfg.geometry)
    small = [m for m in ms.aruco if m.marker_id == 4][0]
    big = [m for m in ms.aruco if m.marker_id == 0][0]
    # quiet zones do not overlap (-x face: in-plane coordinates are z_T, y_T)
    lo_s, hi_s = small.quiet_T[:, 1:].min(axis=0), small.quiet_T[:, 1:].max(axis=0)
    lo_b, hi_b = big.quiet_T[:, 1:].min(axis=0), big.quiet_T[:, 1:].max(axis=0)
    assert np.any(lo_s >= hi_b - 1e-12) or np.any(hi_s <= lo_b + 1e-12)
    assert np.all(small.corners_T[:, 0] == -0.5)  # on the -x face
    assert np.linalg.norm(small.corners_T.mean(axis=0)[1:] - cfg.r_G_T[1:]) < 0.2
