"""Realism parameters of the camera: mounting error, outage, frame clock, the
sun seen from the reference orbit with the plant's Earth shadow."""
import numpy as np
import pytest

from proxops.units.camera import testing
from proxops.units.camera.tests import scenario_configs as cameras
from proxops.units.camera.model import CameraModel, SunModel
from proxops.units.common import quaternion as quat
from proxops.units.common.frames import R_EARTH, CircularOrbit

LEO = CircularOrbit(R_EARTH + 1210e3, np.deg2rad(88.0))


def _poses(model):
    return testing.poses_for(model, np.array([-2.0, 0.05, 0.02]), np.zeros(3),
                             q_O_T=quat.from_axis_angle([0, 1, 0], 0.3))


def test_mounting_error_turns_the_measurement_by_the_error():
    """The host is placed for the nominal mount; the camera is turned by 5.7 deg
    about y_S: the measured attitude is off the nominal truth by that much and
    agrees with the truth of the true mount."""
    nominal = CameraModel(cameras.sc2_body())
    turned = CameraModel(cameras.sc2_body(mount_error_rotvec_rad=np.array([0.0, 0.1, 0.0]),
                                          mount_error_r_m=np.array([0.01, 0.0, 0.0])))
    p = _poses(nominal)
    out = turned.step(0.0, p, 0.2)
    assert out["valid"]
    _, q_nom = nominal.true_feature_pose(p)
    r_true, q_true = turned.true_feature_pose(p)
    assert quat.angle_between(out["q_S_F"], q_nom) == pytest.approx(0.1, abs=0.025)
    assert quat.angle_between(out["q_S_F"], q_true) < 0.025
    assert np.linalg.norm(out["r_F_S"] - r_true) < 0.01


def test_outage_loses_frames_in_the_window_only():
    model = CameraModel(cameras.sc2_body(outage_start_s=0.4, outage_end_s=0.8))
    p = _poses(model)
    valid = [model.step(0.2 * k, p, 0.2 * (k + 1))["valid"] for k in range(6)]
    assert valid == [True, True, False, False, True, True]


def test_sun_turns_with_the_orbit_and_sets_in_the_shadow():
    sun = SunModel(np.array([1.0, 0.0, 0.0]), LEO)
    s0, lit0 = sun.sun_O(0.0, np.zeros(3))
    # at t = 0 the orbit is over the subsolar point: the sun at the zenith (-z_O)
    assert np.allclose(s0, [0.0, 0.0, -1.0], atol=1e-12) and lit0
    t = 60.0
    s1, _ = sun.sun_O(t, np.zeros(3))
    assert np.degrees(np.arccos(s0 @ s1)) == pytest.approx(np.degrees(LEO.mean_motion_rad_s * t), rel=1e-9)
    # half an orbit later: behind the Earth, inside the cylinder
    assert not sun.sun_O(0.5 * LEO.period_s, np.zeros(3))[1]
    # shadow entry where the plant puts it: behind the Earth with |r_perp| =
    # r sin(u) = R_E (the sun lies in this orbit's plane), u = 180 deg - asin(R_E / r)
    u_entry = np.pi - np.arcsin(R_EARTH / LEO.radius_m)
    n = LEO.mean_motion_rad_s
    assert sun.sun_O((u_entry - 1e-4) / n, np.zeros(3))[1]
    assert not sun.sun_O((u_entry + 1e-4) / n, np.zeros(3))[1]


