"""The plant's variable table: the single source of both modelDescriptions and the C header.

Every FMU variable is listed once here (name, type, causality, size, unit, start,
description). :func:`c_header`, :func:`model_description_fmi2` and
:func:`model_description_fmi3` are generated from it at build time (the XML by the
project's one writer, :mod:`proxops.contract.cfmu.model_description`), so the two
FMI versions and the C code cannot drift apart. The spacecraft data
(:data:`SYSTEM_PARAMETERS`) come from the scenario's [system] table; their
defaults here are neutral (README.md, "Where the data come from"), not a
spacecraft.

Value references are global and unique (FMI 3 requires it); every scalar has one.
Real scalars live in the C array ``R[]``, Integer and Boolean scalars in ``I[]``.
"""
from __future__ import annotations

import uuid
from dataclasses import dataclass

import numpy as np

from proxops.contract.cfmu import model_description as md
from proxops.units.common.arm_model import Q_Z_TO_X


TIME_VR = 0  # FMI 3 independent variable


@dataclass(frozen=True)
class Var:
    name: str
    causality: str  # parameter | input | output
    type: str = "Real"  # Real | Integer | Boolean
    size: int = 1
    unit: str | None = None
    start: tuple | None = None
    description: str = ""

    @property
    def c_name(self) -> str:
        return ("R_" if self.type == "Real" else "I_") + self.name

    def scalar_names(self) -> list[str]:
        if self.size == 1:
            return [self.name]
        return [f"{self.name}[{k + 1}]" for k in range(self.size)]


def _t(x) -> tuple:
    return tuple(float(v) for v in np.atleast_1d(np.asarray(x, dtype=float)).ravel())


# Neutral defaults (README.md): the chaser and the target are homogeneous 1 m
# cubes of 100 kg, the target without panels, no tanks, a unit arm on the +x_C
# face, both on a 500 km equatorial orbit, 5 m apart
_NEUTRAL_MASS_KG = 100.0
_NEUTRAL_INERTIA6 = (_NEUTRAL_MASS_KG * 2.0 / 12.0,) * 3 + (0.0,) * 3  # kg m2: m (b^2 + c^2) / 12, 1 m edges

# the joint drives' hardware data (drive_model 1): every scenario sets these from
# its [system.drives] table; their defaults are 0 (no drive), which drive_model 1
# refuses for gear_ratio, J_motor, k_gear and v_stribeck (src/params.c)
DRIVE_PARAMETERS = ("gear_ratio", "J_motor", "k_gear", "T1_gear", "k_gear2", "T2_gear", "k_gear3", "c_gear",
                    "tau_coulomb", "tau_breakaway", "v_stribeck", "b_visc")
# the spacecraft data: every scenario sets these from its [system] table
SYSTEM_PARAMETERS = ("m_C", "I_C_C", "r_Ccom_C", "bus_dim_C", "array_dim_C", "r_imu_C",
                     "l_arm", "m_link", "r_link", "r_A0_C", "q_C_A0",
                     "n_tanks", "r_tank1_C", "r_tank2_C", "m_slosh", "f_slosh", "zeta_slosh",
                     "m_T", "I_Tbus_T", "bus_dim_T", "m_panel", "panel_dim", "l_beam", "f_flex", "zeta_flex",
                     "r_G_T", "q_T_G", "target_hold", "hold_wn", "hold_zeta", "cap_pos_tol", "cap_vel_tol", "C_r",
                     "C_d", "orbit_alt", "orbit_inc", "orbit_raan", "orbit_u0",
                     "r_C_O0", "q_O_C0", "q0", "r_T_O0", "q_O_T0", "w_TO_T0") + DRIVE_PARAMETERS


