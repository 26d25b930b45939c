"""Disturbances and sensors' truth: gravity gradient, differential J2, SRP,
drag, IMU specific force, and the SC1 target attitude hold, each against an
independent hand calculation."""
import numpy as np
import pytest

from proxops.units.common import frames
from proxops.units.common import quaternion as quat
from proxops.units.plant.tests.scenario_plant import inertia_matrix, plant_parameters, scenario_plant, target_inertia_T

R_ORBIT = frames.R_EARTH + 1210e3
N = np.sqrt(frames.MU_EARTH / R_ORBIT**3)
RIGID_TARGET = dict(flex_enabled=False, w_TO_T0=[0.0, 0.0, 0.0])


def _q_I_O(plant):
    return quat.mul(plant.get("q_I_C"), quat.conj(plant.get("q_O_C")))


def test_gravity_gradient_torque_on_a_tilted_target(lib):
    """Euler's equation of the rigid target (bus + panels) with the first-order
    gravity-gradient torque 3 n^2 (r x I r): the per-body torques plus the
    differential gravity on the panels' CoMs add up to it."""
    tilt = quat.from_axis_angle([1, 0, 0], np.radians(30))  # roll: mixes I_yy and I_zz
    plant = scenario_plant(lib, **RIGID_TARGET, q_O_T0=tilt)
    plant.initialize()
    w0 = plant.get("w_TI_T")
    plant.step(1.0)
    dw = plant.get("w_TI_T") - w0
    inertia = target_inertia_T()  # bus and rigid panels about T
    nadir_T = quat.rotate(quat.conj(tilt), [0, 0, 1])  # unit vector to the Earth, in T
    tau = 3 * N**2 * np.cross(nadir_T, inertia @ nadir_T)
    expected = np.linalg.solve(inertia, tau - np.cross(w0, inertia @ w0))
    assert np.linalg.norm(tau) > 1e-5  # a real torque
    np.testing.assert_allclose(dw, expected, rtol=1e-2, atol=1e-3 * np.linalg.norm(expected))
    # the per-body switch removes the bodies' own terms, not the panels' lever arms
    off = scenario_plant(lib, **RIGID_TARGET, q_O_T0=tilt, gravity_gradient=False)
    off.initialize()
    off.step(1.0)
    assert 0.0 < np.linalg.norm(off.get("w_TI_T") - w0 - dw) < 0.5 * np.linalg.norm(dw)


def test_differential_j2_vanishes_at_the_reference_point_and_acts_at_distance(lib):
    base = dict(**RIGID_TARGET, slosh_enabled=False, r_C_O0=[0.0, 0.0, -20e3], h_int=0.1)
    out = {}
    for j2 in (True, False):
        plant = scenario_plant(lib, **base, j2=j2)
        plant.initialize()
        for _ in range(10):
            plant.step(10.0)
        out[j2] = plant.get("r_T_O"), plant.get("r_C_O")
    assert np.linalg.norm(out[True][0] - out[False][0]) < 1e-9  # target at the O origin
    # at 20 km the J2 gradient ~ 12 J2 mu R_E^2 / R^5 * d gives mm-level drift in 100 s
    d_acc = 12 * frames.J2_EARTH * frames.MU_EARTH * frames.R_EARTH**2 / R_ORBIT**5 * 20e3
    drift = np.linalg.norm(out[True][1] - out[False][1])
    assert 0.05 * 0.5 * d_acc * 100**2 < drift < 2 * 0.5 * d_acc * 100**2


def test_solar_pressure_pushes_the_target_away_from_the_sun(lib):
    probe = scenario_plant(lib, gravity=False)
    probe.initialize()
    sun_I = quat.rotate(_q_I_O(probe), [0, 0, -1])  # Sun toward -z_O: light pushes along +z_O = +z_T
    plant = scenario_plant(lib, gravity=False, **RIGID_TARGET, srp=True, sun_ephemeris=False, sun_dir_I=sun_I, h_int=0.05)
    plant.initialize()
    plant.step(100.0)
    area = 1.0 + 2 * 1.0  # bus face + two panels face-on (z_T thin)
    expected = 4.56e-6 * plant.get("C_r") * area / 150.0 * 100.0
    np.testing.assert_allclose(plant.get("v_T_O"), [0, 0, expected], rtol=1e-6, atol=1e-15)