def test_the_plants_sun_replaces_the_fixed_direction():
    """Given the plant's r_sun_I (any distance), the camera lights and shades
    with its direction, exactly as with sun_dir_I set to it; the port's zero
    start value means none (ports.poses)."""
    from proxops.units.camera.ports import poses as poses_from_ports
    r_sun_I = 1.47e11 * np.array([0.17, -0.90, -0.39]) / np.linalg.norm([0.17, -0.90, -0.39])
    fixed = SunModel(r_sun_I / np.linalg.norm(r_sun_I), LEO)
    other = SunModel(np.array([1.0, 0.0, 0.0]), LEO)
    for t in (0.0, 1000.0, 0.5 * LEO.period_s):
        s, lit = other.sun_O(t, np.zeros(3), r_sun_I)
        s_ref, lit_ref = fixed.sun_O(t, np.zeros(3))
        np.testing.assert_allclose(s, s_ref, rtol=0, atol=1e-15)
        assert lit == lit_ref
    assert not np.allclose(other.sun_O(0.0, np.zeros(3))[0], fixed.sun_O(0.0, np.zeros(3))[0])
    u = {"r_B_O": np.zeros(3), "q_O_B": [1.0, 0, 0, 0], "r_T_O": np.ones(3), "q_O_T": [1.0, 0, 0, 0]}
    assert poses_from_ports({**u, "r_sun_I": np.zeros(3)}).r_sun_I is None
    np.testing.assert_array_equal(poses_from_ports({**u, "r_sun_I": r_sun_I}).r_sun_I, r_sun_I)


def test_eclipse_darkens_the_frame_and_loses_the_aruco_fix():
    lit = CameraModel(cameras.sc2_body(sun=SunModel(np.array([1.0, 0.0, 0.0]), LEO)))
    dark = CameraModel(cameras.sc2_body(sun=SunModel(np.array([-1.0, 0.0, 0.0]), LEO)))
    p = _poses(lit)
    img_lit, m_lit = lit.capture(0.0, p)
    img_dark, m_dark = dark.capture(0.0, p)
    assert m_lit.valid and not m_dark.valid
    assert img_dark.mean() < 0.2 * img_lit.mean()


def test_frame_clock_takes_images_at_its_own_period():
    from proxops.units.camera.slave import CameraSlave  # noqa: F401 (the FMU path is tested in test_camera_fmu)
    model = CameraModel(cameras.sc2_body(latency_s=0.1))
    p = _poses(model)
    # what the slave does with frame_period = 0.2 at a 0.05 s step: images at 0, 0.2, ...
    out, next_t = [], 0.0
    for k in range(9):
        t = 0.05 * k
        if t >= next_t - 1e-9:
            out.append(model.step(t, p, t + 0.05))
            next_t += 0.2
        else:
            out.append(model.publish(t + 0.05))
    # image at 0 published at the first point >= 0.1 (t_out = 0.1), not a frame later
    assert [o["t_image"] for o in out] == [-1.0, 0.0, 0.0, 0.0, 0.0, 0.2, 0.2, 0.2, 0.2]


def test_line_kernel_blur_matches_the_subframe_average():
    """Camera and target crossing each other at 2 m/s, 50 ms exposure: 0.1 m at
    ~1.9 m under a 1098 px focal length, ~58 px of smear:
    the one-render line-kernel blur agrees with 16 averaged sub-frames (which are themselves 4 px apart)."""
    from proxops.units.camera import render as rd
    images = {}
    for n in (1, 16):
        model = CameraModel(cameras.sc2_body(optics=rd.Optics(exposure_s=0.05, blur_subframes=n, read_noise_dn=0.0)))
        for k, y in enumerate([0.0, 0.2]):
            p = testing.poses_for(model, np.array([-2.0, y, 0.0]), np.array([0.0, y, 0.0]))
            p = p.__class__(p.r_B_O, p.q_O_B, np.array([0.0, -y, 0.0]), p.q_O_T)
            img, _ = model.capture(0.2 * k, p)
        images[n] = img.astype(float)
        if n == 1:
            assert 50.0 < model.renderer.last_smear_px < 65.0
    sharp = CameraModel(cameras.sc2_body(optics=rd.Optics(read_noise_dn=0.0))).renderer.render_clean(
        CameraModel(cameras.sc2_body()).view(p))
    # the corners span 1.5-2.5 m in depth (44-73 px of smear) where the kernel
    # uses their mean: measured 0.94 DN mean difference against 3.7 DN of blur
    diff = np.abs(images[1] - images[16]).mean()
    assert diff < 0.3 * np.abs(images[16] - sharp).mean()


SC2_Q0 = np.array([0.0, -1.3246, 0.0, 2.6491, 0.0, -1.3246, 0.0])  # sc2_leo.toml plant q0


