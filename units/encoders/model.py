"""Joint encoders: absolute optical encoders on the seven joints (paper §6.2.1: their
error is a quantisation and a constant bias).

  q_meas  = delta * round((q + n) / delta) + b,    delta = 2 pi / counts_per_rev
  qd_meas = (q_meas[k] - q_meas[k-1]) / dt   (rate by differencing successive readings;
                                              zero before the second reading)

n is the read head's jitter, white per reading (noise_sigma_rad, drawn from the seed);
b is a constant per joint: bias_rad (set explicitly, e.g. a worst case for the error
budget) plus a draw of bias_sigma_rad from the seed. The rate noise scales as
delta / dt, as it does on drive electronics that difference encoder counts, and the
rate lags the truth by half a sample. An optional first-order low-pass on the
differenced rate (``rate_filter_tau_s`` > 0, exact discretisation over dt) trades
that noise for lag, as many drives do; 0 (default) is pure differencing.
Side (``motor_side``): on the joint (output) side the encoder reads the link angle q;
on the motor side it sits on the motor shaft and reads the motor angle N q_motor,
with its counts per *motor* revolution, and reports q_motor = reading / N (the
joint-side angle the drive's side of the gear has; it differs from q by the gear's
wind-up tau_gear / k). Defaults: a Renishaw RESOLUTE ETR absolute encoder on the
joint side read at 26 bits (README.md).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

N_JOINTS = 7


@dataclass
class EncoderParams:
    # the encoder's datasheet figures, no default: the scenario's [system.drives]
    # (README.md, the Renishaw RESOLUTE ETR the runs have)
    counts_per_rev: int
    bias_sigma_rad: float
    noise_sigma_rad: float
    bias_rad: tuple = field(default_factory=lambda: (0.0,) * N_JOINTS)
    rate_filter_tau_s: float = 0.0
    seed: int = 0
    motor_side: bool = False      # False: on the joint's output; True: on the motor shaft
    gear_ratio: float = 1.0       # motor turns per joint turn (used on the motor side)

    def check(self) -> None:
        if int(self.counts_per_rev) < 2:
            raise ValueError(f"encoder counts_per_rev must be >= 2, got {self.counts_per_rev!r}")
        if len(self.bias_rad) != N_JOINTS or not np.all(np.isfinite(self.bias_rad)):
            raise ValueError(f"encoder bias_rad needs {N_JOINTS} finite values, got {self.bias_rad!r}")
        if not self.bias_sigma_rad >= 0:
            raise ValueError(f"encoder bias_sigma_rad must be >= 0, got {self.bias_sigma_rad!r}")
        if not self.noise_sigma_rad >= 0:
            raise ValueError(f"encoder noise_sigma_rad must be >= 0, got {self.noise_sigma_rad!r}")
        if not self.gear_ratio > 0:
            raise ValueError(f"encoder gear_ratio must be positive, got {self.gear_ratio!r}")
        if not self.rate_filter_tau_s >= 0:
            raise ValueError(f"encoder rate_filter_tau_s must be >= 0, got {self.rate_filter_tau_s!r}")


class JointEncoders:
    def __init__(self, p: EncoderParams):
        p.check()
        self.p = p
        # one count at the joint side: a motor-side count is N times finer there
        self.shaft_ratio = p.gear_ratio if p.motor_side else 1.0
        self.count_rad = 2.0 * np.pi / int(p.counts_per_rev) / self.shaft_ratio
        rng = np.random.default_rng(p.seed)
        self.bias = np.asarray(p.bias_rad, dtype=float) + p.bias_sigma_rad * rng.standard_normal(N_JOINTS)
        self.rng = rng  # the same stream then draws the jitter of each reading
        self.previous: np.ndarray | None = None
        self.rate = np.zeros(N_JOINTS)

    def read(self, q) -> np.ndarray:
        """One reading of the angle on the encoder's side, at the joint side (rad):
        q for the joint side, q_motor for the motor side. Jitter and bias are
        angles of the shaft the encoder sits on."""
        q = np.asarray(q, dtype=float)
        name = "q_motor" if self.p.motor_side else "q"
        if q.shape != (N_JOINTS,) or not np.all(np.isfinite(q)):
            raise ValueError(f"encoder input {name} must be {N_JOINTS} finite angles, got {q!r}")
        if self.p.noise_sigma_rad > 0:
            q = q + self.p.noise_sigma_rad / self.shaft_ratio * self.rng.standard_normal(N_JOINTS)
        return self.count_rad * np.round(q / self.count_rad) + self.bias / self.shaft_ratio

    def initial(self, q) -> dict:
        self.previous = self.read(q)
        self.rate = np.zeros(N_JOINTS)
        return {"q_meas": self.previous.copy(), "qd_meas": self.rate.copy()}

    def step(self, t_s: float, dt_s: float, q) -> dict:
        if dt_s <= 0:
            raise ValueError(f"communication step must be positive, got {dt_s} s")
        reading = self.read(q)
        raw = np.zeros(N_JOINTS) if self.previous is None else (reading - self.previous) / dt_s
        self.previous = reading
        tau = self.p.rate_filter_tau_s
        if tau > 0:
            self.rate = self.rate + (1.0 - np.exp(-dt_s / tau)) * (raw - self.rate)
        else:
            self.rate = raw
        return {"q_meas": reading, "qd_meas": self.rate.copy()}
