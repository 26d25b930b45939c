"""Harmonic-drive joints (drive_model = 1), each effect in isolation, against
closed forms built from pinocchio's joint-space inertia H of the same chaser +
arm (CRBA at the plant's configuration; in body-frame base coordinates H does
not depend on the base pose, and its arm block of H^-1 not on how the base's
six velocities are ordered).

For joint j of the free-floating chaser + arm at rest, a joint torque reaches
q_j through (H^-1)_jj =: h_j (everything else free), so
  - gear compliance: the chaser, arm and seven rotors linearised at rest ring
    at the modes of K phi = w^2 diag(H, J_r) phi (scipy); the nearly decoupled
    wrist roll at the two-mass sqrt(k/J), 1/J = 1/J_r + h_7;
  - reflected inertia: in the rigid-gear limit each rotor is an armature on
    its joint, q'' = (H + diag(0, J_r I))^-1 tau instead of H^-1 tau;
  - friction: the rotor sticks (creeping below v_fric_eps) until tau_q
    reaches the peak of the friction law, then breaks away.
Free space (gravity off), slosh and panels frozen: nothing else acts."""
import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize_scalar
from scipy.spatial.transform import Rotation

from proxops.units.common import arm_model as am
from proxops.units.plant.tests.scenario_plant import chaser_body, plant_parameters, scenario_plant, zero_crossing_frequency

FREE = dict(gravity=False, gravity_gradient=False, slosh_enabled=False, flex_enabled=False,
            w_TO_T0=[0.0, 0.0, 0.0])
NO_FRICTION = dict(tau_coulomb=[0.0] * 7, tau_breakaway=[0.0] * 7, b_visc=[0.0] * 7)
J_MOTOR, N, K = 2.14e-5, 100.0, 4700.0
J_R = N * N * J_MOTOR


def _pinocchio_H(plant) -> np.ndarray:
    """pinocchio's mass matrix of the scenario's chaser + arm (slosh frozen: the
    rigid Table 4 bus) at the plant's current pose: base [v, w] then the joints."""
    model = am.build_model(chaser_body(plant_parameters()))
    q = am.pin_configuration(plant.get("r_C_O"), plant.get("q_O_C"), plant.get("q"))
    H = pin.crba(model, model.createData(), q)
    return np.triu(H) + np.triu(H, 1).T


def _ring(lib, joint: int, tau_j: float, dt: float, n: int):
    """tau_gear of every joint after a torque step on one rotor, undamped gears
    (c_gear = 0), no friction, fine sub-steps; and the tree's H at rest."""
    plant = scenario_plant(lib, **FREE, **NO_FRICTION, drive_model=1, c_gear=[0.0] * 7, h_int=2e-5)
    plant.initialize()
    H = _pinocchio_H(plant)
    tau = np.zeros(7)
    tau[joint] = tau_j
    plant.set("tau_q", tau)
    gear = np.empty((n, 7))
    for i in range(n):
        plant.step(dt)
        gear[i] = plant.get("tau_gear")
    return np.arange(1, n + 1) * dt, gear, H


def _linear_gear_torques(H: np.ndarray, joint: int, tau_j: float, t: np.ndarray) -> tuple:
    """The linearised system at rest, z = [bus (6), q (7), theta (7)],
    M z'' + K z = F with M = diag(H, J_r I), K the seven gear springs on
    theta - q and F = tau_j on rotor j, solved by its modes (scipy eigh):
    tau_gear(t) = k (theta - q) = sum over the flexible modes of
    k (phi_theta - phi_q) (phi . F) (1 - cos w t) / w^2; and the frequencies."""
    from scipy.linalg import block_diag, eigh
    M = block_diag(H, J_R * np.eye(7))
    D = np.zeros((7, 20))
    D[:, 13:] = np.eye(7)
    D[:, 6:13] -= np.eye(7)                      # theta - q
    w2, phi = eigh(K * D.T @ D, M)
    F = np.zeros(20)
    F[13 + joint] = tau_j
    flexible = w2 > 1e-9 * w2.max()              # the six rigid-body modes carry no gear torque
    w = np.sqrt(w2[flexible])
    amp = (K * D @ phi[:, flexible]) * (phi[:, flexible].T @ F) / w ** 2   # (7 joints, modes)
    return (1.0 - np.cos(np.outer(t, w))) @ amp.T, w / (2.0 * np.pi)


