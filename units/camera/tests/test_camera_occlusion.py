"""Self-occlusion by the chaser's arm (occlusion.py) against closed-form geometry."""
import numpy as np
import pytest

from proxops.units.camera import occlusion as oc, render as rd, testing
from proxops.units.camera.model import CameraModel
from proxops.units.camera.occlusion import ArmOcclusion
from proxops.units.camera.tests import scenario_configs as cameras
from proxops.units.common import quaternion as quat

MARKER_S = np.array([[0.0, 0.0, 2.0]])  # a marker point 2 m down the boresight


def _link_across(offset_y_m, radius_m=0.05, z_m=1.0):
    """A link along x_S half way to the marker, offset_y to the side of the
    line of sight: the distance between the two is |offset_y|."""
    return ((np.array([-0.3, offset_y_m, z_m]), np.array([0.3, offset_y_m, z_m]), radius_m),)


@pytest.mark.parametrize("offset_m, blocked", [(0.0, True), (0.04, True), (-0.049, True), (0.051, False),
                                               (0.3, False)])
def test_a_link_between_camera_and_marker_blocks_it_until_moved_aside(offset_m, blocked):
    assert oc.sight_blocked(MARKER_S, _link_across(offset_m))[0] == blocked


def test_a_link_behind_the_marker_or_short_of_the_sight_line_does_not_block():
    assert not oc.sight_blocked(MARKER_S, _link_across(0.0, z_m=2.2))[0]  # beyond the marker
    # a link ending 0.2 m beside the line of sight: its round end reaches only r
    short = ((np.array([0.2, 0.0, 1.0]), np.array([0.5, 0.0, 1.0]), 0.15),)
    assert not oc.sight_blocked(MARKER_S, short)[0]
    assert oc.sight_blocked(MARKER_S, ((short[0][0], short[0][1], 0.21),))[0]


def test_segment_distance_matches_dense_sampling():
    """Closed form against the minimum over 4001 points along the first segment
    of each point's exact distance to the second."""
    rng = np.random.default_rng(3)
    ends = rng.normal(size=(50, 3))
    s = np.linspace(0.0, 1.0, 4001)
    for _ in range(20):
        a, b = rng.normal(size=3), rng.normal(size=3)
        closed = oc._segment_distances(ends, a, b)
        for end, d in zip(ends, closed):
            pts = np.outer(s, end)
            t = np.clip((pts - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
            brute = np.min(np.linalg.norm(pts - (a + np.outer(t, b - a)), axis=1))
            assert d <= brute + 1e-12 and brute - d <= 0.5 / 4000 * np.linalg.norm(end)  # half a sample


def test_quad_samples_cover_the_quad_at_the_step():
    quad = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.3, 0.3, 0.0], [0.0, 0.3, 0.0]])
    pts = oc.quad_samples(quad, 0.05)
    assert len(pts) == 7 * 7
    assert np.allclose(pts.min(axis=0), 0.0) and np.allclose(pts.max(axis=0), [0.3, 0.3, 0.0])


def _sc2_face_view(model):
    p = testing.poses_for(model, np.array([-1.85, 0.0, 0.0]), np.array([0.0, 0.0, 0.0]))
    return p, model.view(p)


def test_a_link_across_the_big_marker_hides_it_alone():
    """SC2 body camera 1.35 m from the -x_T face: a 5 cm link half way, across
    the 20 cm marker (id 0 at the face centre), hides that marker and not the
    5 cm one beside the grapple; moved 0.3 m aside it hides neither."""
    model = CameraModel(cameras.sc2_body())
    _, view = _sc2_face_view(model)
    centre_S = view.to_S(np.array([[-0.5, 0.0, 0.0]]))[0]
    across = ((0.5 * centre_S + [0.0, -0.3, 0.0], 0.5 * centre_S + [0.0, 0.3, 0.0], 0.05),)
    aside = tuple((a + [0.3, 0.0, 0.0], b + [0.3, 0.0, 0.0], r) for a, b, r in across)
    facing = [m for m in model.marker_set.aruco if m.face == "-x"]  # the others face away
    assert {m.marker_id for m in facing} == {0, 4}
    assert oc.hidden_markers(facing, view.to_S, across) == {0}
    assert oc.hidden_markers(facing, view.to_S, aside) == frozenset()


