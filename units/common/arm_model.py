"""Chaser + 7-DoF arm as a pinocchio free-flyer model, and plain forward kinematics.

The bodies are plain data (:class:`Arm`, :class:`ChaserBody`,
:class:`TargetBody`) that each unit builds from its own FMU parameters, which the
scenario fills from its ``[system]`` table: the controller's nominal model, the
guidance's, the navigation's and the camera's kinematics share this one
description, and the C plant the same convention (units/plant/README.md):

* C is the geometric centre of the chaser bus; the bus CoM is at ``r_Ccom_C``.
* The arm is mounted at frame A0 (``r_A0_C``, ``q_C_A0``; the scenarios put it on
  the +x_C face with z_A0 = +x_C).
* Seven revolute joints, axes z-y-z-y-z-y-z (SRS). Joint frames are offset along
  the previous frame's z axis, never rotated (all joint placements are pure
  translations): J1 at A0, J2 at +li, J3 at +0, J4 at +l1 (elbow), J5 at +l2,
  J6 at +0 (wrist), J7 at +lf; the end-effector frame E is +lo beyond J7 with the
  J7 axes. ``q = 0`` is the fully stretched arm along z_A0 (singular).
* Body k is rigidly attached after joint k. Bodies 1, 3, 4, 6, 7 are solid
  cylinders carrying segments li, l1, l2, lf, lo (CoM half way); bodies 2 and 5
  are short joint housings (cylinder of length 2·radius, CoM at the joint).

pinocchio conventions used here (and by the plant's debug entry points):
configuration ``[r_C_W (3), quaternion x, y, z, w (4), q (7)]`` — note pinocchio is
scalar-LAST, our quaternions are scalar-first; velocity ``[v_C_C (3), w_C_C (3),
qd (7)]`` with v the velocity of the origin C expressed in C (pinocchio LOCAL).
The world frame W of the model is whatever frame the caller's poses are in
(O for the controller, which neglects the orbital terms, §3.3).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from . import quaternion as quat

JOINT_NAMES = tuple(f"J{k}" for k in range(1, 8))
# joint k rotates about this axis of its own frame (SRS: z-y-z-y-z-y-z)
JOINT_AXES = ("z", "y", "z", "y", "z", "y", "z")
# z_A0 = +x_C: a +90 deg rotation about y_C maps z onto x.
Q_Z_TO_X = quat.from_axis_angle([0.0, 1.0, 0.0], np.pi / 2)


def _vec(values) -> np.ndarray:
    return np.array(values, dtype=float)


def cylinder_inertia(mass_kg: float, radius_m: float, length_m: float) -> np.ndarray:
    """Inertia (kg m^2) about the CoM of a solid cylinder whose axis is z."""
    i_axial = 0.5 * mass_kg * radius_m**2
    i_trans = mass_kg * (3.0 * radius_m**2 + length_m**2) / 12.0
    return np.diag([i_trans, i_trans, i_axial])


def inertia_matrix(entries6) -> np.ndarray:
    """3×3 inertia tensor from its entries ``[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]``
    (the plant's and the scenarios' order; the off-diagonal values are the
    tensor's entries as they stand)."""
    xx, yy, zz, xy, xz, yz = (float(v) for v in entries6)
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


@dataclass(frozen=True)
class Arm:
    """7-DoF SRS arm. Lengths from Table 4; masses, radius and mount assumed."""

    li_m: float
    l1_m: float
    l2_m: float
    lf_m: float
    lo_m: float
    link_masses_kg: tuple[float, ...]
    link_radius_m: float
    r_A0_C: np.ndarray
    q_C_A0: np.ndarray = field(default_factory=lambda: Q_Z_TO_X.copy())
    tau_max_Nm: float = 10.0  # paper §2.2

    @classmethod
    def kinematic(cls, lengths_m, r_A0_C, q_C_A0, link_radius_m: float = 0.0) -> "Arm":
        """An arm for kinematics only (forward kinematics, link capsules): no masses."""
        return cls(*np.asarray(lengths_m, float), link_masses_kg=(0.0,) * 7,
                   link_radius_m=float(link_radius_m), r_A0_C=np.asarray(r_A0_C, float),
                   q_C_A0=quat.normalize(q_C_A0))

    @property
    def lengths_m(self) -> np.ndarray:
        """[li, l1, l2, lf, lo] (m)."""
        return _vec([self.li_m, self.l1_m, self.l2_m, self.lf_m, self.lo_m])

    @property
    def reach_m(self) -> float:
        return float(self.lengths_m.sum())

    def joint_offsets_m(self) -> np.ndarray:
        """z offset (m) of joint k's frame in the frame of body k-1 (J1: in A0);
        index 7 is the end-effector E in the frame of body 7."""
        return _vec([0.0, self.li_m, 0.0, self.l1_m, self.l2_m, 0.0, self.lf_m, self.lo_m])

    def segment_lengths_m(self) -> np.ndarray:
        """Length (m) of the segment each body carries (0 for the housings 2, 5)."""
        return _vec([self.li_m, 0.0, self.l1_m, self.l2_m, 0.0, self.lf_m, self.lo_m])

    def link_com_m(self, k: int) -> np.ndarray:
        """CoM of body k (0-based) in its own (joint) frame."""
        return _vec([0.0, 0.0, 0.5 * self.segment_lengths_m()[k]])

    def link_inertia(self, k: int) -> np.ndarray:
        """Inertia of body k (0-based) about its CoM, in its frame (kg m^2)."""
        length = self.segment_lengths_m()[k]
        if length == 0.0:  # joint housing: a cylinder as long as it is wide
            length = 2.0 * self.link_radius_m
        return cylinder_inertia(self.link_masses_kg[k], self.link_radius_m, length)


@dataclass(frozen=True)
class ChaserBody:
    """The chaser as a model sees it: the bus (propellant frozen) and its arm."""

    mass_kg: float          # bus, propellant included, arm excluded
    r_Ccom_C: np.ndarray    # bus CoM relative to C, in C
    inertia_C: np.ndarray   # 3×3 about the bus CoM, in C
    arm: Arm


@dataclass(frozen=True)
class TargetBody:
    """The target as one rigid body (panels at rest) with its grasping frame G."""

    mass_kg: float
    inertia_T: np.ndarray   # 3×3 about T (its CoM), in T
    r_G_T: np.ndarray
    q_T_G: np.ndarray


def se3(r, q_parent_child) -> pin.SE3:
    """pinocchio placement of a child frame at r (parent coords) with attitude q."""
    return pin.SE3(quat.dcm(q_parent_child), np.asarray(r, dtype=float))


def _joint_model(axis: str):
    return {"y": pin.JointModelRY, "z": pin.JointModelRZ}[axis]()


def rigid_bus_inertia(chaser: ChaserBody) -> pin.Inertia:
    """Bus inertia with the propellant frozen, about C's origin."""
    return pin.Inertia(chaser.mass_kg, np.asarray(chaser.r_Ccom_C, dtype=float),
                       np.asarray(chaser.inertia_C, dtype=float))


def target_inertia(target: TargetBody) -> pin.Inertia:
    """Target with rigid panels, about T (its CoM), in T."""
    return pin.Inertia(target.mass_kg, np.zeros(3), target.inertia_T)


def build_model(chaser: ChaserBody, target: TargetBody | None = None, r_T_E=None, q_E_T=None) -> pin.Model:
    """Free-flyer model: root joint frame = C, then J1..J7; frames C, A0, E.

    With ``target`` (and its pose in E), the target is rigidly attached to body 7
    (the stacked, post-capture model) and frames T and G are added.
    """
    arm = chaser.arm
    model = pin.Model()
    model.name = "chaser_arm"
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(root, rigid_bus_inertia(chaser), pin.SE3.Identity())
    model.addFrame(pin.Frame("C", root, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    mount = se3(arm.r_A0_C, arm.q_C_A0)
    model.addFrame(pin.Frame("A0", root, 0, mount, pin.FrameType.OP_FRAME))
    offsets = arm.joint_offsets_m()
    parent = root
    for k in range(7):
        placement = mount if k == 0 else pin.SE3(np.eye(3), np.array([0.0, 0.0, offsets[k]]))
        jid = model.addJoint(parent, _joint_model(JOINT_AXES[k]), placement, JOINT_NAMES[k],
                             max_effort=np.full(1, arm.tau_max_Nm),
                             max_velocity=np.full(1, 10.0),
                             min_config=np.full(1, -4 * np.pi), max_config=np.full(1, 4 * np.pi))
        body = pin.Inertia(arm.link_masses_kg[k], arm.link_com_m(k), arm.link_inertia(k))
        model.appendBodyToJoint(jid, body, pin.SE3.Identity())
        parent = jid
    ee = pin.SE3(np.eye(3), np.array([0.0, 0.0, offsets[7]]))
    model.addFrame(pin.Frame("E", parent, 0, ee, pin.FrameType.OP_FRAME))
    if target is not None:
        if r_T_E is None or q_E_T is None:
            raise ValueError("build_model: attaching the target needs r_T_E and q_E_T")
        T_in_7 = ee * se3(r_T_E, q_E_T)
        model.appendBodyToJoint(parent, target_inertia(target), T_in_7)
        model.addFrame(pin.Frame("T", parent, 0, T_in_7, pin.FrameType.OP_FRAME))
        model.addFrame(pin.Frame("G", parent, 0, T_in_7 * se3(target.r_G_T, target.q_T_G),
                                 pin.FrameType.OP_FRAME))
    return model


def grasp_pose_in_E(target: TargetBody) -> tuple[np.ndarray, np.ndarray]:
    """Pose (r_T_E, q_E_T) of the target when E coincides with G (ideal capture)."""
    q_G_T = quat.conj(target.q_T_G)
    r_T_G = -quat.rotate(q_G_T, target.r_G_T)
    return r_T_G, q_G_T


# --- configuration helpers -----------------------------------------------------

def pin_configuration(r_C_W, q_W_C, q_rad) -> np.ndarray:
    """pinocchio q vector from a base pose (scalar-first quaternion) and joint angles."""
    qw = quat.normalize(q_W_C)
    return np.concatenate((np.asarray(r_C_W, float), qw[1:], qw[:1], np.asarray(q_rad, float)))


def pin_velocity(v_C_W, w_CW_C, qd_rad_s, q_W_C) -> np.ndarray:
    """pinocchio v vector: base velocity v_C_W (in W) turned into C, body rate in C."""
    v_C_C = quat.rotate(quat.conj(q_W_C), v_C_W)
    return np.concatenate((v_C_C, np.asarray(w_CW_C, float), np.asarray(qd_rad_s, float)))


# --- plain forward kinematics (no pinocchio), for navigation and tests ---------

def _axis_rotation(axis: str, angle_rad: float) -> np.ndarray:
    return quat.from_axis_angle([0.0, 1.0, 0.0] if axis == "y" else [0.0, 0.0, 1.0], angle_rad)


def joint_frames_C(arm: Arm, q_rad) -> list[tuple[np.ndarray, np.ndarray]]:
    """Poses (r_Jk_C, q_C_Jk) of the seven body frames (after each joint) and,
    last, of E — eight entries, all in C."""
    q_rad = np.asarray(q_rad, dtype=float)
    if q_rad.shape != (7,):
        raise ValueError(f"joint_frames_C: expected 7 joint angles, got shape {q_rad.shape}")
    offsets = arm.joint_offsets_m()
    r = np.asarray(arm.r_A0_C, dtype=float).copy()
    q_C = np.asarray(arm.q_C_A0, dtype=float).copy()
    frames = []
    for k in range(7):
        if k > 0:
            r = r + quat.rotate(q_C, [0.0, 0.0, offsets[k]])
        q_C = quat.mul(q_C, _axis_rotation(JOINT_AXES[k], q_rad[k]))
        frames.append((r.copy(), q_C.copy()))
    r = r + quat.rotate(q_C, [0.0, 0.0, offsets[7]])
    frames.append((r, q_C.copy()))
    return frames


def end_effector_C(arm: Arm, q_rad) -> tuple[np.ndarray, np.ndarray]:
    """End-effector pose in C: (r_E_C, q_C_E)."""
    return joint_frames_C(arm, q_rad)[-1]


def end_effector_O(arm: Arm, r_C_O, q_O_C, q_rad) -> tuple[np.ndarray, np.ndarray]:
    """End-effector pose in O from the base pose and joint angles: (r_E_O, q_O_E)."""
    r_E_C, q_C_E = end_effector_C(arm, q_rad)
    return np.asarray(r_C_O, float) + quat.rotate(q_O_C, r_E_C), quat.mul(q_O_C, q_C_E)


def grasp_point_O(target: TargetBody, r_T_O, q_O_T) -> tuple[np.ndarray, np.ndarray]:
    """Grasping point pose in O: (r_G_O, q_O_G)."""
    return (np.asarray(r_T_O, float) + quat.rotate(q_O_T, target.r_G_T),
            quat.mul(q_O_T, target.q_T_G))