@pytest.mark.parametrize("joint", [0, 3, 6])
def test_gear_compliance_rings_at_the_modes_of_k_and_the_inertias(lib, joint):
    """A small torque step on one rotor rings the gears at the modes of
    K phi = w^2 M phi: the plant's gear torques at all seven joints follow
    the modal solution of the linearised chaser + arm + rotors."""
    t, gear, H = _ring(lib, joint, 0.01, 1e-4, 3000)
    oracle, _ = _linear_gear_torques(H, joint, 0.01, t)
    assert np.ptp(gear[:, joint]) > 1e-4                 # it rings (the wrist's light link passes little torque)
    np.testing.assert_allclose(gear, oracle, rtol=0, atol=5e-3 * np.abs(oracle).max())


def test_wrist_roll_resonance_is_sqrt_k_over_j(lib):
    """The wrist roll is the one gear whose link side is light and nearly
    decoupled: it rings at the two-mass frequency sqrt(k/J), 1/J = 1/J_r +
    1/J_link with 1/J_link = (H^-1)_77 (220 Hz), which is also the highest
    mode of the linearised system."""
    t, gear, H = _ring(lib, 6, 0.01, 2e-5, 2000)
    h77 = float(np.linalg.inv(H)[12, 12])
    f_two_mass = np.sqrt(K * (1.0 / J_R + h77)) / (2.0 * np.pi)
    assert f_two_mass > 200.0
    assert zero_crossing_frequency(t, gear[:, 6]) == pytest.approx(f_two_mass, rel=1e-3)
    _, f_modes = _linear_gear_torques(H, 6, 0.01, t)
    assert f_modes.max() == pytest.approx(f_two_mass, rel=1e-3)
    # and the lowest gear mode is the rotors against the heavy shoulder side, near sqrt(k/J_r)
    assert f_modes.min() == pytest.approx(np.sqrt(K / J_R) / (2.0 * np.pi), rel=0.1)


@pytest.mark.parametrize("joint", [3, 5])
def test_reflected_inertia_slows_the_joint(lib, joint):
    """Constant torque from rest, gears damped: once the gear modes have died
    out the arm moves as a rigid tree whose joints each carry the rotor as an
    armature J_r = N^2 J_motor, q'' = (H + diag(0, J_r I))^-1 tau, against
    q'' = H^-1 tau with ideal joints."""
    tau_j, T = 0.01, 0.5      # small: the configuration (and H) hardly changes
    moved, accel = {}, {}
    for model in (0, 1):
        plant = scenario_plant(lib, **FREE, **NO_FRICTION, drive_model=model, h_int=2e-4)
        plant.initialize()
        H = _pinocchio_H(plant)
        armature = np.diag([0.0] * 6 + [J_R * model] * 7)
        accel[model] = np.linalg.inv(H + armature)[6 + joint, 6 + joint] * tau_j
        q0 = plant.get("q")[joint]
        tau = np.zeros(7)
        tau[joint] = tau_j
        plant.set("tau_q", tau)
        for _ in range(100):
            plant.step(T / 100)
        moved[model] = plant.get("q")[joint] - q0
    assert accel[1] < 0.95 * accel[0]               # the armature matters at this joint
    assert moved[0] == pytest.approx(accel[0] * T * T / 2, rel=5e-3)
    # the rigid-gear limit, less the lag of the spring wind-up (tau/k, 1e-5 rad)
    assert moved[1] == pytest.approx(accel[1] * T * T / 2, rel=5e-3)


def _friction_peak(tc: float, ts: float, vs: float, b: float, eps: float) -> float:
    f = lambda w: -((tc + (ts - tc) * np.exp(-(w / vs) ** 2)) * np.tanh(w / eps) + b * w)  # noqa: E731
    return -minimize_scalar(f, bounds=(0.0, 5 * vs), method="bounded").fun


