"""The GNC's own (nominal) model of the chaser + arm (and, after capture, the stack).

Built with the shared builder :func:`proxops.units.common.arm_model.build_model`
from the *nominal* parameters of the guidance and control units (declared here
once, :func:`arm_parameters`, :func:`body_parameters`, and filled by the scenario
from its ``[system]`` table), which are separate from the plant's true ones: a
Monte Carlo campaign perturbs the plant alone (docs/campaigns.md). The guidance
uses its kinematics (forward kinematics, Jacobians), the computed-torque law
its dynamics (Ĥ, Ĉ).

The parameters' start values describe no spacecraft (placeholders, see
below); a bad value stops set-up with one line naming the parameter.

Ordering. pinocchio's free-flyer velocity is the body twist ``[v_C (3), w_C (3)]``
in C followed by ``qd (7)``; the paper's Eq. 1 orders ``[w, v, qd]`` and
``[M_C, F_C, tau]``. Everything here stays in pinocchio order (index slices
``LIN``, ANG``, ``JNT``); only the documentation speaks the paper's order. Both
use body (C) components, so the two differ by a permutation only.

The model world frame is O, with no gravity: Ĉ excludes the orbital terms
(paper §3.3, they are accounted for when the gains are tuned).
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from proxops.units.common import arm_model, quaternion as quat
from proxops.units.common.arm_model import Arm, ChaserBody, TargetBody
from proxops.units.common.fmu_slave import Param

LIN = slice(0, 3)   # base linear velocity / force rows (pinocchio order)
ANG = slice(3, 6)   # base angular velocity / torque rows
JNT = slice(6, 13)  # joints
N_V = 13
_LOWER: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _strict_lower(n: int):
    """Indices of the strictly lower triangle of an n x n matrix (built once per n)."""
    if n not in _LOWER:
        _LOWER[n] = np.tril_indices(n, -1)
    return _LOWER[n]


class NominalModel:
    """pinocchio model + reused data; poses are in O, base twist in C."""

    def __init__(self, chaser: ChaserBody, target: TargetBody | None = None, r_T_E=None, q_E_T=None):
        self.chaser = chaser
        self.model = arm_model.build_model(chaser, target, r_T_E, q_E_T)
        self.model.gravity = pin.Motion.Zero()
        self.data = self.model.createData()
        self.ee_id = self.model.getFrameId("E")
        self.stacked = target is not None

    # -- configuration ------------------------------------------------------
    @staticmethod
    def configuration(r_C_O, q_O_C, q_rad) -> np.ndarray:
        return arm_model.pin_configuration(r_C_O, q_O_C, q_rad)

    @staticmethod
    def velocity(v_C_O, w_CO_C, qd_rad_s, q_O_C) -> np.ndarray:
        return arm_model.pin_velocity(v_C_O, w_CO_C, qd_rad_s, q_O_C)

    # -- dynamics -----------------------------------------------------------
    def mass_matrix(self, q_pin: np.ndarray) -> np.ndarray:
        """Ĥ (13×13, pinocchio order), symmetric (CRBA fills the upper triangle)."""
        H = pin.crba(self.model, self.data, q_pin)
        # = np.triu(H) + np.triu(H, 1).T, element for element (each is its upper
        # value + 0.0), without building two masked copies
        S = H.copy()
        lower = _strict_lower(S.shape[0])
        S[lower] = S.T[lower]
        S += 0.0
        return S

    def bias(self, q_pin: np.ndarray, v_pin: np.ndarray) -> np.ndarray:
        """Ĉ (13): Coriolis and centrifugal generalised forces, no gravity, no orbit."""
        return pin.nonLinearEffects(self.model, self.data, q_pin, v_pin).copy()

    # -- kinematics ---------------------------------------------------------
    def end_effector(self, q_pin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(r_E_O, q_O_E) of the configuration."""
        pin.framesForwardKinematics(self.model, self.data, q_pin)
        oMe = self.data.oMf[self.ee_id]
        return oMe.translation.copy(), quat.from_dcm(oMe.rotation)

    def arm_jacobian(self, q_pin: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(J_E, r_E_O, R_O_E): the 6×7 arm Jacobian mapping qd to the twist of E
        *relative to the base* in E coordinates, ``[v; w]`` (pinocchio LOCAL order),
        and the end-effector pose. The base columns are dropped: they carry the
        base motion, which the guidance accounts for separately."""
        # computeFrameJacobian alone leaves data.oMf stale: do the kinematics,
        # update the one frame, then read its Jacobian.
        pin.computeJointJacobians(self.model, self.data, q_pin)
        oMe = pin.updateFramePlacement(self.model, self.data, self.ee_id)
        J = pin.getFrameJacobian(self.model, self.data, self.ee_id, pin.LOCAL)
        return J[:, JNT].copy(), oMe.translation.copy(), oMe.rotation.copy()

    def arm_jacobian_dot_times_qd(self, q_pin: np.ndarray, qd_rad_s: np.ndarray) -> np.ndarray:
        """J̇_E(q, qd) qd for the arm alone (base at rest), LOCAL, ``[lin; ang]``."""
        v = np.zeros(N_V)
        v[JNT] = qd_rad_s
        pin.forwardKinematics(self.model, self.data, q_pin, v, np.zeros(N_V))
        pin.updateFramePlacements(self.model, self.data)
        # with zero acceleration the frame's spatial acceleration is exactly J̇ qd
        acc = pin.getFrameAcceleration(self.model, self.data, self.ee_id, pin.LOCAL)
        return acc.vector.copy()


# --- the nominal model's FMU parameters --------------------------------------------
#
# Start values are placeholders, not a spacecraft: unit masses and inertias, 1 m
# segments, identity mountings, so that the FMU runs standalone (an FMU must
# simulate with its start values, and the conformance checker steps it so). A
# unit still holding them warns once naming them (:func:`placeholders_left`);
# the scenarios fill every one from ``[system]``.
_PLACEHOLDERS = {
    "arm_lengths_m": [1.0] * 5, "m_link_kg": [1.0] * 7, "m_C_kg": 1.0,
    "I_C_C": [1.0, 1.0, 1.0, 0.0, 0.0, 0.0], "m_T_kg": 1.0, "I_T": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
}
_IDENTITY = [1.0, 0.0, 0.0, 0.0]


def arm_parameters() -> list[Param]:
    """The arm's kinematics: what the guidance needs (the law adds the masses)."""
    return [
        Param("arm_lengths_m", _PLACEHOLDERS["arm_lengths_m"], unit="m", min=0.0,
              description="nominal arm segment lengths [li, l1, l2, lf, lo] (system.arm.lengths_m)"),
        Param("r_A0_C", [0.0] * 3, unit="m", description="nominal arm mount A0 in C (system.arm.r_A0_C)"),
        Param("q_C_A0", _IDENTITY, unit="1",
              description="nominal arm mount attitude, scalar first (system.arm.q_C_A0)"),
    ]


def body_parameters() -> list[Param]:
    """Masses and inertias of the nominal chaser, arm and target (the law's dynamics)."""
    return [
        Param("m_C_kg", _PLACEHOLDERS["m_C_kg"], unit="kg", min=0.0,
              description="nominal bus mass, propellant included, arm excluded (system.chaser.m_kg)"),
        Param("I_C_C", _PLACEHOLDERS["I_C_C"], unit="kg.m2",
              description="nominal bus inertia about its CoM, in C: [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] "
                          "(system.chaser.I_C_C)"),
        Param("r_Ccom_C", [0.0] * 3, unit="m", description="nominal bus CoM in C (system.chaser.r_Ccom_C)"),
        Param("m_link_kg", _PLACEHOLDERS["m_link_kg"], unit="kg", min=0.0,
              description="nominal masses of arm bodies 1..7 (system.arm.m_link_kg)"),
        Param("r_link_m", 0.1, unit="m", min=0.0,
              description="radius of the nominal solid-cylinder links (system.arm.r_link_m)"),
        Param("m_T_kg", _PLACEHOLDERS["m_T_kg"], unit="kg", min=0.0,
              description="nominal target mass, panels included (system.target.m_kg)"),
        Param("I_T", _PLACEHOLDERS["I_T"], unit="kg.m2",
              description="nominal target inertia about T, panels at rest, row-major 3x3 (system.target.I_T)"),
        Param("r_G_T", [0.0] * 3, unit="m", description="grasping point G in T (system.target.r_G_T)"),
        Param("q_T_G", _IDENTITY, unit="1", description="attitude of G in T, scalar first (system.target.q_T_G)"),
    ]


def placeholders_left(p) -> str | None:
    """One line naming the parameters still at their placeholder start value, or None."""
    left = [name for name, value in _PLACEHOLDERS.items()
            if hasattr(p, name) and np.array_equal(np.asarray(getattr(p, name), float), value)]
    if not left:
        return None
    return (f"parameter{'s' if len(left) > 1 else ''} {', '.join(left)} at the placeholder start "
            f"value (no spacecraft): the scenario supplies them from its [system] table")


def _unit_quaternion(p, name: str) -> np.ndarray:
    q = np.asarray(getattr(p, name), dtype=float)
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > 1e-6:
        raise ValueError(f"parameter {name} = {q.tolist()} is not a unit quaternion (norm {norm:.3g})")
    return q


def _positive_definite(name: str, inertia: np.ndarray) -> np.ndarray:
    if not np.allclose(inertia, inertia.T) or np.min(np.linalg.eigvalsh(inertia)) <= 0.0:
        raise ValueError(f"parameter {name} = {np.ravel(inertia).tolist()} is not a positive definite "
                         f"inertia")
    return inertia


def arm_from_parameters(p, with_masses: bool = False) -> Arm:
    """The nominal arm from the unit's parameters (masses zero unless ``with_masses``)."""
    lengths = np.asarray(p.arm_lengths_m, dtype=float)
    if not np.all(lengths[1:3] > 0.0):
        raise ValueError(f"parameter arm_lengths_m = {lengths.tolist()}: the upper and lower arm "
                         f"(l1, l2) must be > 0")
    masses = tuple(float(m) for m in p.m_link_kg) if with_masses else (0.0,) * 7
    radius = float(p.r_link_m) if with_masses else 0.0
    if with_masses and (min(masses) <= 0.0 or radius <= 0.0):
        raise ValueError(f"parameters m_link_kg = {list(masses)}, r_link_m = {radius}: every arm body "
                         f"needs a mass and a radius > 0")
    return Arm(*(float(x) for x in lengths), link_masses_kg=masses, link_radius_m=radius,
               r_A0_C=np.asarray(p.r_A0_C, dtype=float).copy(), q_C_A0=_unit_quaternion(p, "q_C_A0").copy())


def kinematic_chaser(arm: Arm) -> ChaserBody:
    """A chaser for kinematics alone (the guidance): the arm on a massless bus."""
    return ChaserBody(0.0, np.zeros(3), np.zeros((3, 3)), arm)


def chaser_from_parameters(p) -> ChaserBody:
    """The nominal bus and arm (with masses) from the unit's parameters."""
    if not p.m_C_kg > 0.0:
        raise ValueError(f"parameter m_C_kg = {p.m_C_kg} kg must be > 0")
    inertia = _positive_definite("I_C_C", arm_model.inertia_matrix(p.I_C_C))
    return ChaserBody(float(p.m_C_kg), np.asarray(p.r_Ccom_C, dtype=float).copy(), inertia,
                      arm_from_parameters(p, with_masses=True))


def target_from_parameters(p) -> TargetBody:
    """The nominal target (one rigid body) from the unit's parameters."""
    if not p.m_T_kg > 0.0:
        raise ValueError(f"parameter m_T_kg = {p.m_T_kg} kg must be > 0")
    inertia = _positive_definite("I_T", np.asarray(p.I_T, dtype=float).reshape(3, 3).copy())
    return TargetBody(float(p.m_T_kg), inertia, np.asarray(p.r_G_T, dtype=float).copy(),
                      _unit_quaternion(p, "q_T_G").copy())