def _parameters() -> list[Var]:
    P = lambda name, start, unit=None, desc="", type="Real": Var(  # noqa: E731
        name, "parameter", type, len(_t(start)) if type == "Real" else 1, unit,
        _t(start) if type == "Real" else (start,), desc)
    I6 = "tensor entries [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (off-diagonal = -integral of x*y dm)"
    return [
        # chaser bus
        P("m_C", _NEUTRAL_MASS_KG, "kg", "chaser bus mass incl. propellant (Table 4; slosh masses are taken out of it)"),
        P("I_C_C", _NEUTRAL_INERTIA6, "kg.m2", "bus inertia about the bus CoM, in C, " + I6),
        P("r_Ccom_C", [0.0, 0.0, 0.0], "m", "bus CoM relative to the bus centre C, in C (the true CoM)"),
        P("r_Cnom_C", [0.0, 0.0, 0.0], "m", "nominal bus CoM in C: the point the thrusters' tau_C is taken "
          "about (thrusters.r_com_C); F_C acts there, so the thrust torque about the true CoM "
          "includes (r_Cnom_C - r_Ccom_C) x F_C"),
        P("bus_dim_C", [1.0, 1.0, 1.0], "m", "bus box edges along x_C, y_C, z_C"),
        P("array_dim_C", [0.0, 0.0, 0.0], "m", "chaser solar wing box per side along +-y_C (0 = none), root on the bus's +-y_C face"),
        P("m_array", 0.0, "kg", "mass of each chaser wing, inside m_C and I_C_C (0: massless and rigid, shapes and surface "
          "forces only)"),
        P("f_array", 0.5, "Hz", "wing out-of-plane bending frequency, cantilevered (hinge about x_C at the wing root; "
          "flex_enabled switches it with the panels')"),
        P("zeta_array", 0.01, "1", "wing damping ratio"),
        P("r_imu_C", [0.0, 0.0, 0.0], "m", "IMU point in C (specific force output)"),
        # arm
        P("l_arm", [0.2, 1.0, 1.0, 0.2, 0.2], "m", "arm lengths [li, l1, l2, lf, lo] (Table 4)"),
        P("m_link", [1.0] * 7, "kg", "masses of arm bodies 1..7"),
        P("r_link", 0.05, "m", "radius of the solid-cylinder links"),
        P("r_A0_C", [0.5, 0.0, 0.0], "m", "arm mount frame A0 origin in C"),
        P("q_C_A0", Q_Z_TO_X, "1", "arm mount attitude (default z_A0 = +x_C)"),
        # joint drives (README.md "Joint drives"): the hardware data come from the scenario
        # (DRIVE_PARAMETERS); the defaults, 0, are no drive, refused with drive_model 1
        P("drive_model", 0, None, "0 = ideal joints (tau_q acts on the link); 1 = harmonic drive: tau_q acts on "
          "a rotor of inertia gear_ratio^2 J_motor, coupled to the link by the gear spring, with friction", "Integer"),
        P("gear_ratio", [0.0] * 7, "1", "motor turns per joint turn (drive_model 1: > 0, given by the scenario)"),
        P("J_motor", [0.0] * 7, "kg.m2", "motor-shaft inertia: rotor + the gear's input side (drive_model 1: > 0, "
          "given by the scenario)"),
        P("k_gear", [0.0] * 7, "N.m/rad", "gear torsional stiffness at the output (drive_model 1: > 0, given by "
          "the scenario)"),
        P("T1_gear", [0.0] * 7, "N.m", "gear torque up to which the spring is k_gear (K1); above it k_gear2 (K2) up "
          "to T2_gear, k_gear3 (K3) beyond (0: linear at k_gear)"),
        P("k_gear2", [0.0] * 7, "N.m/rad", "gear torsional stiffness from T1_gear to T2_gear (T1_gear > 0: > 0)"),
        P("T2_gear", [0.0] * 7, "N.m", "gear torque where k_gear3 takes over (T1_gear > 0: > T1_gear)"),
        P("k_gear3", [0.0] * 7, "N.m/rad", "gear torsional stiffness above T2_gear (T1_gear > 0: > 0)"),
        P("c_gear", [0.0] * 7, "N.m.s/rad", "gear torsional damping"),
        P("tau_coulomb", [0.0] * 7, "N.m", "Coulomb friction, joint side"),
        P("tau_breakaway", [0.0] * 7, "N.m", "breakaway (static) friction, joint side; = tau_coulomb: no Stribeck dip"),
        P("v_stribeck", [0.0] * 7, "rad/s", "Stribeck velocity, joint side (drive_model 1: > 0, given by the "
          "scenario)"),
        P("b_visc", [0.0] * 7, "N.m.s/rad", "viscous friction, joint side"),
        P("v_fric_eps", 1e-3, "rad/s", "friction regularisation: tanh(w / v_fric_eps) replaces sign(w)"),
        P("rotor_gyro", False, None, "drive_model 1: the body carrying each motor feels its rotor's spin momentum "
          "h = J_motor N theta' along the joint axis (reaction -dh/dt: -J_motor N theta'' a - w x h) and "
          "L_tot_* include h", "Boolean"),
        # sloshing
        P("slosh_enabled", True, None, "propellant sloshing modes active (else frozen at their rest points)", "Boolean"),
        P("slosh_model", 1, None, "1 = 3-D pendulum hinged at the tank centre, frequency following the bus "
          "acceleration (paper §5, default); 0 = isotropic spring-mass at f_slosh", "Integer"),
        P("n_tanks", 0, None, "number of tanks with a slosh mode (0..2)", "Integer"),
        P("r_tank1_C", [0.0, 0.0, 0.0], "m", "tank 1 centre in C (pendulum hinge; spring-mass rest point)"),
        P("r_tank2_C", [0.0, 0.0, 0.0], "m", "tank 2 centre in C"),
        P("m_slosh", [0.0, 0.0], "kg", "slosh (pendulum) masses of tanks 1, 2, part of m_C "
          "(units/plant/slosh.py: first-mode mass from fill and tank geometry)"),
        P("f_slosh", [1.0, 1.0], "Hz", "pendulum: first-mode slosh frequency "
          "at 1 g (9.80665 m/s2), giving the length L = g0/(2 pi f)^2, in flight f sqrt(a/g0); spring-mass: "
          "the natural frequency"),
        P("zeta_slosh", [0.05, 0.05], "1", "slosh damping ratios (pendulum: at the "
          "acceleration the tank feels)"),
        P("d_slosh0_C", [-1.0, 0.0, 0.0, -1.0, 0.0, 0.0], "1", "pendulum: initial direction hinge -> slosh mass "
          "in C (tank 1 xyz, tank 2 xyz; normalised), at rest relative to the bus; its rest point for the mass budget"),
        # target
        P("m_T", _NEUTRAL_MASS_KG, "kg", "target total mass, panels included"),
        P("I_Tbus_T", _NEUTRAL_INERTIA6, "kg.m2", "target bus (without panels) inertia about its CoM, in T, " + I6),
        P("r_Tcom_T", [0.0, 0.0, 0.0], "m", "target bus CoM relative to T (the bus centre, where the grapple, "
          "panels and markers are placed), in T: the true CoM the nominal models do not know"),
        P("bus_dim_T", [1.0, 1.0, 1.0], "m", "target bus box edges"),
        P("m_panel", 0.0, "kg", "mass of each of the two panels (inside m_T)"),
        P("panel_dim", [0.0, 0.0, 0.0], "m", "panel box edges (x_T, y_T, z_T); panels along +-y_T"),
        P("l_beam", 0.0, "m", "massless beam from the bus face to the panel edge"),
        P("flex_enabled", True, None, "panel bending modes active (else panels rigid)", "Boolean"),
        P("f_flex", 0.5, "Hz", "panel out-of-plane bending frequency (hinge about x_T at the beam root)"),
        P("zeta_flex", 0.01, "1", "panel damping ratio"),
        P("r_G_T", [-0.5, 0.0, 0.0], "m", "grasping point in T"),
        P("q_T_G", Q_Z_TO_X, "1", "grasping frame attitude (z_G into the target)"),
        P("target_hold", False, None, "target AOCS holds q_O_T0 (SC1); switched off at capture", "Boolean"),
        P("hold_wn", 1.0, "rad/s", "target attitude hold bandwidth"),
        P("hold_zeta", 1.0, "1", "target attitude hold damping"),
        # orbit and environment
        P("orbit_alt", 500e3, "m", "reference circular orbit altitude above R_E"),
        P("orbit_inc", 0.0, "rad", "reference orbit inclination"),
        P("orbit_raan", 0.0, "rad", "reference orbit right ascension of the ascending node"),
        P("orbit_u0", 0.0, "rad", "argument of latitude at t = 0"),
        P("mu_E", 3.986004418e14, "m3/s2", "Earth gravitational parameter"),
        P("R_E", 6378137.0, "m", "Earth equatorial radius"),
        P("J2_E", 1.08262668e-3, "1", "Earth J2"),
        P("gravity", True, None, "exact differential central gravity and rotating LVLH (off: free space, O inertial)", "Boolean"),
        P("j2", False, None, "J2 on the reference orbit (O follows it) and on every body", "Boolean"),
        P("third_body", False, None, "Sun and Moon gravity (analytic ephemeris from epoch_jd) on the reference "
          "orbit and, differentially, on every body", "Boolean"),
        P("epoch_jd", 2461041.5, "d", "TT Julian date (days) of t = 0 (default 2026-01-01 00:00 TT)"),
        P("mu_sun", 1.32712440018e20, "m3/s2", "Sun gravitational parameter"),
        P("mu_moon", 4.9028e12, "m3/s2", "Moon gravitational parameter"),
        P("gravity_gradient", True, None, "gravity-gradient torque on every body", "Boolean"),
        P("srp", False, None, "solar radiation pressure on every body (cannonball on its box, cylindrical Earth shadow)", "Boolean"),
        P("drag", False, None, "atmospheric drag on every body (exponential atmosphere)", "Boolean"),
        P("sun_ephemeris", True, None, "SRP and the Earth shadow take the Sun from the ephemeris at epoch_jd + t "
          "(the r_sun_I output, the Sun of the third-body gravity and of the cameras); false: the fixed sun_dir_I",
          "Boolean"),
        P("sun_dir_I", [1.0, 0.0, 0.0], "1", "direction to the Sun in I (normalised) when sun_ephemeris is false"),
        P("P_srp", 4.56e-6, "N/m2", "solar pressure at 1 AU"),
        P("C_r", 1.0, "1", "reflectivity coefficient (1: absorbs all)"),
        P("rho_ref", 3.019e-15, "kg/m3", "density at h_ref (Vallado table, 1000 km)"),
        P("h_ref", 1000e3, "m", "reference altitude of the exponential atmosphere"),
        P("H_scale", 268e3, "m", "density scale height"),
        P("C_d", 2.0, "1", "drag coefficient"),
        P("w_E", 7.2921159e-5, "rad/s", "Earth rotation rate (co-rotating atmosphere)"),
        # capture and contact
        P("cap_pos_tol", 0.01, "m", "capture envelope: max |r_E - r_G|"),
        P("cap_vel_tol", 0.01, "m/s", "capture envelope: max |v_E - v_G|"),
        P("contact_margin", 0.0, "m", "contact flag when clearance <= this"),
        # integrator
        P("h_int", 1e-3, "s", "maximum internal step (each communication step is split evenly)"),
        P("integrator", 1, None, "1 = Bogacki-Shampine (3rd order, the paper's ode3; default), 0 = RK4", "Integer"),
        # initial state (in O)
        P("r_C_O0", [-5.0, 0.0, 0.0], "m", "initial chaser centre position in O"),
        P("v_C_O0", [0.0, 0.0, 0.0], "m/s", "initial chaser velocity relative to O, in O"),
        P("q_O_C0", [1.0, 0.0, 0.0, 0.0], "1", "initial chaser attitude"),
        P("w_CO_C0", [0.0, 0.0, 0.0], "rad/s", "initial chaser rate relative to O, in C"),
        P("q0", np.zeros(7), "rad", "initial joint angles"),
        P("qd0", np.zeros(7), "rad/s", "initial joint rates"),
        P("r_T_O0", [0.0, 0.0, 0.0], "m", "initial position of T (the target bus centre) in O"),
        P("v_T_O0", [0.0, 0.0, 0.0], "m/s", "initial velocity of the target's CoM relative to O, in O "
          "(= T's when r_Tcom_T is zero)"),
        P("q_O_T0", [1.0, 0.0, 0.0, 0.0], "1", "initial target attitude"),
        P("w_TO_T0", [0.0, 0.0, 0.0], "rad/s", "initial target rate relative to O, in T"),
        P("u_slosh0", np.zeros(6), "m", "spring-mass model: initial slosh mass displacements from the tank centres, "
          "in C (tank 1 xyz, tank 2 xyz); the pendulum starts along d_slosh0_C"),
        P("ud_slosh0", np.zeros(6), "m/s", "spring-mass model: initial slosh mass velocities relative to the bus, in C"),
        P("theta_flex0", np.zeros(2), "rad", "initial panel hinge angles (+y panel, -y panel; about x_T)"),
        P("thetad_flex0", np.zeros(2), "rad/s", "initial panel hinge rates"),
    ]


