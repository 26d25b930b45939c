"""Light (numpy-only) pieces shared by camera and camera_ideal: the truth
inputs, the camera/feature geometry and the latency rule of the outputs."""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from proxops.units.common import quaternion as quat

_EPS_S = 1e-9


@dataclass(frozen=True)
class Poses:
    """Truth inputs of one instant (plant outputs, in O)."""

    r_B_O: np.ndarray
    q_O_B: np.ndarray
    r_T_O: np.ndarray
    q_O_T: np.ndarray
    q_arm: np.ndarray | None = None  # joint angles (rad), for the arm's self-occlusion
    r_sun_I: np.ndarray | None = None  # geocentric Sun (m), the plant's; None: the camera's sun_dir_I
    r_C_I: np.ndarray | None = None  # chaser centre in I (m), the plant's orbit; None: the camera's own circular orbit


def camera_from_target(p: Poses, r_S_B, R_B_S) -> tuple[np.ndarray, np.ndarray]:
    """R_S_T and r_T_S (target origin in S) of a camera mounted on B at
    r_S_B with rotation R_B_S."""
    R_O_B = quat.dcm(p.q_O_B)
    R_O_S = R_O_B @ R_B_S
    r_S_O = np.asarray(p.r_B_O, dtype=float) + R_O_B @ np.asarray(r_S_B, dtype=float)
    R_S_T = R_O_S.T @ quat.dcm(p.q_O_T)
    r_T_S = R_O_S.T @ (np.asarray(p.r_T_O, dtype=float) - r_S_O)
    return R_S_T, r_T_S


def feature_in_camera(R_S_T, r_T_S, r_F_T, R_T_F) -> tuple[np.ndarray, np.ndarray]:
    """True r_F_S and q_S_F of the feature frame F fixed to T."""
    return R_S_T @ np.asarray(r_F_T, dtype=float) + r_T_S, quat.from_dcm(R_S_T @ R_T_F)


def invalid_outputs(t_image: float = -1.0) -> dict:
    """Outputs without a measurement: never a stale or guessed pose."""
    return {"r_F_S": np.zeros(3), "q_S_F": quat.IDENTITY.copy(), "valid": False, "n_markers": 0,
            "reproj_err": 0.0, "t_image": t_image, "sigma_r_F_S": np.zeros(3), "sigma_att_S": np.zeros(3)}


class LatencyQueue:
    """A result of the image taken at t_image is published at the first
    communication point t >= t_image + latency; before the first one the
    outputs are invalid with t_image = -1."""

    def __init__(self, latency_s: float):
        if latency_s < 0.0:
            raise ValueError(f"latency must be >= 0 s, got {latency_s}")
        self.latency_s = latency_s
        self.reset()

    def reset(self) -> None:
        self._pending: deque = deque()
        self._published = invalid_outputs()

    def push(self, t_image: float, outputs: dict) -> None:
        self._pending.append((t_image, outputs))

    def publish(self, t_out: float) -> dict:
        while self._pending and self._pending[0][0] + self.latency_s <= t_out + _EPS_S:
            self._published = self._pending.popleft()[1]
        return dict(self._published)