def _arm(host_is_ee=False):
    from proxops.units.camera.model import ArmOcclusion
    return ArmOcclusion(np.array([0.19, 0.8, 0.8, 0.21, 0.16]), np.array([0.65, 0.0, 0.0]),
                        quat.from_axis_angle([0, 1, 0], np.pi / 2), 0.05, host_is_ee=host_is_ee)


def test_arm_capsules_follow_the_shared_kinematics():
    from proxops.units.common import arm_model
    arm = _arm()
    model = CameraModel(cameras.sc2_body(arm=arm))
    caps = arm.capsules_S(SC2_Q0, model.r_S_B_true, model.R_B_S)
    r_E_C, _ = arm_model.end_effector_C(arm._arm(), SC2_Q0)
    assert np.allclose(caps[-1][1], model.R_B_S.T @ (r_E_C - model.r_S_B_true), atol=1e-12)
    # seen from E the end-effector is at the origin of E
    ee = _arm(host_is_ee=True)
    caps_E = ee.capsules_S(SC2_Q0, np.zeros(3), np.eye(3))
    assert np.allclose(caps_E[-1][1], 0.0, atol=1e-12)


def test_the_arm_hides_the_markers_behind_it():
    """SC2 start (sc2_leo.toml): the gripper 0.3 m short of the grapple, in front
    of the 20 cm marker as the body camera sees it: the arm is drawn over the
    target, and a link right across the marker loses the fix."""
    from proxops.units.camera import render as rd
    model = CameraModel(cameras.sc2_body(arm=_arm()))
    p = _poses(model)
    p = p.__class__(p.r_B_O, p.q_O_B, p.r_T_O, p.q_O_T, SC2_Q0)
    img_arm, _ = model.capture(0.0, p)
    img_bare, m_bare = CameraModel(cameras.sc2_body()).capture(0.0, p)
    assert m_bare.valid and np.mean(img_arm != img_bare) > 0.01
    view = model.view(p)
    r_marker_S = view.to_S(np.array([[-0.5, 0.0, 0.0]]))[0]  # centre of the -x_T face
    across = rd.View(view.R_S_T, view.r_T_S, view.sun_T, capsules_S=(
        (r_marker_S + [-0.3, 0.0, -0.2], r_marker_S + [0.3, 0.0, -0.2], 0.06),))
    hidden = model.pipeline.measure(model.renderer.render(across, 0, 0))
    assert not hidden.valid or hidden.n_markers < m_bare.n_markers