@pytest.mark.parametrize("epoch_jd", [2461041.5, 2461133.0])   # 2026-01-01 and early April
def test_solar_pressure_comes_from_the_ephemeris_sun(lib, epoch_jd):
    """By default SRP and the shadow use the ephemeris Sun (r_sun_I), the one
    the third-body gravity and the cameras use: the target (gravity off,
    rigid) is pushed along -r_sun_I, by the projected area that Sun sees."""
    plant = scenario_plant(lib, gravity=False, **RIGID_TARGET, srp=True, epoch_jd=epoch_jd, h_int=0.05)
    plant.initialize()
    s_I = plant.get("r_sun_I") / np.linalg.norm(plant.get("r_sun_I"))
    s_T = quat.rotate(quat.conj(quat.mul(_q_I_O(plant), plant.get("q_O_T"))), s_I)
    plant.step(10.0)
    v_I = quat.rotate(_q_I_O(plant), plant.get("v_T_O"))
    bus, panels = np.array([1.0, 1.0, 1.0]), 2 * np.array([0.01 * 1.0, 1.0 * 0.01, 1.0 * 1.0])
    area = float((bus + panels) @ np.abs(s_T))   # box faces [yz, xz, xy] seen along s_T
    np.testing.assert_allclose(v_I, -4.56e-6 * plant.get("C_r") * area / 150.0 * 10.0 * s_I, rtol=1e-6, atol=1e-15)


def test_drag_decelerates_along_track(lib):
    v = {}
    for drag in (True, False):
        plant = scenario_plant(lib, **RIGID_TARGET, drag=drag, h_int=0.05)
        plant.initialize()
        for _ in range(10):
            plant.step(10.0)
        v[drag] = plant.get("v_T_O")
    dv = v[True] - v[False]
    rho = 3.019e-15 * np.exp(-(1210e3 - 1000e3) / 268e3)
    speed = R_ORBIT * N
    area = 1.0 + 2 * 1.0 * 0.01  # bus face and the panels' edges, flying along x_T
    expected = 0.5 * rho * plant.get("C_d") * area * speed**2 / 150.0 * 100.0
    assert dv[0] < 0  # against the motion
    assert -dv[0] == pytest.approx(expected, rel=0.15)  # co-rotating atmosphere: a few % off
    assert abs(dv[1]) < 0.2 * abs(dv[0])


def test_imu_reads_free_fall_as_zero_and_thrust_as_acceleration(lib):
    plant = scenario_plant(lib, slosh_enabled=False)
    plant.initialize()
    plant.step(0.5)
    # free fall: only the tidal term at the IMU's offset from the chaser CoM (~0.2 m)
    assert np.linalg.norm(plant.get("f_imu_C")) < 3 * N**2 * 1.0
    plant.set("F_C", [10.0, 0.0, 0.0])
    plant.step(0.01)
    f = plant.get("f_imu_C")
    m_bus = plant.get("m_C")
    m_total = m_bus + sum(plant.get("m_link"))
    assert 10.0 / m_total * 0.95 < f[0] < 10.0 / m_bus * 1.05
    assert abs(f[1]) < 0.05 * f[0]


def test_target_attitude_hold_keeps_it_within_a_degree(lib):
    """SC1-style: the target's own AOCS holds q_O_T0 against an initial rate."""
    plant = scenario_plant(lib, target_hold=True, w_TO_T0=[0.002, -0.003, 0.001], h_int=0.01)
    plant.initialize()
    q_ref = plant.get("q_O_T")
    worst = 0.0
    for _ in range(120):
        plant.step(0.5)
        worst = max(worst, quat.angle_between(plant.get("q_O_T"), q_ref))
    assert worst < np.radians(1.0)
    assert quat.angle_between(plant.get("q_O_T"), q_ref) < np.radians(0.05)
    free = scenario_plant(lib, target_hold=False, w_TO_T0=[0.002, -0.003, 0.001], h_int=0.01)
    free.initialize()
    free.step(60.0)
    assert quat.angle_between(free.get("q_O_T"), q_ref) > np.radians(5.0)