def _inputs() -> list[Var]:
    I = lambda name, size, unit, desc, type="Real": Var(  # noqa: E731
        name, "input", type, size, unit, (0.0,) * size if type == "Real" else (False,), desc)
    return [
        I("F_C", 3, "N", "net thruster force on the bus, in C, acting at the nominal CoM r_Cnom_C"),
        I("tau_C", 3, "N.m", "net thruster torque on the bus about the nominal CoM r_Cnom_C, in C"),
        I("tau_rw_C", 3, "N.m", "reaction-wheel torque acting on the bus, in C"),
        I("h_rw_C", 3, "N.m.s", "total wheel angular momentum, in C"),
        I("tau_q", 7, "N.m", "joint torques"),
        I("grip", 1, None, "gripper command (true = close)", "Boolean"),
    ]


def _outputs() -> list[Var]:
    O = lambda name, size, unit, desc, type="Real": Var(name, "output", type, size, unit, None, desc)  # noqa: E731
    return [
        O("r_C_O", 3, "m", "chaser bus centre position in O"),
        O("v_C_O", 3, "m/s", "chaser bus centre velocity relative to O, in O"),
        O("q_O_C", 4, "1", "chaser attitude"),
        O("w_CO_C", 3, "rad/s", "chaser rate relative to O, in C"),
        O("w_CI_C", 3, "rad/s", "chaser inertial rate, in C"),
        O("r_T_O", 3, "m", "position in O of T, the target bus centre (where the grapple, panels and markers "
          "are placed; not the CoM, see r_Tcom_O)"),
        O("v_T_O", 3, "m/s", "velocity of T (the target bus centre) relative to O, in O"),
        O("q_O_T", 4, "1", "target attitude"),
        O("w_TO_T", 3, "rad/s", "target rate relative to O, in T"),
        O("w_TI_T", 3, "rad/s", "target inertial rate, in T"),
        O("r_Tcom_O", 3, "m", "position in O of the target's CoM (bus at r_Tcom_T from T, plus the panels as "
          "they flex)"),
        O("v_Tcom_O", 3, "m/s", "velocity of the target's CoM relative to O, in O"),
        O("r_E_O", 3, "m", "end-effector position in O"),
        O("v_E_O", 3, "m/s", "end-effector velocity relative to O, in O"),
        O("q_O_E", 4, "1", "end-effector attitude"),
        O("w_EO_E", 3, "rad/s", "end-effector rate relative to O, in E"),
        O("r_G_O", 3, "m", "grasping point position in O"),
        O("v_G_O", 3, "m/s", "grasping point velocity relative to O, in O"),
        O("q_O_G", 4, "1", "grasping frame attitude"),
        O("w_GO_G", 3, "rad/s", "grasping frame rate relative to O, in G"),
        O("q", 7, "rad", "joint angles"),
        O("qd", 7, "rad/s", "joint rates"),
        O("q_motor", 7, "rad", "motor angles over the gear ratio (= q with ideal joints): a motor-side encoder's reading"),
        O("qd_motor", 7, "rad/s", "motor rates over the gear ratio (= qd with ideal joints): the back-EMF's rate"),
        O("tau_gear", 7, "N.m", "torque the gears pass to the links (= tau_q with ideal joints)"),
        O("r_C_I", 3, "m", "chaser centre position in I (absolute orbit in the full field)"),
        O("v_C_I", 3, "m/s", "chaser centre inertial velocity, in I"),
        O("q_I_C", 4, "1", "chaser inertial attitude"),
        O("f_imu_C", 3, "m/s2", "specific force at the IMU point, in C"),
        O("captured", 1, None, "stacked (post-capture) model active", "Boolean"),
        O("contact", 1, None, "clearance or self_clearance <= contact_margin", "Boolean"),
        O("capture_status", 1, None, "0 open, 1 captured, 2 refused: distance, 3 refused: relative velocity", "Integer"),
        O("clearance", 1, "m", "minimum distance between the chaser's shapes (bus, wings, arm) and the target's (bus, panels)"),
        O("p_tot_O", 3, "N.s", "total linear momentum (velocities relative to the reference orbit point), in O axes"),
        O("L_tot_O", 3, "N.m.s", "total angular momentum about the O origin incl. wheels, in O axes"),
        O("E_tot", 1, "J", "kinetic energy (relative to the reference point) + slosh and flex spring energy"),
        O("W_joint", 1, "J", "work done by the joint torques since t = 0"),
        O("p_tot_I", 3, "N.s", "p_tot_O in I axes (constant when no external force acts)"),
        O("L_tot_I", 3, "N.m.s", "L_tot_O in I axes (constant when no external torque acts)"),
        O("self_clearance", 1, "m", "minimum distance of the arm links to the chaser bus/wings and to non-adjacent links"),
        O("u_slosh_C", 6, "m", "slosh mass displacements from their rest points, in C (tank 1 xyz, tank 2 xyz; 0 when off)"),
        O("r_sun_I", 3, "m", "geocentric Sun position in I (analytic ephemeris at epoch_jd + t)"),
        O("r_moon_I", 3, "m", "geocentric Moon position in I"),
        O("f_slosh_now", 2, "Hz", "pendulum frequency sqrt(a/L)/(2 pi) at the specific force a the hinge "
          "felt at the start of the step (spring-mass: f_slosh; 0 when off)"),
        O("theta_flex", 2, "rad", "panel hinge angles (+y panel, -y panel; 0 when rigid)"),
        O("theta_array", 2, "rad", "chaser wing hinge angles (+y wing, -y wing, about x_C; 0 when rigid or massless)"),
    ]


