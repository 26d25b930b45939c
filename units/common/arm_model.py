"""Chaser + 7-DoF arm as a pinocchio free-flyer model, and plain forward kinematics.

The arm's kinematic description (:class:`Arm`) lives here, so the controller's
nominal model, the navigation's and the camera's kinematics and the plant FMU
share one convention (written down in units/plant/README.md: joint frames offset
along the previous z axis, never rotated, axes z-y-z-y-z-y-z).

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

from typing import TYPE_CHECKING

from . import quaternion as quat

if TYPE_CHECKING:  # the bus and target descriptions a caller passes
    from .spacecraft import Chaser, Target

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


def se3(r, q_parent_child) -> pin.SE3:
    """pinocchio placement of a child frame at r (parent coords) with attitude q."""
    return pin.SE3(quat.dcm(q_parent_child), np.asarray(r, dtype=float))


def _joint_model(axis: str):
    return {"y": pin.JointModelRY, "z": pin.JointModelRZ}[axis]()


def rigid_bus_inertia(chaser: Chaser) -> pin.Inertia:
    """Bus inertia with the propellant frozen (Table 4 totals), about C's origin."""
    return pin.Inertia(chaser.mass_kg, np.asarray(chaser.r_Ccom_C, dtype=float),
                       np.asarray(chaser.inertia_C, dtype=float))


def target_inertia(target: Target) -> pin.Inertia:
    """Target with rigid panels, about T (its CoM), in T."""
    return pin.Inertia(target.mass_kg, np.zeros(3), target.inertia_T)


def build_model(chaser: Chaser, target: Target | None = None, r_T_E=None, q_E_T=None) -> pin.Model:
    """Free-flyer model: root joint frame = C, then J1..J7; frames A0, E, CS, AS.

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
    model.addFrame(pin.Frame("CS", root, 0, se3(chaser.r_CS_C, chaser.q_C_CS),
                             pin.FrameType.OP_FRAME))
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
    model.addFrame(pin.Frame("AS", parent, 0, ee * se3(chaser.r_AS_E, chaser.q_E_AS),
                             pin.FrameType.OP_FRAME))
    if target is not None:
        if r_T_E is None or q_E_T is None:
            raise ValueError("build_model: attaching the target needs r_T_E and q_E_T")
        T_in_7 = ee * se3(r_T_E, q_E_T)
        model.appendBodyToJoint(parent, target_inertia(target), T_in_7)
        model.addFrame(pin.Frame("T", parent, 0, T_in_7, pin.FrameType.OP_FRAME))
        model.addFrame(pin.Frame("G", parent, 0, T_in_7 * se3(target.r_G_T, target.q_T_G),
                                 pin.FrameType.OP_FRAME))
    return model


def grasp_pose_in_E(target: Target) -> tuple[np.ndarray, np.ndarray]:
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


def grasp_point_O(target: Target, r_T_O, q_O_T) -> tuple[np.ndarray, np.ndarray]:
    """Grasping point pose in O: (r_G_O, q_O_G)."""
    return (np.asarray(r_T_O, float) + quat.rotate(q_O_T, target.r_G_T),
            quat.mul(q_O_T, target.q_T_G))