def test_slosh_mode_rings_at_its_coupled_frequency(lib):
    """Spring-mass slosh model (slosh_model = 0). A 1 s thrust pulse along x_C sets the slosh mass swinging; the bus (and its
    IMU) then oscillates at the two-mass frequency f sqrt(1 + m_s / M_rest),
    decaying with the slosh damping ratio."""
    plant = scenario_plant(lib, gravity=False, gravity_gradient=False, w_TO_T0=[0, 0, 0], h_int=0.005,
                       q0=[0.0, -1.3246, 0.0, 2.6491, 0.0, -1.3246, 0.0],
                       slosh_model=0, m_slosh=[38.0, 0.0], f_slosh=[0.2, 0.2], r_tank1_C=[0.0, 0.0, 0.0])
    plant.initialize()
    plant.set("F_C", [20.0, 0.0, 0.0])
    plant.step(1.0)
    plant.set("F_C", [0.0, 0.0, 0.0])
    u = plant.get("u_slosh_C")
    assert u[0] < -1e-3 and np.all(np.abs(u[1:3]) < 0.05 * abs(u[0])) and np.all(u[3:] == 0.0)  # lags along x_C
    dt, samples = 0.05, []
    for _ in range(int(40 / dt)):
        plant.step(dt)
        samples.append(plant.get("f_imu_C")[0])
    f = np.array(samples)
    crossings = np.where(np.diff(np.sign(f)) != 0)[0]
    t_cross = crossings * dt  # half periods between sign changes
    measured = 0.5 / np.mean(np.diff(t_cross))
    m_s = 38.0
    m_rest = plant.get("m_C") - m_s + sum(plant.get("m_link"))
    expected = 0.2 * np.sqrt(1 + m_s / m_rest)
    assert measured == pytest.approx(expected, rel=0.03)
    # amplitude decay per period exp(-2 pi zeta_eff), zeta_eff = zeta sqrt(1 + m_s/M_rest)
    # for the two-mass mode; the free (unactuated) arm joints exchange a little energy
    # with it, hence the loose tolerance
    peaks = [np.max(np.abs(f[a:b])) for a, b in zip(crossings[:-1], crossings[1:])]
    ratio = (peaks[-1] / peaks[1]) ** (1.0 / ((len(peaks) - 2) / 2.0))
    zeta_eff = 0.05 * np.sqrt(1 + m_s / m_rest)
    assert ratio == pytest.approx(np.exp(-2 * np.pi * zeta_eff), rel=0.15)


def test_panel_mode_rings_at_its_free_free_frequency(lib):
    """Both panels released from the same 0.01 rad deflection (the symmetric mode):
    the target bus recoils along z_T at f sqrt(I_h / (I_h - 2 m_p^2 d^2 / M)), the
    cantilever 0.5 Hz raised by the bus's freedom to move, with zeta = 0.01."""
    plant = scenario_plant(lib, gravity=False, gravity_gradient=False, w_TO_T0=[0, 0, 0], h_int=0.005,
                       theta_flex0=[0.01, -0.01])  # both panel tips toward +z_T
    plant.initialize()
    dt, vz, rate = 0.02, [], []
    for _ in range(int(6 / dt)):
        plant.step(dt)
        vz.append(plant.get("v_T_O")[2])
        rate.append(plant.get("w_TI_T")[0])
    vz = np.array(vz)
    crossings = np.where(np.diff(np.sign(vz)) != 0)[0]
    measured = 0.5 / np.mean(np.diff(crossings * dt))
    t = _target(plant)
    m_p, d = t.panel_mass_kg, t.beam_length_m + 0.5 * t.panel_dims_m[1]
    i_hinge = m_p * (t.panel_dims_m[1] ** 2 + t.panel_dims_m[2] ** 2) / 12 + m_p * d * d
    expected = 0.5 * np.sqrt(i_hinge / (i_hinge - 2 * m_p**2 * d**2 / t.mass_kg))
    assert measured == pytest.approx(expected, rel=0.02)
    assert np.max(np.abs(rate)) < 1e-3 * np.max(np.abs(vz))  # symmetric: the bus does not roll
    theta = plant.get("theta_flex")
    assert abs(theta[0]) < 0.0105 and theta[0] == pytest.approx(-theta[1], abs=1e-12)


def _target(plant):
    """The target's geometry and masses as the plant holds them (its parameters)."""
    from types import SimpleNamespace
    return SimpleNamespace(mass_kg=plant.get("m_T"), panel_mass_kg=plant.get("m_panel"),
                           beam_length_m=plant.get("l_beam"), panel_dims_m=plant.get("panel_dim"),
                           bus_dims_m=plant.get("bus_dim_T"), bus_inertia_T=inertia_matrix(plant.get("I_Tbus_T")))