@pytest.mark.parametrize("fraction, slides", [(0.95, False), (1.05, True)])
def test_friction_holds_the_joint_below_breakaway(lib, fraction, slides):
    """A constant tau_q on the wrist roll just below the friction law's peak
    (about tau_breakaway, lowered by the tanh regularisation) leaves the rotor
    creeping below 3 v_fric_eps for 1 s; just above it the joint breaks away
    and slides past 5 v_stribeck."""
    tc, ts, vs, b, eps = 0.1, 0.15, 0.005, 0.18, 1e-3
    peak = _friction_peak(tc, ts, vs, b, eps)
    assert 0.85 * ts < peak < ts
    plant = scenario_plant(lib, **FREE, drive_model=1, tau_coulomb=[tc] * 7, tau_breakaway=[ts] * 7,
                       v_stribeck=[vs] * 7, b_visc=[b] * 7, v_fric_eps=eps, h_int=2e-4)
    plant.initialize()
    joint = 6
    tau = np.zeros(7)
    tau[joint] = fraction * peak
    plant.set("tau_q", tau)
    rates = []
    for _ in range(100):
        plant.step(0.01)
        rates.append(plant.get("qd_motor")[joint])
    if slides:
        assert max(rates) > 5 * vs
    else:
        assert max(np.abs(rates)) < 3 * eps


def test_ideal_joints_pass_the_torque_through(lib):
    """drive_model = 0: no drive states, the motor-side outputs mirror the link."""
    plant = scenario_plant(lib, **FREE)
    plant.initialize()
    plant.set("tau_q", [0.1, -0.2, 0.3, 0.0, 0.1, 0.0, -0.1])
    plant.step(0.05)
    np.testing.assert_array_equal(plant.get("q_motor"), plant.get("q"))
    np.testing.assert_array_equal(plant.get("qd_motor"), plant.get("qd"))
    np.testing.assert_array_equal(plant.get("tau_gear"), plant.get("tau_q"))


def test_bad_drive_parameter_is_one_line(lib):
    plant = scenario_plant(lib, drive_model=1, k_gear=[4700.0] * 6 + [-1.0])
    with pytest.raises(RuntimeError, match=r"^parameter k_gear\[7\] must be > 0 \(got -1\)$"):
        plant.initialize()


def test_gears_too_stiff_for_the_sub_step_are_refused(lib):
    """The wrist gear mode (220 Hz at the catalogue stiffness) fits the 1 ms
    Bogacki-Shampine sub-step (w h = 1.38 < sqrt(3)); 4x stiffer it does not:
    one line naming the parameter and the sub-step it would need."""
    scenario_plant(lib, drive_model=1).initialize()
    stiff = scenario_plant(lib, drive_model=1, k_gear=[4 * 4700.0] * 7)
    with pytest.raises(RuntimeError, match=r"^parameter k_gear\[7\] = 18800 N.m/rad: the gear mode of joint 7 "
                                           r"at \d+ Hz needs h_int <= 0.000\d+ s \(now 0.001 s\)$"):
        stiff.initialize()
    scenario_plant(lib, drive_model=1, k_gear=[4 * 4700.0] * 7, h_int=4e-4).initialize()


# --- rotor spin momentum (rotor_gyro) ------------------------------------------

def _rotating_chaser(lib, rotor_gyro: bool, w_bus, qd0, tau_q=None, **extra):
    plant = scenario_plant(lib, **{**FREE, "w_CO_C0": list(w_bus)}, drive_model=1, rotor_gyro=rotor_gyro,
                           qd0=list(qd0), **extra)
    plant.initialize()
    if tau_q is not None:
        plant.set("tau_q", tau_q)
    return plant


