"""The decoupled baseline law (paper §1), written symbolically in CasADi.

What "decoupled" means here: independent loops that ignore each other's
dynamics — the arm's reaction on the bus and the bus motion under the arm are
disturbances, not modelled terms (the opposite of Eq. 1's combined law). The
references are the guidance's (units/guidance), the same ones the combined
law tracks, so a comparison of the two compares laws, not guidance:

* bus position: PD in O about the guidance's bus reference, scaled by the
  nominal bus mass, plus the reference acceleration; F = 0 post-capture;
* bus attitude: quaternion PD about the reference attitude, scaled by the
  nominal bus inertia (diagonal), plus the reference angular acceleration;
* arm, phase A: joint-space PD scaled by **constant** nominal joint inertias
  (no coupling, no Coriolis, no base compensation), its set point one
  damped-least-squares IK step from the measured joints towards the guidance's
  end-effector reference (pose and twist; the twist taken relative to the bus:
  no base-motion compensation either). A PD on the guidance's joint references
  instead was tried and is not used: near the wrist's aligned pose (joints 5
  and 7 nearly collinear, SC2 at ≈ 10 s) their opposite twisting mode has only
  link 6's inertia, far below the constant nominal ones, and the loop goes
  unstable; the IK set point leaves that null-space mode alone;
* arm, phase B: joint-space PD about the guidance's held joint references,
  scaled by the stack's constant inertias, with the phase-B gains.

The expressions are turned into plain C by CasADi's code generator
(:func:`generate`); the law's side of the shared FMI glue (``src/model.c``)
holds the variables and reads the phase input, the shared glue runs the FMI
state machine. CasADi's own FMU export
(``DaeBuilder.export_fmu``) was tried first and is not used: it produces model
exchange only and no Integer inputs or outputs (the slot's ``phase``), CasADi
3.8.2.

All vectors are flat ``[...]`` columns; the layouts are the tables below, which
the build also writes into ``layout.h`` for the C glue and into the
modelDescription.
"""
from __future__ import annotations

from pathlib import Path

import casadi as ca

from proxops.units.common.contract import find_contract

# Optional inputs of the control slot this law does not read: the FMU does not
# have them (a master wires it without them). The target and grasp-point
# estimates (the law has no stacked model) and the joint acceleration reference
# (no feed-forward through a model), and the wheels' momentum (no momentum
# management). The navigation's fix flag tc_valid it reads, in the C glue.
IGNORED_INPUTS = ("r_T_O_est", "v_T_O_est", "q_O_T_est", "w_TO_T_est",
                  "r_G_O_est", "v_G_O_est", "q_O_G_est", "w_GO_G_est", "qdd_ref",
                  "h_rw_C")
# (name, size, unit) — the Real inputs of the control slot it reads, in contract
# order (the layout of the flat input vector); the Integer `phase` is the glue's
INPUTS = [(p.name, p.size, p.unit) for p in find_contract("control").inputs
          if p.type == "Real" and p.name not in IGNORED_INPUTS]