def test_earth_fills_the_view_toward_nadir_only():
    from proxops.units.common.frames import R_EARTH
    R = R_EARTH + 1210e3
    model = CameraModel(cameras.sc2_body(earth_orbit_radius_m=R,
                                         optics=cameras.sc2_body().optics.__class__(sun_dir_O=[0.0, 0.0, -1.0])))
    def frame(boresight_O):
        z = np.asarray(boresight_O, float)
        x = np.cross([0.0, 1.0, 0.0], z) if abs(z[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
        x /= np.linalg.norm(x)
        R_O_S = np.column_stack((x, np.cross(z, x), z))
        R_O_B = R_O_S @ model.R_B_S.T
        return R_O_B
    from proxops.units.camera.geometry import Poses as P
    looks = {}
    for name, b in (("nadir", [0.0, 0.0, 1.0]), ("zenith", [0.0, 0.0, -1.0]), ("horizon", [1.0, 0.0, 0.0])):
        R_O_B = frame(b)
        poses = P(np.zeros(3), quat.from_dcm(R_O_B), -100.0 * np.asarray(b), quat.IDENTITY.copy())
        img, _ = model.capture(0.0, poses)
        looks[name] = img
    assert looks["nadir"].mean() > 50.0            # albedo 0.3 of 230 DN under a zenith sun
    assert looks["zenith"].mean() < 5.0
    # along the horizon the limb is 32.8 deg below it: outside the 25 deg half-field
    # vertically, so only the corners (half-diagonal 33.4 deg) may touch it
    assert looks["horizon"].mean() < 5.0


def test_earth_limb_on_the_coarse_grid_is_where_every_ray_puts_it():
    """The limb from the interpolated coarse grid against the exact per-pixel
    test: the limb height per column agrees to 2 px at worst, on 12 of 1024
    columns at all (measured: mean 0.016 px)."""
    import cv2
    from proxops.units.camera import render as rd
    from proxops.units.common.frames import R_EARTH
    model = CameraModel(cameras.sc2_body())
    ren = model.renderer
    cam = model.cfg.camera
    R = R_EARTH + 1210e3
    # Earth centre 80 deg below the boresight: the limb crosses the view
    c = np.array([0.0, np.sin(np.deg2rad(80.0)), np.cos(np.deg2rad(80.0))])
    earth = rd.EarthView(c, float(np.arcsin(R_EARTH / R)), 0.3)
    img = np.zeros((cam.height_px, cam.width_px), np.uint8)
    ren._draw_earth(img, earth)
    K = cam.K
    ys, xs = np.mgrid[0:cam.height_px, 0:cam.width_px].astype(float)
    rays = np.stack(((xs - K[0, 2]) / K[0, 0], (ys - K[1, 2]) / K[1, 1], np.ones_like(xs)), axis=-1)
    exact = (rays / np.linalg.norm(rays, axis=-1, keepdims=True)) @ c > np.cos(earth.angular_radius_rad)
    drawn = img > 0
    assert exact.any() and not exact.all()
    rows_exact, rows_drawn = exact.sum(axis=0), drawn.sum(axis=0)  # limb height per column
    d = np.abs(rows_exact - rows_drawn)
    assert d.max() <= 2 and d.mean() < 0.05


@pytest.fixture(scope="module")
def plant_lib():
    from proxops.units.plant.cmodel import load_library
    return load_library()


@pytest.mark.parametrize("azimuth_rad", [0.0, 2.2, 4.4])
def test_the_cameras_shadow_is_the_plants_at_the_plants_positions(plant_lib, azimuth_rad):
    """Oracle: the plant itself (its C model, the code of its FMU) with SRP on:
    its target gets no solar pressure exactly where its Earth shadow is. The
    target is put at the angle beta from the anti-Sun direction, 1e-4 rad
    (~ 500 m at 1210 km) inside or outside the cylinder's edge asin(R_E / r)
    -- a conical umbra would be ~ 18 km narrower there -- or just either side
    of the terminator plane, around the Sun line at three azimuths (polar
    reference orbits through that point; free space: no gravity, so the 0.01 s
    step moves it by 75 m). The camera's sun model, given the plant's r_sun_I
    and r_C_I, must call the target lit where the plant pushes it and dark
    where it does not, although its own circular orbit is elsewhere."""
    from proxops.units.plant.tests.scenario_plant import scenario_plant
    from proxops.units.plant.tests.test_environment import RIGID_TARGET
    jd = 2461041.5
    probe = scenario_plant(plant_lib, gravity=False, epoch_jd=jd)
    probe.initialize()
    s = probe.get("r_sun_I") / np.linalg.norm(probe.get("r_sun_I"))
    r = R_EARTH + probe.get("orbit_alt")
    e1 = np.cross(s, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e = np.cos(azimuth_rad) * e1 + np.sin(azimuth_rad) * np.cross(s, e1)
    edge = np.arcsin(R_EARTH / r)
    camera_sun = SunModel(np.array([1.0, 0.0, 0.0]), LEO)  # its own sun and orbit are not the plant's
    verdicts = {}
    for beta in (edge - 1e-4, edge + 1e-4, 0.5 * np.pi - 1e-3, 0.5 * np.pi + 1e-3, 0.3):
        u = -np.cos(beta) * s + np.sin(beta) * e
        where = dict(orbit_inc=0.5 * np.pi, orbit_raan=float(np.arctan2(u[1], u[0])),
                     orbit_u0=float(np.arctan2(u[2], np.hypot(u[0], u[1]))))
        plant = scenario_plant(plant_lib, gravity=False, **RIGID_TARGET, srp=True, epoch_jd=jd, h_int=0.01, **where)
        plant.initialize()
        cam = {k: plant.get(k) for k in ("r_sun_I", "r_C_I", "r_C_O", "r_T_O")}
        plant.step(0.01)
        plant_lit = bool(np.any(plant.get("v_T_O") != 0.0))
        _, lit = camera_sun.sun_O(0.0, cam["r_T_O"], cam["r_sun_I"], cam["r_C_I"], cam["r_C_O"])
        assert lit == plant_lit, f"beta = {beta:.6f} rad: camera lit {lit}, plant SRP on {plant_lit}"
        verdicts[beta] = lit
        _, own_lit = camera_sun.sun_O(0.0, cam["r_T_O"], cam["r_sun_I"])
        verdicts[("own", beta)] = own_lit
    # both sides of the edge were reached, and the camera's own orbit alone
    # would not have put the target where the plant has it
    assert verdicts[edge + 1e-4] and not verdicts[edge - 1e-4] and not verdicts[0.3]
    assert any(verdicts[("own", b)] != verdicts[b] for b in verdicts if not isinstance(b, tuple))


def test_the_plants_orbit_places_the_earth_and_the_sun_in_O():
    """Given r_C_I, O is the LVLH of that position (z_O nadir) and the Earth's
    centre is |r_C_I| below the host, whatever the camera's own orbit: the
    Earth view is the one the camera's own orbit gives when that orbit is put
    at the same place (the circular orbit through r_C_I, same plane);
    unconnected (ports: zero start value) the camera keeps its own orbit."""
    from proxops.units.camera.geometry import Poses as P
    from proxops.units.camera.ports import poses as poses_from_ports
    R = R_EARTH + 1210e3 + 9.0e3  # the J2 orbit's radius off the circle's by km
    here = CircularOrbit(R, np.deg2rad(88.0), 0.0, 0.7)
    r_C_I = here.state_I(0.0)[0]
    s_I = np.array([0.3, -0.8, 0.52]) / np.linalg.norm([0.3, -0.8, 0.52])
    elsewhere = SunModel(s_I, LEO)  # the same plane, another radius, another phase
    at_here = SunModel(s_I, here)
    r_B_O = np.array([-2.5, 0.1, 0.05])
    for t in (0.0, 300.0):
        R_I_O, r0_I = elsewhere.frame_I(t, r_C_I, r_B_O)
        R_ref, r0_ref = at_here.frame_I(0.0)
        np.testing.assert_allclose(R_I_O, R_ref, atol=1e-12)
        np.testing.assert_allclose(r0_I + R_I_O @ r_B_O, r_C_I, rtol=0, atol=1e-6)
        s_O, lit = elsewhere.sun_O(t, np.zeros(3), s_I, r_C_I, r_B_O)
        np.testing.assert_allclose(s_O, R_ref.T @ s_I, atol=1e-12)
    model = CameraModel(cameras.sc2_body(earth_orbit_radius_m=LEO.radius_m))
    q_down = quat.from_dcm(np.column_stack(([1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0])) @ model.R_B_S.T)
    u = {"r_B_O": r_B_O, "q_O_B": q_down, "r_T_O": np.zeros(3), "q_O_T": quat.IDENTITY.copy()}
    p = poses_from_ports({**u, "r_C_I": r_C_I})
    np.testing.assert_array_equal(p.r_C_I, r_C_I)
    earth = model._earth(p, np.array([0.0, 0.0, -1.0]), True)
    r_S_O = r_B_O + quat.dcm(q_down) @ model.r_S_B_true
    c_S = (quat.dcm(q_down) @ model.R_B_S).T @ (r_B_O + [0.0, 0.0, np.linalg.norm(r_C_I)] - r_S_O)
    np.testing.assert_allclose(earth.centre_S, c_S / np.linalg.norm(c_S), atol=1e-12)
    assert earth.angular_radius_rad == pytest.approx(np.arcsin(R_EARTH / np.linalg.norm(c_S)), rel=1e-12)
    own = model._earth(poses_from_ports({**u, "r_C_I": np.zeros(3)}), np.array([0.0, 0.0, -1.0]), True)
    assert own.angular_radius_rad == pytest.approx(np.arcsin(R_EARTH / np.linalg.norm([0, 0, LEO.radius_m] - r_S_O)), rel=1e-12)
    assert own.angular_radius_rad > earth.angular_radius_rad + 1e-4  # 9 km higher: a smaller Earth