def test_a_hidden_marker_is_not_used_even_where_the_image_shows_part_of_it():
    """Through the model: with the arm's links in view the fix uses only the
    markers no link cuts (hidden markers are dropped after detection)."""
    model = CameraModel(cameras.sc2_body())
    p, view = _sc2_face_view(model)
    image, m_all = model.capture(0.0, p)
    assert m_all.valid and m_all.n_markers == 2
    m_hidden = model.pipeline.measure(image, None, hidden=frozenset({0}))
    assert m_hidden.n_markers <= 1


SC2_Q0 = np.array([0.0, -1.3246, 0.0, 2.6491, 0.0, -1.3246, 0.0])  # sc2_leo.toml plant q0 (rad)


def test_sc2_start_the_gripper_hides_the_big_marker_from_the_body_camera_only():
    """The SC2 start (sc2_leo.toml: chaser 2.5 m behind the target, the arm's
    q0): the arm points at the grapple on the 20 cm marker, so the body camera
    sees the gripper end-on in front of that marker; the arm camera, beside the
    last link, looks past it (that link is nearer than the near plane)."""
    from proxops.units.camera.geometry import Poses
    from proxops.units.common import arm_model
    arm = dict(lengths_m=np.array([0.19, 0.8, 0.8, 0.21, 0.16]), r_A0_C=np.array([0.65, 0.0, 0.0]),
               q_C_A0=quat.from_axis_angle([0, 1, 0], np.pi / 2), link_radius_m=0.05)
    facing = None
    for config, host_is_ee, expected in ((cameras.sc2_body, False, {0}), (cameras.sc2_arm, True, set())):
        model = CameraModel(config(arm=ArmOcclusion(**arm, host_is_ee=host_is_ee)))
        r_C_O, q_O_C = np.array([-2.5, 0.0, 0.0]), quat.IDENTITY.copy()
        if host_is_ee:
            r_B_O, q_O_B = arm_model.end_effector_O(model.cfg.arm._arm(), r_C_O, q_O_C, SC2_Q0)
        else:
            r_B_O, q_O_B = r_C_O, q_O_C
        view = model.view(Poses(r_B_O, q_O_B, np.zeros(3), quat.IDENTITY.copy(), SC2_Q0))
        facing = [m for m in model.marker_set.aruco if m.face == "-x"]
        assert oc.hidden_markers(facing, view.to_S, view.capsules_S) == expected


def test_through_the_image_a_link_across_the_big_marker_covers_its_pixels():
    """The rendered frame: a link of 6 cm radius half way to the 20 cm marker
    subtends 2 x 0.06 m x 2 = 24 cm at the marker's range, so its silhouette
    (by the pinhole formula, half-width f r / z_link) covers the whole marker. Inside
    the marker's square, the frame with the link holds only the arm's grey (no
    black and white cells), the detector no longer finds that id there, and
    the occlusion model says the same."""
    model = CameraModel(cameras.sc2_body())
    _, view = _sc2_face_view(model)
    big = next(m for m in model.marker_set.aruco if m.marker_id == 0)
    centre_S = view.to_S(np.array([[-0.5, 0.0, 0.0]]))[0]
    z_link = 0.5 * centre_S[2]
    link = ((0.5 * centre_S + [0.0, -0.4, 0.0], 0.5 * centre_S + [0.0, 0.4, 0.0], 0.06),)
    cam = model.renderer.camera
    square_px = cam.project(view.to_S(big.corners_T))
    half_width_px = cam.focal_px * 0.06 / z_link
    v_link = cam.project(0.5 * centre_S[None, :])[0, 1]
    # the band of the link's silhouette contains the marker's square (a pixel
    # of margin for the anti-aliased edges)
    assert v_link - half_width_px + 1 < square_px[:, 1].min() and square_px[:, 1].max() < v_link + half_width_px - 1
    x0, y0 = np.ceil(square_px.min(axis=0)).astype(int) + 1
    x1, y1 = np.floor(square_px.max(axis=0)).astype(int) - 1
    bare = model.renderer.render_clean(view)
    covered = model.renderer.render_clean(rd.View(view.R_S_T, view.r_T_S, view.sun_T, view.sunlit, link))
    inside_bare, inside_covered = bare[y0:y1, x0:x1], covered[y0:y1, x0:x1]
    assert int(inside_bare.max()) - int(inside_bare.min()) > 100  # black and white cells
    assert inside_covered.min() == inside_covered.max()  # one grey: the link
    assert 0 in model.pipeline.features(bare) and 0 not in model.pipeline.features(covered)
    assert oc.hidden_markers([big], view.to_S, link) == {0}
