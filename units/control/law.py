"""Combined computed-torque law (paper §3.3, Eq. 1); the base torque split is :mod:`.split`.

    [M_C; F_C; τ] = Ĉ(q, ω, v, q̇) + Ĥ(q) [a_ω; a_v; a_q]          (paper order)

implemented in pinocchio order ``[F_C; M_C; τ] = Ĉ + Ĥ [a_v; a_ω; a_q]`` with
Ĥ, Ĉ from :class:`NominalModel`. The virtual inputs follow §3.3 with the
velocity error written as *desired minus actual* (ω_rel = R_C_Cd ω_d − ω, the
angular velocity of C_d relative to C), which is what makes the PD terms
stabilising; the paper's printed ``ω_O/C − R ω_O/Cd`` is the same quantity
under its I/J notation with the opposite sign convention.

Post-capture (phase B) the force rows are removed: with F_C = 0 the base
linear acceleration is not commanded but follows from the stack's momentum
balance, so it is eliminated from the equations (a Schur complement of Ĥ),
which gives the reduced law for ``[M_C; τ]``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proxops.units.common import quaternion as quat
from proxops.units.common.gnc import BaseReference, BaseState
from proxops.units.common.nominal import ANG, JNT, LIN, NominalModel


@dataclass(frozen=True)
class Gains:
    """Diagonal gains (Table 6 / Table 9): acceleration per unit error."""

    kp_att: np.ndarray   # 1/s² (per rad of 2η0η attitude error)
    kp_pos: np.ndarray   # 1/s²
    kp_joint: np.ndarray  # 1/s²
    kd_att: np.ndarray   # 1/s
    kd_pos: np.ndarray   # 1/s
    kd_joint: np.ndarray  # 1/s

    def __post_init__(self):
        for name, size in (("kp_att", 3), ("kp_pos", 3), ("kp_joint", 7),
                           ("kd_att", 3), ("kd_pos", 3), ("kd_joint", 7)):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (size,) or not np.all(np.isfinite(value)) or np.any(value < 0.0):
                raise ValueError(f"gain {name}: expected {size} finite values >= 0, got {value!r}")
            object.__setattr__(self, name, value)


def attitude_virtual_input(x: BaseState, ref: BaseReference, g: Gains) -> np.ndarray:
    """a_ω (rad/s², in C)."""
    q_C_Cd = quat.mul(quat.conj(x.q_O_C), ref.q_O_Cd)
    if q_C_Cd[0] < 0.0:  # shortest rotation: q and -q are the same attitude
        q_C_Cd = -q_C_Cd
    R_C_Cd = quat.dcm(q_C_Cd)
    w_d_C = R_C_Cd @ ref.w_Cd
    w_rel = w_d_C - x.w_CO_C
    return (g.kd_att * w_rel + 2.0 * g.kp_att * q_C_Cd[0] * q_C_Cd[1:]
            + R_C_Cd @ ref.dw_Cd + quat.cross(w_rel, w_d_C))


def position_virtual_input(x: BaseState, ref: BaseReference, g: Gains) -> np.ndarray:
    """a_v (m/s², body components in C): d(v^C)/dt = R_C_O a^O − ω × v^C."""
    R_O_C = quat.dcm(x.q_O_C)
    v_C = R_O_C.T @ x.v_C_O
    a_O = g.kd_pos * (ref.v_O - x.v_C_O) + g.kp_pos * (ref.r_O - x.r_C_O) + ref.a_O
    return R_O_C.T @ a_O - quat.cross(x.w_CO_C, v_C)


def joint_virtual_input(q, qd, q_d, qd_d, qdd_d, g: Gains) -> np.ndarray:
    """a_q (rad/s²)."""
    return qdd_d + g.kd_joint * (qd_d - qd) + g.kp_joint * (q_d - q)


# rows/columns kept post-capture (all but the base force rows), built once:
# np.r_ and np.ix_ cost more per call than the indexing itself
_KEEP = np.r_[3:13]
_KEEP_KEEP = np.ix_(_KEEP, _KEEP)


class ComputedTorqueLaw:
    """Eq. 1 on a :class:`NominalModel` (pre-capture, or the stack post-capture)."""

    def __init__(self, model: NominalModel):
        self.model = model

    def generalised_forces(self, x: BaseState, q, qd, a_v, a_w, a_q) -> np.ndarray:
        """Full law: [F_C; M_C; τ] (N, N m about C's origin, N m), pinocchio order."""
        q_pin, v_pin = self._state(x, q, qd)
        H = self.model.mass_matrix(q_pin)
        C = self.model.bias(q_pin, v_pin)
        return C + H @ np.concatenate((a_v, a_w, a_q))

    def generalised_forces_no_force_rows(self, x: BaseState, q, qd, a_w, a_q,
                                         base_moment_limit_Nm: float | None = None) -> np.ndarray:
        """Post-capture law with F_C = 0: returns [0; M_C; τ] (pinocchio order).

        With ``base_moment_limit_Nm`` the bus moment is first limited per axis to
        what the base actuators can deliver (post-capture: the wheels), and the
        joint torques are then computed for that limited moment: the bus angular
        acceleration becomes what the limited moment gives (ω̇ from the attitude
        rows), the joints still get a_q. Without this, the joint rows assume the
        full moment acts; when it does not (a 2000 kg stack on 0.5 N m wheels),
        the joints try to swing the target themselves and bend the arm instead.
        Below the limit the result is the same as without it."""
        H_red, C_red = self._reduced_dynamics(x, q, qd)
        a = np.concatenate((a_w, a_q))
        gen_red = C_red + H_red @ a
        if base_moment_limit_Nm is not None:
            M_des = gen_red[:3]
            M_lim = np.minimum(np.maximum(M_des, -base_moment_limit_Nm), base_moment_limit_Nm)
            if np.any(M_lim != M_des):
                H_ww, H_wq = H_red[:3, :3], H_red[:3, 3:]
                dw = np.linalg.solve(H_ww, M_lim - C_red[:3] - H_wq @ a_q)
                gen_red = np.concatenate((M_lim, C_red[3:] + H_red[3:, :3] @ dw + H_red[3:, 3:] @ a_q))
        out = np.zeros(13)
        out[_KEEP] = gen_red
        return out

    def _reduced_dynamics(self, x: BaseState, q, qd):
        """(Ĥ_red, Ĉ_red) over [ω; q] with the base force rows eliminated (F_C = 0,
        a Schur complement of Ĥ)."""
        q_pin, v_pin = self._state(x, q, qd)
        H = self.model.mass_matrix(q_pin)
        C = self.model.bias(q_pin, v_pin)
        H_ff = H[LIN, LIN]
        H_fk = H[LIN][:, _KEEP]
        H_kf = H[_KEEP][:, LIN]
        H_red = H[_KEEP_KEEP] - H_kf @ np.linalg.solve(H_ff, H_fk)
        C_red = C[_KEEP] - H_kf @ np.linalg.solve(H_ff, C[LIN])
        return H_red, C_red

    def _state(self, x: BaseState, q, qd):
        m = self.model
        return (m.configuration(x.r_C_O, x.q_O_C, q),
                m.velocity(x.v_C_O, x.w_CO_C, qd, x.q_O_C))


def torque_about_com(M_C, F_C, r_Ccom_C) -> np.ndarray:
    """Moment about the bus CoM from the moment about C's origin: M − r_com × F."""
    return np.asarray(M_C) - quat.cross(r_Ccom_C, F_C)


__all__ = ["ANG", "JNT", "LIN", "Gains", "BaseState", "BaseReference",
           "attitude_virtual_input", "position_virtual_input", "joint_virtual_input",
           "ComputedTorqueLaw", "torque_about_com"]
