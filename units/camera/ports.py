"""Input checks shared by the camera slaves (camera and camera_ideal): the host and
target poses arrive as FMU inputs and are refused by name when they are not
finite or not unit quaternions."""
from __future__ import annotations

import numpy as np

from proxops.units.common.fmu_slave import UnitError

from .geometry import Poses


def unit_quaternion(name, q) -> np.ndarray:
    n = float(np.linalg.norm(q))
    if not np.isfinite(n) or abs(n - 1.0) > 0.1:
        raise UnitError(f"input {name} = {np.asarray(q).tolist()} is not a unit quaternion")
    return np.asarray(q) / n


def finite(name, v) -> np.ndarray:
    v = np.array(v, dtype=float)
    if not np.all(np.isfinite(v)):
        raise UnitError(f"input {name} = {v.tolist()} is not finite")
    return v


def poses(u) -> Poses:
    """Host (B) and target (T) poses in O from the slot's input ports."""
    return Poses(finite("r_B_O", u["r_B_O"]), unit_quaternion("q_O_B", u["q_O_B"]),
                 finite("r_T_O", u["r_T_O"]), unit_quaternion("q_O_T", u["q_O_T"]),
                 finite("q_arm", u["q_arm"]) if "q_arm" in u else None,
                 _optional(u, "r_sun_I"), _optional(u, "r_C_I"))


def _optional(u, name) -> np.ndarray | None:
    """The plant's vector (the Sun r_sun_I, the chaser's position r_C_I) when
    the port carries one; None when absent or at its start value, zero."""
    if name not in u:
        return None
    r = finite(name, u[name])
    return r if np.any(r != 0.0) else None
