"""Guidance planning (paper §3.6, §4): grasp-point prediction, end-effector trajectory, CLIK.

Timeline (Fig. 12): the arm starts at ``t_start``; until ``t_point`` a quintic
brings the end-effector to the *pre-grasp* pose (on the grasping point's z axis,
``d_pregrasp`` short of it, attitude aligned with G, at rest relative to G);
from ``t_point`` to ``t_grasp`` it approaches along z_G, so the arm camera
(looking along z_E) stays directed at the grasping point; at ``t_grasp`` E is on
G. Every control step the quintic is re-planned from the current reference
state to the pre-grasp pose predicted from the latest navigation estimates.

Joint references come from closed-loop inverse kinematics at velocity level
with the Moore–Penrose pseudo-inverse and a null-space joint-limit term; the
reference joint accelerations are computed analytically (J̇ from pinocchio),
never by differencing.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from proxops.units.common import quaternion as quat
from proxops.units.common.gnc import TargetEstimate
from proxops.units.common.nominal import NominalModel

from .trajectory import PoseQuintic, PoseState, Quintic


# --- target motion prediction ----------------------------------------------------

def predict_frame_on_target(est: TargetEstimate, dt_s: float, r_X_T, q_T_X) -> PoseState:
    """Pose and motion in O of a frame X fixed on the target, ``dt_s`` ahead.

    The target is propagated with constant translational velocity and constant
    body rate relative to O: over the ≤ 75 s horizons of the scenarios this is
    exact for a principal-axis tumble (SC2) and for an attitude-held target
    (SC1), and the re-planning every step absorbs what it misses.
    """
    q_O_T = quat.propagate(est.q_O_T, est.w_TO_T, dt_s)
    r_T_O = est.r_T_O + est.v_T_O * dt_s
    w_O = quat.rotate(q_O_T, est.w_TO_T)
    rho_O = quat.rotate(q_O_T, r_X_T)
    q_O_X = quat.mul(q_O_T, q_T_X)
    w_X = quat.rotate(quat.conj(q_T_X), est.w_TO_T)
    return PoseState(
        r_O=r_T_O + rho_O,
        v_O=est.v_T_O + quat.cross(w_O, rho_O),
        a_O=quat.cross(w_O, quat.cross(w_O, rho_O)),
        q_O_X=q_O_X,
        w_X=w_X,
        dw_X=np.zeros(3),
    )


def approach_pose(est: TargetEstimate, dt_s: float, standoff_m: float,
                  dstandoff_m_s: float = 0.0, ddstandoff_m_s2: float = 0.0) -> PoseState:
    """End-effector pose ``standoff_m`` short of G along z_G (E aligned with G),
    with the standoff changing at the given rate; ``dt_s`` ahead of the estimate."""
    r_G_T, q_T_G = est.grasp_point_in_T()
    g = predict_frame_on_target(est, dt_s, r_G_T, q_T_G)
    R_O_G = quat.dcm(g.q_O_X)
    w = g.w_X
    p = np.array([0.0, 0.0, -standoff_m])
    dp = np.array([0.0, 0.0, -dstandoff_m_s])
    ddp = np.array([0.0, 0.0, -ddstandoff_m_s2])
    return PoseState(
        r_O=g.r_O + R_O_G @ p,
        v_O=g.v_O + R_O_G @ (quat.cross(w, p) + dp),
        a_O=g.a_O + R_O_G @ (quat.cross(w, quat.cross(w, p)) + 2.0 * quat.cross(w, dp) + ddp),
        q_O_X=g.q_O_X,
        w_X=w,
        dw_X=np.zeros(3),
    )


# --- end-effector trajectory ----------------------------------------------------

@dataclass(frozen=True)
class Timeline:
    t_start_s: float
    t_point_s: float
    t_grasp_s: float

    def __post_init__(self):
        if not (self.t_start_s < self.t_point_s < self.t_grasp_s):
            raise ValueError(
                f"guidance timeline needs t_start < t_point < t_grasp, got "
                f"{self.t_start_s} s, {self.t_point_s} s, {self.t_grasp_s} s")


class EndEffectorGuidance:
    """Re-planned end-effector reference in O (see the module docstring)."""

    def __init__(self, timeline: Timeline, d_pregrasp_m: float):
        if d_pregrasp_m < 0.0:
            raise ValueError(f"d_pregrasp_m must be >= 0 m, got {d_pregrasp_m}")
        self.timeline = timeline
        self.d_pregrasp_m = d_pregrasp_m
        tl = timeline
        # standoff d(t): d_pre at rest -> 0 at rest over [t_point, t_grasp]
        self._standoff = Quintic.fit(d_pregrasp_m, 0.0, 0.0, 0.0, 0.0, 0.0, tl.t_grasp_s - tl.t_point_s)
        self.reference: PoseState | None = None

    def start(self, ee: PoseState) -> None:
        """Initial reference: the end-effector pose at rest where it is."""
        self.reference = ee

    def update(self, t_s: float, t_next_s: float, est: TargetEstimate) -> PoseState:
        """Re-plan at ``t_s`` (the reference state there is the start) and return
        the reference at ``t_next_s``; estimates are valid at ``t_s``."""
        if self.reference is None:
            raise RuntimeError("EndEffectorGuidance.update before start()")
        tl = self.timeline
        if t_next_s <= tl.t_start_s:
            return self.reference
        if t_s < tl.t_point_s:
            end = approach_pose(est, tl.t_point_s - t_s, self.d_pregrasp_m)
            t0 = max(t_s, tl.t_start_s)
            segment = PoseQuintic.plan(self.reference, end, tl.t_point_s - t0)
            if t_next_s <= tl.t_point_s:
                self.reference = segment.evaluate(t_next_s - t0)
                return self.reference
        tau = min(t_next_s, tl.t_grasp_s) - tl.t_point_s
        d, dd, ddd = self._standoff.evaluate(tau)
        if t_next_s >= tl.t_grasp_s:
            dd, ddd = np.zeros(1), np.zeros(1)
        self.reference = approach_pose(est, t_next_s - t_s, float(d[0]), float(dd[0]), float(ddd[0]))
        return self.reference


# --- closed-loop inverse kinematics ------------------------------------------------

@dataclass(frozen=True)
class JointLimits:
    q_min_rad: np.ndarray
    q_max_rad: np.ndarray

    def __post_init__(self):
        if np.any(np.asarray(self.q_max_rad) <= np.asarray(self.q_min_rad)):
            raise ValueError(f"joint limits need q_max > q_min, got {self.q_min_rad} / {self.q_max_rad}")
        # the objective's constants, once (the gradient runs five times a step)
        span = self.q_max_rad - self.q_min_rad
        object.__setattr__(self, "_mid", 0.5 * (self.q_min_rad + self.q_max_rad))
        object.__setattr__(self, "_den", len(span) * span**2)
        object.__setattr__(self, "_hessian", 1.0 / (len(span) * span**2))

    def gradient(self, q_rad: np.ndarray) -> np.ndarray:
        """∂w/∂q of w(q) = 1/(2n) Σ ((q_i - q_mid_i)/(q_max_i - q_min_i))² (Siciliano's
        distance-from-mid-range objective)."""
        return (q_rad - self._mid) / self._den

    def hessian_diag(self) -> np.ndarray:
        return self._hessian.copy()


@dataclass
class JointReference:
    q_rad: np.ndarray
    qd_rad_s: np.ndarray
    qdd_rad_s2: np.ndarray


def shift(ref: PoseState, dt_s: float) -> PoseState:
    """Reference moved by dt_s along its velocity/acceleration and body rate."""
    return PoseState(
        r_O=ref.r_O + ref.v_O * dt_s + 0.5 * ref.a_O * dt_s**2,
        v_O=ref.v_O + ref.a_O * dt_s,
        a_O=ref.a_O,
        q_O_X=quat.propagate(ref.q_O_X, ref.w_X + 0.5 * ref.dw_X * dt_s, dt_s),
        w_X=ref.w_X + ref.dw_X * dt_s,
        dw_X=ref.dw_X,
    )


def pose_error_E(r_E_O, R_O_E, ref: PoseState) -> np.ndarray:
    """Paper's p_E/Ed in E: [R_E_O (r_Ed - r_E); rotation vector of q_E_Ed] (m, rad)."""
    q_E_Ed = quat.mul(quat.from_dcm(R_O_E.T), ref.q_O_X)
    return np.concatenate((R_O_E.T @ (ref.r_O - r_E_O), quat.to_rotvec(q_E_Ed)))