def test_no_solar_pressure_in_the_earth_shadow(lib):
    probe = scenario_plant(lib, gravity=False)
    probe.initialize()
    q_I_O = _q_I_O(probe)
    # Sun along -z_O's opposite: the Earth (+z_O, nadir) lies between the Sun and us
    sun_behind_earth = quat.rotate(q_I_O, [0, 0, 1])
    plant = scenario_plant(lib, gravity=False, **RIGID_TARGET, srp=True, sun_ephemeris=False, sun_dir_I=sun_behind_earth, h_int=0.05)
    plant.initialize()
    plant.step(100.0)
    assert np.all(plant.get("v_T_O") == 0.0)


def _box_area(dims, d):
    """Projected area of a box (edges dims along its axes) seen along the unit direction d."""
    a, b, c = dims
    return b * c * abs(d[0]) + a * c * abs(d[1]) + a * b * abs(d[2])


def _target_about_com(t, offset_T):
    """(c_T, I_c): the rigid target's CoM from T and its inertia about it (3x3,
    T axes), by hand: the bus (its own inertia about its CoM at offset_T from T)
    and the two thin panel boxes at their centres on +-y_T."""
    m_p, m_b = t.panel_mass_kg, t.mass_kg - 2 * t.panel_mass_kg
    y_p = 0.5 * t.bus_dims_m[1] + t.beam_length_m + 0.5 * t.panel_dims_m[1]
    a, b, c = t.panel_dims_m
    panel = m_p / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    parts = [(m_b, np.asarray(offset_T, float), t.bus_inertia_T)]
    parts += [(m_p, np.array([0.0, s * y_p, 0.0]), panel) for s in (1.0, -1.0)]
    c_T = sum(m * r for m, r, _ in parts) / t.mass_kg
    I_c = sum(Ic + m * ((r - c_T) @ (r - c_T) * np.eye(3) - np.outer(r - c_T, r - c_T)) for m, r, Ic in parts)
    return c_T, I_c


def test_solar_pressure_torque_from_the_centre_of_pressure(lib):
    """SRP acts at each body's centre of pressure (its box centre: the cannonball
    pressure on a homogeneous box has no moment about the centre). With the
    target bus CoM moved 0.1 m along x_T, light along +z_T gives the torque
    -c x F about the target CoM c (the panels' moments cancel): a spin-up about
    y_T of tau_y t / I_yy, with I_yy of bus and panels about c."""
    probe = scenario_plant(lib, gravity=False)
    probe.initialize()
    sun_I = quat.rotate(_q_I_O(probe), [0, 0, -1])
    t = _target(probe)
    offset = 0.1
    plant = scenario_plant(lib, gravity=False, **RIGID_TARGET, srp=True, sun_ephemeris=False, sun_dir_I=sun_I, h_int=0.05,
                       r_Tcom_T=[offset, 0.0, 0.0])
    plant.initialize()
    plant.step(100.0)
    F = 4.56e-6 * plant.get("C_r") * (1.0 + 2 * 1.0)  # bus face and two panels face-on
    c_T, I_c = _target_about_com(t, [offset, 0.0, 0.0])
    tau_y = c_T[0] * F                    # -c x F with c along x_T, F along z_T
    d = t.beam_length_m + 0.5 * t.panel_dims_m[1] + 0.5 * t.bus_dims_m[1]
    assert d > 1.0  # the panels sit far out, yet their moments cancel
    w = plant.get("w_TI_T")
    assert w[1] == pytest.approx(tau_y * 100.0 / I_c[1, 1], rel=1e-3)
    assert abs(w[0]) + abs(w[2]) < 1e-3 * abs(w[1])