VARIABLES: list[Var] = _parameters() + _inputs() + _outputs()
# the GUID changes whenever the interface (names, types, causalities) changes
GUID = "{%s}" % uuid.uuid5(uuid.NAMESPACE_URL, "proxops/plant/" + ";".join(
    f"{v.name}:{v.type}:{v.causality}:{v.size}" for v in VARIABLES))


def layout() -> list[tuple[Var, int, int]]:
    """(var, first value reference, first index into R[] or I[]) for every variable."""
    rows, vr, n_real, n_int = [], 1, 0, 0
    for v in VARIABLES:
        if v.type == "Real":
            rows.append((v, vr, n_real))
            n_real += v.size
        else:
            rows.append((v, vr, n_int))
            n_int += v.size
        vr += v.size
    return rows


def c_header() -> str:
    rows = layout()
    n_real = sum(v.size for v in VARIABLES if v.type == "Real")
    n_int = sum(v.size for v in VARIABLES if v.type != "Real")
    n_vr = sum(v.size for v in VARIABLES)
    out = ["/* Generated by units/plant/variables.py -- do not edit. */",
           "#ifndef PLANT_VARIABLES_H", "#define PLANT_VARIABLES_H", "",
           f"#define PLANT_GUID \"{GUID}\"",
           f"#define N_REAL {n_real}", f"#define N_INT {n_int}", f"#define N_VR {n_vr + 1}", "",
           "enum { VK_NONE = 0, VK_REAL_PAR, VK_REAL_IN, VK_REAL_OUT, VK_INT_PAR, VK_BOOL_PAR,",
           "       VK_BOOL_IN, VK_INT_OUT, VK_BOOL_OUT };", ""]
    for v, _, idx in rows:
        out.append(f"#define {v.c_name} {idx}")
    real_in = [(idx, v.size) for v, _, idx in rows if v.type == "Real" and v.causality == "input"]
    first, last = real_in[0][0], real_in[-1][0] + real_in[-1][1]
    assert last - first == sum(n for _, n in real_in), "Real inputs must be contiguous"
    out += [f"#define R_INPUTS_BEGIN {first}", f"#define R_INPUTS_END {last}"]
    out += ["", "typedef struct { unsigned char kind; unsigned short index; } vr_entry;",
            "static const vr_entry VR_TABLE[N_VR] = {", "  {VK_NONE, 0},"]
    kinds = {("Real", "parameter"): "VK_REAL_PAR", ("Real", "input"): "VK_REAL_IN",
             ("Real", "output"): "VK_REAL_OUT", ("Integer", "parameter"): "VK_INT_PAR",
             ("Boolean", "parameter"): "VK_BOOL_PAR", ("Boolean", "input"): "VK_BOOL_IN",
             ("Integer", "output"): "VK_INT_OUT", ("Boolean", "output"): "VK_BOOL_OUT"}
    for v, _, idx in rows:
        for k in range(v.size):
            out.append(f"  {{{kinds[(v.type, v.causality)]}, {idx + k}}},  /* {v.scalar_names()[k]} */")
    out += ["};", ""]
    out.append("static inline void plant_set_defaults(double *R, int *I) {")
    for v, _, idx in rows:
        if v.start is None:
            continue
        for k, val in enumerate(v.start):
            arr = "R" if v.type == "Real" else "I"
            out.append(f"  {arr}[{idx + k}] = {repr(float(val)) if v.type == 'Real' else int(val)};")
    out += ["}", "", "#endif", ""]
    return "\n".join(out)