def singularity_robust_pinv(J: np.ndarray, sigma_min: float, damping_max: float) -> np.ndarray:
    """Moore–Penrose pseudo-inverse, damped only near a singularity.

    Away from singularities (smallest singular value ≥ ``sigma_min``) this is
    exactly J# (the paper's choice); below it the damping grows smoothly to
    ``damping_max`` at σ = 0 (Maciejewski & Klein's variable damping), so a
    target at the edge of the workspace — or a wild estimate — cannot command
    unbounded joint rates. sigma_min = 0 gives the plain pseudo-inverse.
    """
    U, S, Vt = np.linalg.svd(J, full_matrices=False)
    lam2 = 0.0
    if sigma_min > 0.0 and S[-1] < sigma_min:
        lam2 = damping_max**2 * (1.0 - (S[-1] / sigma_min) ** 2)
    return (Vt.T * (S / (S * S + lam2))) @ U.T


class Clik:
    """q̇_d = J#(v_rel + K e) + (I - J#J) q̇0 with q̇0 = -k_null ∂w/∂q, integrated
    with ``substeps`` explicit Euler steps per control step (K dt/substeps ≪ 1).

    Guards for abnormal inputs (inactive in the nominal scenarios): J# is damped
    near singularities (:func:`singularity_robust_pinv`) and q̇_d is scaled down,
    direction kept, when a joint would exceed ``qd_max_rad_s``."""

    def __init__(self, model: NominalModel, gain_1_s: float, null_gain: float,
                 limits: JointLimits, substeps: int = 4, sigma_min: float = 0.05,
                 damping_max: float = 0.05, qd_max_rad_s: float = 0.5):
        if gain_1_s <= 0.0 or null_gain < 0.0 or substeps < 1:
            raise ValueError(f"CLIK needs gain > 0, null gain >= 0, substeps >= 1; "
                             f"got {gain_1_s}, {null_gain}, {substeps}")
        if sigma_min < 0.0 or damping_max < 0.0 or not qd_max_rad_s > 0.0:
            raise ValueError(f"CLIK needs sigma_min >= 0, damping_max >= 0, qd_max_rad_s > 0; "
                             f"got {sigma_min}, {damping_max}, {qd_max_rad_s}")
        self.model = model
        self.gain_1_s = gain_1_s
        self.null_gain = null_gain
        self.limits = limits
        self.substeps = substeps
        self.sigma_min = sigma_min
        self.damping_max = damping_max
        self.qd_max_rad_s = qd_max_rad_s
        self._identity = np.eye(len(limits.q_min_rad))

    def _base_frame(self, base) -> "_BaseFrame":
        """What the base contributes to every evaluation of a step (it is the
        same estimate throughout): the base part of pinocchio's configuration
        and the base rate in O, computed once instead of once per sub-step."""
        r_C_O, q_O_C, v_C_O, w_CO_C = base
        return _BaseFrame(self.model.configuration(r_C_O, q_O_C, ()), r_C_O, v_C_O,
                          quat.rotate(q_O_C, w_CO_C))

    @staticmethod
    def _relative_twist_E(ref: PoseState, R_O_E, r_E_O, frame: "_BaseFrame"):
        """Desired twist of E relative to the (moving) base, in E: [v; w], and q_E_O."""
        w_C_O = frame.w_C_O
        v_base_at_E = frame.v_C_O + quat.cross(w_C_O, r_E_O - frame.r_C_O)
        v = R_O_E.T @ (ref.v_O - v_base_at_E)
        q_E_O = quat.conj(quat.from_dcm(R_O_E))
        w = quat.rotate(q_E_O, quat.rotate(ref.q_O_X, ref.w_X) - w_C_O)
        return np.concatenate((v, w)), q_E_O

    def rates(self, q_rad, ref: PoseState, base) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q̇_d, J, J#, e) at joint angles q for the reference and base state."""
        qd, J, J_pinv, e, _ = self._rates(q_rad, ref, self._base_frame(base))
        return qd, J, J_pinv, e

    def _rates(self, q_rad, ref: PoseState, frame: "_BaseFrame"):
        """:meth:`rates`, plus the kinematics :meth:`accelerations` needs at the same q."""
        q_pin = np.concatenate((frame.q_pin_base, q_rad))
        J, r_E_O, R_O_E = self.model.arm_jacobian(q_pin)
        J_pinv = singularity_robust_pinv(J, self.sigma_min, self.damping_max)
        e = pose_error_E(r_E_O, R_O_E, ref)
        v_rel, q_E_O = self._relative_twist_E(ref, R_O_E, r_E_O, frame)
        qd0 = -self.null_gain * self.limits.gradient(q_rad)
        null = self._identity - J_pinv @ J
        qd = J_pinv @ (v_rel + self.gain_1_s * e) + null @ qd0
        peak = np.abs(qd).max()
        if peak > self.qd_max_rad_s:
            qd = qd * (self.qd_max_rad_s / peak)
        return qd, J, J_pinv, e, _Kinematics(q_pin, R_O_E, v_rel, q_E_O, null)

    def step(self, q_rad, ref1: PoseState, base, dt_s: float) -> JointReference:
        """Advance the joint reference over dt_s towards the pose reference
        ``ref1`` valid at the end of the step; return (q_d, q̇_d, q̈_d) there.

        Inside the step the reference is ``ref1`` moved back along its own
        velocity and acceleration (second-order accurate), so the feedback term
        only corrects real errors instead of chasing the end of the step."""
        q = np.array(q_rad, dtype=float)
        frame = self._base_frame(base)
        h = dt_s / self.substeps
        for i in range(self.substeps):
            ref = shift(ref1, -(dt_s - i * h))
            qd, *_ = self._rates(q, ref, frame)
            q = q + h * qd
        qd, J, J_pinv, e, kin = self._rates(q, ref1, frame)
        qdd = self._accelerations(kin, qd, J, J_pinv, ref1)
        return JointReference(q, qd, qdd)

    def accelerations(self, q, qd, J, J_pinv, ref: PoseState, base) -> np.ndarray:
        """q̈_d = J#(a_rel - J̇ q̇_d + K (v_rel - J q̇_d)) + N q̈0, analytic.

        a_rel is the derivative of the desired relative twist in E components
        (base taken at rest: it is held, and its acceleration is not estimated),
        and q̈0 = -k_null (∂²w/∂q²) q̇_d. The derivative of the projector N itself
        is neglected (second order in the small null-space motion).
        """
        frame = self._base_frame(base)
        q_pin = np.concatenate((frame.q_pin_base, q))
        _, r_E_O, R_O_E = self.model.arm_jacobian(q_pin)
        v_rel, q_E_O = self._relative_twist_E(ref, R_O_E, r_E_O, frame)
        kin = _Kinematics(q_pin, R_O_E, v_rel, q_E_O, self._identity - J_pinv @ J)
        return self._accelerations(kin, qd, J, J_pinv, ref)

    def _accelerations(self, kin: "_Kinematics", qd, J, J_pinv, ref: PoseState) -> np.ndarray:
        """:meth:`accelerations` on the kinematics of the last :meth:`_rates` at the
        same q (the step's final evaluation): nothing is computed twice."""
        v_rel = kin.v_rel
        w_E = v_rel[3:]
        a_lin = kin.R_O_E.T @ ref.a_O - quat.cross(w_E, v_rel[:3])
        a_ang = quat.rotate(kin.q_E_O, quat.rotate(ref.q_O_X, ref.dw_X))
        a_rel = np.concatenate((a_lin, a_ang))
        jdot_qd = self.model.arm_jacobian_dot_times_qd(kin.q_pin, qd)
        qdd0 = -self.null_gain * self.limits._hessian * qd
        return J_pinv @ (a_rel - jdot_qd + self.gain_1_s * (v_rel - J @ qd)) + kin.null @ qdd0


class _BaseFrame(NamedTuple):
    """The base's share of a CLIK step (:meth:`Clik._base_frame`)."""

    q_pin_base: np.ndarray  # pinocchio configuration of the base (7)
    r_C_O: np.ndarray
    v_C_O: np.ndarray
    w_C_O: np.ndarray  # base rate in O


class _Kinematics(NamedTuple):
    """What one CLIK evaluation knows at its q: configuration, E attitude, relative
    twist, q_E_O and the null-space projector."""

    q_pin: np.ndarray
    R_O_E: np.ndarray
    v_rel: np.ndarray
    q_E_O: np.ndarray
    null: np.ndarray
