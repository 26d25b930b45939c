"""What guidance and control exchange, as plain Python types.

The navigation estimates both read (:class:`Estimates`, from the ports named in
docs/signals.md), the bus reference the guidance produces and the law tracks
(:class:`BaseReference`), and the mission phases (:class:`Phase`, the values of
the ``phase`` port). Shared here so that the guidance unit and every control
law read the same ports the same way.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from . import quaternion as quat


class Phase(IntEnum):
    """Values of the ``phase`` port (paper Fig. 12)."""

    APPROACH = 0  # phase A
    CAPTURE = 1   # gripper closed, still tracking G
    POST_CAPTURE = 2  # phase B


class InvalidEstimate(ValueError):
    """An input a unit cannot use (the message names it)."""


ESTIMATE_PORTS = ("r_C_O_est", "v_C_O_est", "q_O_C_est", "w_CO_C_est",
                  "r_T_O_est", "v_T_O_est", "q_O_T_est", "w_TO_T_est",
                  "r_G_O_est", "v_G_O_est", "q_O_G_est", "w_GO_G_est",
                  "q_est", "qd_est")
_QUATERNION_ESTIMATES = ("q_O_C_est", "q_O_T_est", "q_O_G_est")


def check_inputs(u: dict, names, quaternions, who: str) -> None:
    """Raise :class:`InvalidEstimate` naming the first input of ``names`` that is
    not finite, or of ``quaternions`` that is far from a unit quaternion."""
    values = [u[n] for n in names]
    # one finiteness check over all inputs (the usual case); the per-input loop
    # only runs to name the culprit
    try:
        flat = np.concatenate(values)
    except ValueError:   # a scalar among them
        flat = np.concatenate([np.ravel(v) for v in values])
    if not np.isfinite(flat if flat.dtype == np.float64 else flat.astype(float)).all():
        for name in names:
            if not np.all(np.isfinite(np.asarray(u[name], dtype=float))):
                raise InvalidEstimate(f"{who}: input {name!r} is not finite: {u[name]!r}")
    for name in quaternions:
        q = np.asarray(u[name], dtype=float).ravel()
        norm = math.sqrt(q.dot(q))  # what np.linalg.norm computes, without its wrappers
        if not 0.5 < norm < 1.5:  # far from unit: not an attitude (e.g. never set)
            raise InvalidEstimate(f"{who}: input {name!r} = {list(u[name])} is not a unit "
                                  f"quaternion (norm {norm:.3g})")


@dataclass(frozen=True)
class BaseState:
    """Chaser bus state (estimates): r_C_O [m], v_C_O [m/s] in O, q_O_C, w_CO_C [rad/s] in C."""

    r_C_O: np.ndarray
    v_C_O: np.ndarray
    q_O_C: np.ndarray
    w_CO_C: np.ndarray


@dataclass(frozen=True)
class TargetEstimate:
    """Navigation estimates of the target body T and of its grasping point G."""

    r_T_O: np.ndarray
    v_T_O: np.ndarray
    q_O_T: np.ndarray
    w_TO_T: np.ndarray
    r_G_O: np.ndarray
    q_O_G: np.ndarray

    def grasp_point_in_T(self) -> tuple[np.ndarray, np.ndarray]:
        """(r_G_T, q_T_G): where G sits on the target, from the two estimates."""
        q_T_O = quat.conj(self.q_O_T)
        return quat.rotate(q_T_O, self.r_G_O - self.r_T_O), quat.mul(q_T_O, self.q_O_G)


@dataclass(frozen=True)
class Estimates:
    """Navigation estimates (inputs of guidance and control)."""

    base: BaseState
    target: TargetEstimate
    q_rad: np.ndarray
    qd_rad_s: np.ndarray

    @classmethod
    def from_ports(cls, u: dict, who: str = "control") -> "Estimates":
        """From a port-name → value mapping (other keys are ignored); a non-finite
        value or an attitude that is not a quaternion raises
        :class:`InvalidEstimate` naming the input. The arrays are the inputs
        themselves, not copies: keep a copy of what must outlive the step."""
        check_inputs(u, ESTIMATE_PORTS, _QUATERNION_ESTIMATES, who)
        a = {k: np.asarray(u[k], dtype=float) for k in ESTIMATE_PORTS}
        base = BaseState(a["r_C_O_est"], a["v_C_O_est"], quat.normalize(a["q_O_C_est"]), a["w_CO_C_est"])
        target = TargetEstimate(a["r_T_O_est"], a["v_T_O_est"], quat.normalize(a["q_O_T_est"]),
                                a["w_TO_T_est"], a["r_G_O_est"], quat.normalize(a["q_O_G_est"]))
        return cls(base, target, a["q_est"], a["qd_est"])


@dataclass(frozen=True)
class BaseReference:
    """Desired bus trajectory: position/velocity/acceleration in O, attitude q_O_Cd
    with body rate w_CdO_Cd and its derivative (both in C_d)."""

    r_O: np.ndarray
    v_O: np.ndarray
    a_O: np.ndarray
    q_O_Cd: np.ndarray
    w_Cd: np.ndarray
    dw_Cd: np.ndarray

    @classmethod
    def hold(cls, r_O, q_O_Cd) -> "BaseReference":
        z = np.zeros(3)
        # a copy: r_O is often a view on the estimate buffer, which the next step
        # overwrites -- an alias would make the "held" position follow the estimate
        return cls(np.array(r_O, dtype=float), z, z, quat.normalize(q_O_Cd), z, z)