_LOG_CATEGORIES = [("logStatusError", "errors: bad parameters, failed steps"),
                   ("logStatusWarning", "warnings: unexpected call sequences"),
                   ("logInfo", "initialisation summary and capture events")]
_DESCRIPTION = "Chaser + 7-DoF arm + target in relative orbit (proxops plant)"
_GENERATION_TOOL = "proxops units/plant/variables.py"


def _md_variables(fmi3: bool) -> list[md.Variable]:
    """Every scalar of the table as a modelDescription variable (FMI 3.0: time first)."""
    out = [md.Variable("time", TIME_VR, causality="independent", unit="s",
                       description="simulation time")] if fmi3 else []
    for v, vr0, _ in layout():
        variability = "fixed" if v.causality == "parameter" else "continuous" if v.type == "Real" else "discrete"
        for k, name in enumerate(v.scalar_names()):
            out.append(md.Variable(name, vr0 + k, v.type, v.causality, variability,
                                   initial="exact" if v.causality == "parameter" else None,
                                   unit=v.unit, start=(v.start[k],) if v.start is not None else None,
                                   description=v.description))
    return out


def _model_description(version: int, model_identifier: str, source_files: list[str] = ()) -> str:
    variables = _md_variables(version == 3)
    outputs = [md.Unknown(x.name) for x in variables if x.causality == "output"]
    state = "FMUstate" if version == 2 else "FMUState"
    cs = {"modelIdentifier": model_identifier, "canHandleVariableCommunicationStepSize": "true",
          f"canGetAndSet{state}": "true", f"canSerialize{state}": "true"}
    cs.update({"canNotUseMemoryManagementFunctions": "true"} if version == 2 else
              {"hasEventMode": "false", "providesIntermediateUpdate": "false",
               "canReturnEarlyAfterIntermediateUpdate": "false"})
    return md.write(version, model_name="proxops_plant", token=GUID, variables=variables,
                    interfaces={"CoSimulation": cs}, description=_DESCRIPTION,
                    generation_tool=_GENERATION_TOOL, log_categories=_LOG_CATEGORIES,
                    default_experiment={"startTime": "0", "stopTime": "10", "stepSize": "0.01"},
                    source_files=source_files, outputs=outputs, initial_unknowns=outputs,
                    event_indicators=0)