def test_rotor_gyro_torque_on_the_bus_is_minus_w_cross_h_minus_the_spin_up_reaction(lib):
    """Joint 1's rotor sits on the bus, spinning about z_A0 at N qd_1 with the
    joint: the bus gets the couple -w_C x h - J_motor N theta''_1 a (h = J_motor
    N qd_1 a, a = z_A0 in C from the scenario's q_C_A0, theta''_1 = tau_1 / J_r
    with the gear unloaded at t = 0). A couple n on the free-floating root is the
    generalized force [n, 0, ...], so the accelerations change by H^-1 [n, 0, ...],
    H from the plant's CRBA, against the same state without the option."""
    w_bus, qd_1, tau_1 = np.array([0.02, -0.01, 0.05]), 0.3, 0.8
    qd0, tau = np.zeros(7), np.zeros(7)
    qd0[0], tau[0] = qd_1, tau_1
    on = _rotating_chaser(lib, True, w_bus, qd0, tau, **NO_FRICTION)
    off = _rotating_chaser(lib, False, w_bus, qd0, tau, **NO_FRICTION)
    nq, nv, _ = on.dims()
    dv = on.derivatives()[nq:nq + nv] - off.derivatives()[nq:nq + nv]
    q_C_A0 = np.asarray(plant_parameters()["q_C_A0"], float)   # scalar first
    a = Rotation.from_quat(np.roll(q_C_A0, -1)).apply([0.0, 0.0, 1.0])
    h = J_MOTOR * N * qd_1 * a
    couple = -np.cross(w_bus, h) - J_MOTOR * N * (tau_1 / J_R) * a
    Q = np.zeros(nv)
    Q[:3] = couple
    expected = np.linalg.solve(on.crba(on.state()[:nq]), Q)
    assert np.linalg.norm(couple) > 1e-4   # both terms there: 3.2e-5 and 8e-3 N m
    np.testing.assert_allclose(dv, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


def test_rotor_gyro_total_momentum_with_the_rotors_is_conserved(lib):
    """Free space, friction on, every motor driven for 0.5 s then left alone,
    the bus turning: with rotor_gyro the links' momentum plus the rotors' spin
    momentum (L_tot_I counts both) stays put while the rotors carry ~1e-3 N m s:
    within 1e-6 of it at a 0.25 ms sub-step (what is left is the integrator's
    error, 3e-8 of it, the same without the option; a missing or misdirected
    rotor term would leave a drift of the rotors' momentum itself)."""
    tau = np.array([1.0, -0.8, 0.6, -0.5, 0.4, -0.3, 0.2])
    plant = _rotating_chaser(lib, True, [0.01, -0.02, 0.03], np.zeros(7), tau, h_int=2.5e-4)
    L0 = plant.get("L_tot_I")
    drift, spin = 0.0, 0.0
    for i in range(100):
        if i == 50:
            plant.set("tau_q", np.zeros(7))
        plant.step(0.01)
        drift = max(drift, np.linalg.norm(plant.get("L_tot_I") - L0))
        spin = max(spin, J_MOTOR * N * np.abs(plant.get("qd_motor")).max())
    assert spin > 5e-4
    assert drift < 1e-6 * spin


# --- the gear's stiffening above T1 (piecewise-linear spring) -------------------

def _drive_data() -> dict:
    """The scenario's gear spring: K1 = k_gear to T1, K2 to T2, K3 above (wrist)."""
    p = plant_parameters()
    return {name: float(p[name][6]) for name in ("k_gear", "T1_gear", "k_gear2", "T2_gear", "k_gear3")}


def _deflection_of(torque: float, d: dict) -> float:
    """The catalogue's torsion angle under a torque (Harmonic Drive's formula):
    T/K1 below T1, T1/K1 + (T - T1)/K2 to T2, + (T - T2)/K3 above."""
    K1, T1, K2, T2, K3 = (d[k] for k in ("k_gear", "T1_gear", "k_gear2", "T2_gear", "k_gear3"))
    a = abs(torque)
    if a <= T1:
        phi = a / K1
    elif a <= T2:
        phi = T1 / K1 + (a - T1) / K2
    else:
        phi = T1 / K1 + (T2 - T1) / K2 + (a - T2) / K3
    return float(np.copysign(phi, torque))


def _wrist_loaded(lib, gear_torque_Nm: float, c_gear: float, ramp_s: float, hold_s: float, dt: float = 2e-5):
    """The wrist roll's rotor driven so that its gear carries gear_torque_Nm
    once the joint accelerates with its rotor: in the rigid-gear limit a rotor
    torque tau reaches the light link as tau / (1 + J_r (H^-1)_77). The torque
    is ramped (no ring to speak of) and held; returns the plant, the rotor
    torque and 1/J = 1/J_r + (H^-1)_77 of the two-mass wrist."""
    plant = scenario_plant(lib, **FREE, **NO_FRICTION, drive_model=1, c_gear=[c_gear] * 7, h_int=dt)
    plant.initialize()
    h77 = float(np.linalg.inv(_pinocchio_H(plant))[12, 12])
    tau_rotor = gear_torque_Nm * (1.0 + J_R * h77)
    n_ramp = int(round(ramp_s / dt))
    for i in range(n_ramp + int(round(hold_s / dt))):
        plant.set("tau_q", [0.0] * 6 + [tau_rotor * min(1.0, (i + 1) / n_ramp)])
        plant.step(dt)
    return plant, tau_rotor, 1.0 / J_R + h77


@pytest.mark.parametrize("gear_torque", [-1.0, 4.5, -6.5, 8.0])
def test_static_gear_deflection_follows_the_catalogue_curve(lib, gear_torque):
    """Loaded steadily (the ring damped out, rotor and link at one rate, so the
    damper carries nothing), the wrist gear's wind-up theta - q is the
    catalogue's torsion angle of the torque it carries: T/K1 below T1,
    T1/K1 + (T - T1)/K2 above it, odd in T, K3 beyond T2."""
    d = _drive_data()
    plant, _, _ = _wrist_loaded(lib, gear_torque, c_gear=3.2, ramp_s=0.03, hold_s=0.03)
    tau_gear = plant.get("tau_gear")[6]
    assert tau_gear == pytest.approx(gear_torque, rel=1e-2)      # the rigid-limit share reached the gear
    wind_up = plant.get("q_motor")[6] - plant.get("q")[6]
    # the damper's residual c (theta' - q') while the pose drifts: ~4e-5 of the torque
    assert wind_up == pytest.approx(_deflection_of(tau_gear, d), rel=2e-4)
    if abs(gear_torque) > d["T1_gear"]:                        # and not the linear K1 spring's
        assert abs(wind_up) < 0.97 * abs(tau_gear) / d["k_gear"]


def test_small_signal_resonance_above_t1_is_sqrt_k2_over_j(lib):
    """Held at 4.5 N m (between T1 and T2) the undamped wrist gear rings, after
    a small extra rotor torque, at the two-mass sqrt(K2/J) of the K2 segment,
    1/J = 1/J_r + (H^-1)_77 (below T1 it rang at sqrt(K1/J): the test above)."""
    d = _drive_data()
    dt = 2e-5
    plant, tau_rotor, inv_J = _wrist_loaded(lib, 4.5, c_gear=0.0, ramp_s=0.03, hold_s=0.0, dt=dt)
    plant.set("tau_q", [0.0] * 6 + [tau_rotor * 1.1])
    t, gear = np.arange(1, 1201) * dt, np.empty(1200)
    for i in range(1200):
        plant.step(dt)
        gear[i] = plant.get("tau_gear")[6]
    assert d["T1_gear"] < gear.min() and gear.max() < d["T2_gear"]   # on the K2 segment throughout
    f_K2 = np.sqrt(d["k_gear2"] * inv_J) / (2.0 * np.pi)
    assert zero_crossing_frequency(t, gear) == pytest.approx(f_K2, rel=2e-3)
    assert f_K2 > 1.1 * np.sqrt(d["k_gear"] * inv_J) / (2.0 * np.pi)   # distinguishable from K1's


def test_undamped_gear_energy_is_conserved_across_the_knees(lib):
    """With no damping and no friction the drives' stored energy is the spring's
    integral: a wrist gear swinging through T1 and T2 (a rotor torque step, then
    released) keeps E_tot constant."""
    d = _drive_data()
    dt = 2e-5
    plant = scenario_plant(lib, **FREE, **NO_FRICTION, drive_model=1, c_gear=[0.0] * 7, h_int=dt)
    plant.initialize()
    h77 = float(np.linalg.inv(_pinocchio_H(plant))[12, 12])
    plant.set("tau_q", [0.0] * 6 + [5.0 * (1.0 + J_R * h77)])   # rings between 0 and ~10 N m
    peak = 0.0
    for _ in range(100):
        plant.step(dt)
        peak = max(peak, abs(plant.get("tau_gear")[6]))
    plant.set("tau_q", [0.0] * 7)
    energy, peak_free = [], 0.0
    for _ in range(500):
        plant.step(dt)
        energy.append(plant.get("E_tot"))
        peak_free = max(peak_free, abs(plant.get("tau_gear")[6]))
    assert peak > d["T2_gear"] and peak_free > d["T1_gear"]
    assert np.ptp(energy) < 1e-6 * np.max(np.abs(energy))


def test_stiffening_spring_parameters_are_one_line(lib):
    with pytest.raises(RuntimeError, match=r"^parameter k_gear2\[3\] must be > 0 \(got 0\) with T1_gear\[3\] = 2 N.m$"):
        scenario_plant(lib, drive_model=1, k_gear2=[6100.0] * 2 + [0.0] + [6100.0] * 4).initialize()
    with pytest.raises(RuntimeError, match=r"^parameter T2_gear\[1\] = 2 N.m must exceed T1_gear\[1\] = 2 N.m$"):
        scenario_plant(lib, drive_model=1, T2_gear=[2.0] + [6.9] * 6).initialize()