def test_drag_torque_from_the_centre_of_pressure(lib):
    """Drag acts, as SRP, at each box's centre: with the target bus CoM off T the
    flow gives the torque -c x F about the target's CoM c. Closed form at t = 0
    (free space: the reference point flies straight at its orbital velocity V0,
    the target at rest on it, not turning): v_rel = V0 - w_E x R0 (co-rotating
    atmosphere), F = -1/2 rho C_d A |v_rel| v_rel with A the projected area of
    the bus and both panels along v_rel, and from rest dw = I_c^-1 (-c x F) t.
    A dense atmosphere (1e-9 kg/m3 at the orbit's altitude) gives a clear
    spin-up in 2 s, in which the target turns by 1e-3 rad and climbs 16 m
    (density 6e-5 lower): the closed form holds to 1e-3."""
    p = plant_parameters()
    orbit = frames.CircularOrbit(radius_m=frames.R_EARTH + p["orbit_alt"], inclination_rad=p["orbit_inc"],
                                 raan_rad=p["orbit_raan"], arg_latitude0_rad=p["orbit_u0"])
    R0, V0 = orbit.state_I(0.0)
    offset, rho, T = [0.05, -0.04, 0.1], 1e-9, 2.0
    plant = scenario_plant(lib, gravity=False, **RIGID_TARGET, drag=True, rho_ref=rho, h_ref=p["orbit_alt"],
                           r_Tcom_T=offset, h_int=0.01)
    plant.initialize()
    assert np.all(plant.get("w_TI_T") == 0.0)
    t = _target(plant)
    v_rel = V0 - np.cross([0.0, 0.0, plant.get("w_E")], R0)
    d_T = quat.rotate(quat.conj(quat.mul(_q_I_O(plant), plant.get("q_O_T"))), v_rel / np.linalg.norm(v_rel))
    area = _box_area(t.bus_dims_m, d_T) + 2 * _box_area(t.panel_dims_m, d_T)
    F_T = -0.5 * rho * plant.get("C_d") * area * (v_rel @ v_rel) * d_T
    c_T, I_c = _target_about_com(t, offset)
    expected = np.linalg.solve(I_c, -np.cross(c_T, F_T)) * T
    plant.step(T)
    assert np.linalg.norm(expected) > 1e-4  # a real spin-up (0.05 N of drag, 0.1 m off)
    np.testing.assert_allclose(plant.get("w_TI_T"), expected, rtol=0, atol=1e-3 * np.linalg.norm(expected))


@pytest.mark.parametrize("margin_rad, lit", [(-0.01, False), (0.01, True)])
def test_earth_shadow_edge_from_the_ephemeris_sun(lib, margin_rad, lit):
    """The shadow takes the ephemeris Sun (r_sun_I, the Sun the cameras light
    their scenes with). Oracle: astropy's Sun at 2026-01-01 and the cylinder
    by hand. A polar reference orbit puts the target at the angle beta from
    the anti-Sun direction, 0.01 rad inside or outside the cylinder's edge
    asin(R_E / r) (the plant's Sun is within 1.4e-3 rad of astropy's; in the
    1 s step the straight free-space flight turns the line of sight by 1e-3
    rad): in the shadow no pressure at all, in the light the full cannonball
    push P C_r A / m along -s."""
    from proxops.units.plant.tests.test_j2_orbit import ASTROPY_SUN_MOON
    jd = 2461041.5
    s = np.array(ASTROPY_SUN_MOON[jd][0])
    s /= np.linalg.norm(s)
    r = frames.R_EARTH + plant_parameters()["orbit_alt"]
    beta = np.arcsin(frames.R_EARTH / r) + margin_rad
    e = np.cross(s, [0.0, 0.0, 1.0])
    e /= np.linalg.norm(e)
    u = -np.cos(beta) * s + np.sin(beta) * e      # where the target is, seen from the Earth's centre
    # polar orbit through u: radial = [cos raan cos u0, sin raan cos u0, sin u0]
    where = dict(orbit_inc=0.5 * np.pi, orbit_raan=float(np.arctan2(u[1], u[0])),
                 orbit_u0=float(np.arctan2(u[2], np.hypot(u[0], u[1]))))
    plant = scenario_plant(lib, gravity=False, **RIGID_TARGET, srp=True, epoch_jd=jd, h_int=0.05, **where)
    plant.initialize()
    R0 = plant.get("r_C_I") - quat.rotate(_q_I_O(plant), plant.get("r_C_O"))
    np.testing.assert_allclose(R0 / np.linalg.norm(R0), u, atol=1e-12)
    plant.step(1.0)
    v = plant.get("v_T_O")
    if not lit:
        assert np.all(v == 0.0)
        return
    t = _target(plant)
    s_T = quat.rotate(quat.conj(quat.mul(_q_I_O(plant), plant.get("q_O_T"))), s)
    area = _box_area(t.bus_dims_m, s_T) + 2 * _box_area(t.panel_dims_m, s_T)
    push = plant.get("P_srp") * plant.get("C_r") * area / t.mass_kg * 1.0
    assert np.linalg.norm(v) == pytest.approx(push, rel=5e-3)
    assert quat.rotate(_q_I_O(plant), v) @ s < -0.999 * np.linalg.norm(v)
