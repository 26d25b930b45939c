"""Wheel/thruster split of the commanded base torque, with a thruster dead band
and wheel momentum management.

The wheels have priority: each axis of the commanded torque M (N m, about the
bus CoM, in C) goes to the wheels up to their per-axis limit L, and only the
excess e = M − clip(M, ±L) is a candidate for the thrusters. Two rules keep
the thrusters from chattering on a demand that hovers about L (rate noise,
the arm's reaction):

* **Dead band with hysteresis** (a Schmitt trigger per axis on |e|): an axis's
  thrusters engage when |e| exceeds ``thr_torque_on_Nm`` and release when it falls to
  ``thr_torque_off_Nm`` or below (0 ≤ off ≤ on). While released the excess is not
  commanded: the wheels stay at L and the attitude loop sees the shortfall
  (at most ``thr_torque_on_Nm``) as a small disturbance; while engaged the thrusters take
  all of e. ``thr_torque_on_Nm = thr_torque_off_Nm = 0`` is the plain clip (every excess goes to the
  thrusters at once).
* **Momentum management**: when the wheels' momentum on an axis exceeds
  ``rw_dump_on_Nms`` (|h_rw_C[i]|) the split biases the wheels by
  ``rw_dump_torque_Nm`` towards unloading (the wheels' momentum changes by
  −τ_rw, so a torque along +h unloads them) and the thrusters take the
  opposite, so the bus gets the same total; the dump stops at
  ``rw_dump_off_Nms``. ``rw_dump_on_Nms = 0`` turns it off. Post-capture (thrusters
  not allowed) nothing is dumped: the paper's phase B is wheels only.

The engaged and dumping flags are the only state; they live in
:class:`TorqueSplit` and so in the control unit's FMU state.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SplitConfig:
    """Thruster dead band and wheel-momentum dump thresholds (see module doc)."""

    thr_torque_on_Nm: float = 0.0    # excess torque above which an axis's thrusters engage
    thr_torque_off_Nm: float = 0.0   # excess torque at or below which they release
    rw_dump_on_Nms: float = 0.0      # wheel momentum per axis that starts a dump (0: never)
    rw_dump_off_Nms: float = 0.0     # wheel momentum per axis at which the dump stops
    rw_dump_torque_Nm: float = 0.0   # wheel torque that unloads the wheels while dumping

    def __post_init__(self):
        for name, value in self.__dict__.items():
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"parameter {name} must be finite and >= 0, got {value}")
        if self.thr_torque_off_Nm > self.thr_torque_on_Nm:
            raise ValueError(f"parameter thr_torque_off_Nm ({self.thr_torque_off_Nm}) must not "
                             f"exceed thr_torque_on_Nm ({self.thr_torque_on_Nm})")
        if self.rw_dump_on_Nms > 0.0 and self.rw_dump_off_Nms >= self.rw_dump_on_Nms:
            raise ValueError(f"parameter rw_dump_off_Nms ({self.rw_dump_off_Nms}) must be "
                             f"below rw_dump_on_Nms ({self.rw_dump_on_Nms})")


def schmitt(active: np.ndarray, level: np.ndarray, on: float, off: float) -> np.ndarray:
    """Per-element hysteresis: switch on above ``on``, off at or below ``off``."""
    return np.where(active, level > off, level > on)


class TorqueSplit:
    """(τ_rw, τ_thr) from the commanded base torque; keeps the per-axis flags."""

    def __init__(self, rw_limit_Nm: float, config: SplitConfig = SplitConfig()):
        self.rw_limit_Nm = float(rw_limit_Nm)
        self.config = config
        self.reset()

    def reset(self) -> None:
        self.engaged = np.zeros(3, dtype=bool)
        self.dumping = np.zeros(3, dtype=bool)

    def split(self, M_C, thrusters_allowed: bool = True, h_rw_C=None):
        """Wheel and thruster torque commands (N m, in C)."""
        M_C = np.asarray(M_C, dtype=float)
        L, cfg = self.rw_limit_Nm, self.config
        if not thrusters_allowed:
            self.reset()
            return np.minimum(np.maximum(M_C, -L), L), np.zeros(3)
        tau_rw = np.minimum(np.maximum(M_C + self._dump_bias(h_rw_C), -L), L)
        excess = M_C - tau_rw
        self.engaged = schmitt(self.engaged, np.abs(excess), cfg.thr_torque_on_Nm,
                               cfg.thr_torque_off_Nm)
        # a dumping axis keeps its thrusters on: they carry the unloading torque
        tau_thr = np.where(self.engaged | self.dumping, excess, 0.0)
        return tau_rw, tau_thr

    def _dump_bias(self, h_rw_C) -> np.ndarray:
        cfg = self.config
        if cfg.rw_dump_on_Nms <= 0.0 or h_rw_C is None:
            return np.zeros(3)
        h = np.asarray(h_rw_C, dtype=float)
        self.dumping = schmitt(self.dumping, np.abs(h), cfg.rw_dump_on_Nms, cfg.rw_dump_off_Nms)
        return np.where(self.dumping, cfg.rw_dump_torque_Nm * np.sign(h), 0.0)