def model_description_fmi2(model_identifier: str, source_files: list[str] | None = None) -> str:
    return _model_description(2, model_identifier, source_files or ())


def model_description_fmi3(model_identifier: str) -> str:
    return _model_description(3, model_identifier)


def value_references() -> dict[str, int]:
    """Scalar name -> value reference (tests and the benchmark use it)."""
    return {name: vr0 + k for v, vr0, _ in layout() for k, name in enumerate(v.scalar_names())}


# --- the plant slot contract (units/plant/contract.toml) ----------------------

#: outputs that are this unit's extras, not part of the slot contract
EXTRA_OUTPUTS = ("p_tot_I", "L_tot_I", "self_clearance", "u_slosh_C", "f_slosh_now", "theta_flex", "theta_array",
                 "r_moon_I")
_FRAMES = ("O", "I", "C", "T", "E", "G")


def _frame(name: str) -> str | None:
    last = name.rsplit("_", 1)[-1]
    return last if "_" in name and last in _FRAMES and not name.startswith("q_") else None


def contract_toml() -> str:
    """The slot contract text, generated so it cannot drift from the FMU."""
    def val(x):
        return "true" if x is True else "false" if x is False else repr(float(x))

    out = ['# Generated by units/plant/variables.py (contract_toml) -- edit the table there.',
           'slot = "plant"',
           'summary = "Truth dynamics: chaser + 7-DoF arm + target in relative orbit; actuator '
           'wrenches in, poses, twists, IMU truth, capture/contact flags and diagnostics out"',
           "default_step_s = 0.01", ""]
    # the behavioural check (units/plant/behaviour.py): momentum is conserved only
    # without external forces, so orbital gravity and its gradient are off
    out += ["[behaviour]", 'checks = ["proxops.units.plant.behaviour:momentum_conserved"]',
            "momentum_ports = [\"p_tot_O\", \"L_tot_O\"]", "",
            "[behaviour.parameters]", "gravity = false", "gravity_gradient = false", ""]
    for v in VARIABLES:
        if v.causality == "parameter" or v.name in EXTRA_OUTPUTS:
            continue
        out += ["[[port]]", f'name = "{v.name}"', f'causality = "{v.causality}"', f'type = "{v.type}"']
        if v.size > 1:
            out.append(f"size = {v.size}")
        if v.unit and v.type == "Real":
            out.append(f'unit = "{v.unit}"')
        frame = _frame(v.name)
        if frame:
            out.append(f'frame = "{frame}"')
        if v.causality == "input":
            start = v.start if v.size > 1 else v.start[0]
            out.append(f"start = [{', '.join(val(s) for s in start)}]" if v.size > 1 else f"start = {val(start)}")
        out.append(f"description = {_toml_str(v.description)}")
        out.append("")
    return "\n".join(out)


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


if __name__ == "__main__":
    import sys
    if sys.argv[1:] == ["contract"]:
        print(contract_toml(), end="")


def parameter_table_md() -> str:
    """Markdown table of every parameter with its neutral default (for README.md)."""
    def fmt(v: Var) -> str:
        if v.type == "Boolean":
            return "true" if v.start[0] else "false"
        if v.type == "Integer":
            return str(int(v.start[0]))
        vals = [f"{x:.6g}" for x in v.start]
        return vals[0] if len(vals) == 1 else "[" + ", ".join(vals) + "]"

    rows = ["| parameter | unit | default | meaning |", "| --- | --- | --- | --- |"]
    for v in VARIABLES:
        if v.causality == "parameter":
            unit = v.unit or ("Boolean" if v.type == "Boolean" else "Integer")
            rows.append(f"| `{v.name}` | {unit} | {fmt(v)} | {v.description} |")
    return "\n".join(rows) + "\n"