# set by the C glue from the phase input: 1 post-capture (phase B), else 0
STATE = [("post_capture", 1, "1")]
# (name, size, unit, start value, description). The spacecraft's values are the
# scenario's: a law swapped into the control slot gets the system's values it
# has a parameter for (scenarios/base/capture.toml, [instance.control]); their
# start values are placeholders, not a spacecraft (unit mass and inertias, 1 m
# segments, identity mount, unit gains), so that the FMU runs standalone. Its
# gains and constant joint inertias for a spacecraft are the scenario's too:
# [instance.control] replacement_tuning.control_decoupled, what `--replace
# control=control_decoupled` gives it.
PARAMETERS = [
    ("m_C_kg", 1, "kg", [1.0], "nominal bus mass (system.chaser.m_kg)"),
    ("I_C_C", 6, "kg.m2", [1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
     "nominal bus inertia [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (system.chaser.I_C_C); the law uses its diagonal"),
    ("arm_lengths_m", 5, "m", [1.0] * 5, "li, l1, l2, lf, lo (system.arm.lengths_m)"),
    ("r_A0_C", 3, "m", [0.0, 0.0, 0.0], "arm mount point in C (system.arm.r_A0_C)"),
    ("q_C_A0", 4, "1", [1.0, 0.0, 0.0, 0.0], "arm mount attitude (system.arm.q_C_A0)"),
    ("kp_pos", 3, "1/s2", [1.0, 1.0, 1.0], "bus position stiffness per unit mass"),
    ("kd_pos", 3, "1/s", [2.0, 2.0, 2.0], "bus position damping per unit mass"),
    ("kp_att", 3, "1/s2", [1.0, 1.0, 1.0], "bus attitude stiffness per unit inertia"),
    ("kd_att", 3, "1/s", [2.0, 2.0, 2.0], "bus attitude damping per unit inertia"),
    # The constant joint inertias are derived from a spacecraft at its start pose
    # (the tests compute them from a scenario, units/common/tests/scenario_data.py,
    # and check the scenario's values against that)
    ("joint_inertia", 7, "kg.m2", [1.0] * 7,
     "constant nominal joint inertias scaling the joint PD (free base eliminated, start pose)"),
    ("kp_joint_A", 7, "1/s2", [1.0] * 7, "phase A joint stiffness per unit inertia"),
    ("kd_joint_A", 7, "1/s", [2.0] * 7, "phase A joint damping per unit inertia"),
    ("ik_damping", 1, "1", [0.01], "damped-least-squares regularisation of the IK step"),
    ("kp_att_B", 3, "1/s2", [0.0, 0.0, 0.0], "phase B bus attitude stiffness per unit inertia"),
    ("kd_att_B", 3, "1/s", [0.02, 0.02, 0.04], "phase B bus rate damping per unit inertia"),
    ("joint_inertia_B", 7, "kg.m2", [1.0] * 7,
     "constant nominal joint inertias post-capture (the stack, free base eliminated, start pose)"),
    # Table 9's gains, made for the combined law, destabilise this one (the
    # stack's joint coupling it ignores). The SC2 values of the tuning procedure
    # (docs/campaigns.md): kd 0.3 1/s, the largest rate gain of its list the
    # stack's light internal mode leaves bounded without drives, and kp 2 1/s2,
    # the first of its kp ladder stiff enough for the drives' position-loop
    # integral on the nominal plant (kp 0.1 lets it wind the stack up: 0.26 rad
    # 60 s after the switch; kp 1: 0.23 rad).
    ("kp_joint_B", 7, "1/s2", [2.0] * 7, "phase B joint stiffness per unit inertia"),
    ("kd_joint_B", 7, "1/s", [0.3] * 7, "phase B joint damping per unit inertia"),
    ("rw_torque_limit_Nm", 1, "N.m", [0.0],
     "per-axis wheel torque before the thrusters take the rest (system.wheels.torque_max_Nm)"),
]
JOINT_AXES = "zyzyzyz"
OUTPUTS = [
    ("F_cmd_C", 3, "N"), ("tau_cmd_C", 3, "N.m"), ("tau_rw_cmd_C", 3, "N.m"), ("tau_q_cmd", 7, "N.m"),
    ("M_cmd_C", 3, "N.m"),
]


def _split(vec, table):
    out, k = {}, 0
    for row in table:
        name, size = row[0], row[1]
        out[name] = vec[k:k + size]
        k += size
    return out


def size(table) -> int:
    return sum(row[1] for row in table)


# --- quaternion algebra (scalar first, Hamilton; as units/common/quaternion.py) ---

def qmul(p, q):
    pw, pv, qw, qv = p[0], p[1:4], q[0], q[1:4]
    return ca.vertcat(pw * qw - ca.dot(pv, qv), pw * qv + qw * pv + ca.cross(pv, qv))


def qconj(q):
    return ca.vertcat(q[0], -q[1:4])


def qrot(q, v):
    return qmul(qmul(q, ca.vertcat(0, v)), qconj(q))[1:4]


def qaxis(axis: str, angle):
    e = {"y": ca.DM([0, 1, 0]), "z": ca.DM([0, 0, 1])}[axis]
    return ca.vertcat(ca.cos(angle / 2), ca.sin(angle / 2) * e)


def qlog(q):
    """Rotation vector of a unit quaternion (shortest rotation), smooth at zero."""
    s = ca.if_else(q[0] < 0, -1, 1)
    w, v = s * q[0], s * q[1:4]
    n = ca.sqrt(ca.dot(v, v) + 1e-24)
    return 2 * ca.atan2(n, w) / n * v


def qexp(phi):
    a = ca.sqrt(ca.dot(phi, phi) + 1e-24)
    return ca.vertcat(ca.cos(a / 2), ca.sin(a / 2) / a * phi)


def normalize(q):
    return q / ca.norm_2(q)


# --- kinematics ---------------------------------------------------------------

def arm_kinematics(q, r_C_O, q_O_C, lengths, r_A0_C, q_C_A0):
    """End-effector pose in O and the 6×7 Jacobian (in O) of E relative to the bus.

    Same convention as units/common/arm_model.py: joint frames offset along the
    previous frame's z by [0, li, 0, l1, l2, 0, lf], E at +lo beyond joint 7.
    """
    li, l1, l2, lf, lo = (lengths[i] for i in range(5))
    offsets = [0, li, 0, l1, l2, 0, lf]
    r = r_C_O + qrot(q_O_C, r_A0_C)
    att = qmul(q_O_C, q_C_A0)
    origins, axes = [], []
    for k in range(7):
        if k > 0:
            r = r + qrot(att, ca.vertcat(0, 0, offsets[k]))
        axis_local = ca.DM([0, 1, 0]) if JOINT_AXES[k] == "y" else ca.DM([0, 0, 1])
        origins.append(r)
        axes.append(qrot(att, axis_local))
        att = qmul(att, qaxis(JOINT_AXES[k], q[k]))
    r_E = r + qrot(att, ca.vertcat(0, 0, lo))
    J_lin = ca.horzcat(*[ca.cross(axes[k], r_E - origins[k]) for k in range(7)])
    J_ang = ca.horzcat(*axes)
    return r_E, att, ca.vertcat(J_lin, J_ang)


def split_torque(M, limit):
    rw = ca.fmin(ca.fmax(M, -limit), limit)
    return rw, M - rw


# --- the law ------------------------------------------------------------------

def build_function() -> ca.Function:
    u = ca.SX.sym("u", size(INPUTS))
    x = ca.SX.sym("x", size(STATE))
    p = ca.SX.sym("p", size(PARAMETERS))
    U, X, P = _split(u, INPUTS), _split(x, STATE), _split(p, PARAMETERS)
    post = X["post_capture"] > 0.5
    q_O_C = normalize(U["q_O_C_est"])
    w_C = U["w_CO_C_est"]

    # bus attitude (both phases, own gains per phase): PD about the reference
    # attitude C_d, rate error desired minus actual, reference acceleration fed forward
    q_C_Cd = qmul(qconj(q_O_C), normalize(U["q_O_C_ref"]))
    q_C_Cd = ca.if_else(q_C_Cd[0] < 0, -q_C_Cd, q_C_Cd)
    w_d_C = qrot(q_C_Cd, U["w_CO_C_ref"])
    kp_att = ca.if_else(post, P["kp_att_B"], P["kp_att"])
    kd_att = ca.if_else(post, P["kd_att_B"], P["kd_att"])
    M_C = P["I_C_C"][0:3] * (2 * kp_att * q_C_Cd[0] * q_C_Cd[1:4] + kd_att * (w_d_C - w_C)
                           + qrot(q_C_Cd, U["dw_CO_C_ref"]))

    # bus position (phase A only: F = 0 post-capture)
    a_O = (P["kp_pos"] * (U["r_C_O_ref"] - U["r_C_O_est"]) + P["kd_pos"] * (U["v_C_O_ref"] - U["v_C_O_est"])
           + U["a_C_O_ref"])
    F_C = ca.if_else(post, ca.DM.zeros(3), P["m_C_kg"] * qrot(qconj(q_O_C), a_O))

    # arm, phase A: IK set point towards the guidance's end-effector reference
    r_E, q_O_E, J = arm_kinematics(U["q_est"], U["r_C_O_est"], q_O_C,
                                   P["arm_lengths_m"], P["r_A0_C"], P["q_C_A0"])
    q_E_ref = normalize(U["q_O_E_ref"])
    e_att_O = qrot(q_O_E, qlog(qmul(qconj(q_O_E), q_E_ref)))
    e_pose = ca.vertcat(U["r_E_O_ref"] - r_E, e_att_O)
    v_pose = ca.vertcat(U["v_E_O_ref"], qrot(q_E_ref, U["w_EO_E_ref"]))  # no base compensation
    JJt = ca.mtimes(J, J.T) + P["ik_damping"] ** 2 * ca.DM.eye(6)
    dq_set = ca.mtimes(J.T, ca.solve(JJt, e_pose))   # joint error to the IK set point
    qd_set = ca.mtimes(J.T, ca.solve(JJt, v_pose))
    tau_A = P["joint_inertia"] * (P["kp_joint_A"] * dq_set + P["kd_joint_A"] * (qd_set - U["qd_est"]))
    # arm, phase B: joint PD about the guidance's (held) joint references
    tau_B = P["joint_inertia_B"] * (P["kp_joint_B"] * (U["q_ref"] - U["q_est"])
                                    + P["kd_joint_B"] * (U["qd_ref"] - U["qd_est"]))
    tau_q = ca.if_else(post, tau_B, tau_A)

    tau_rw, tau_thr = split_torque(M_C, P["rw_torque_limit_Nm"])
    tau_thr = ca.if_else(post, ca.DM.zeros(3), tau_thr)   # wheels only post-capture
    y = ca.vertcat(F_C, tau_thr, tau_rw, tau_q, M_C)
    return ca.Function("decoupled_law", [u, x, p], [y], ["u", "x", "p"], ["y"])


def generate(out_dir: Path) -> Path:
    """Write decoupled_gen.c (CasADi-generated, with header) into out_dir."""
    out_dir.mkdir(parents=True, exist_ok=True)
    gen = ca.CodeGenerator("decoupled_gen.c", {"with_header": True, "casadi_real": "double",
                                                "casadi_int": "long long int"})
    gen.add(build_function())
    gen.generate(str(out_dir) + "/")
    return out_dir / "decoupled_gen.c"
