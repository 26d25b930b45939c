"""Strapdown IMU: three-axis gyro and accelerometer (paper §5; datasheet values: README.md).

Each measurement is one sample taken at the end of a communication step of length
dt from the truth held over that step (the rate / specific force the plant output):

  gyro   w_meas = Q_w( (I + M_w)(1 + S_w) w_true + b_w + n_w )
  accel  f_meas = Q_f( (I + M_f)(1 + S_f) f_true + b_f + n_f )

  n      white noise of the sample average: sigma = ARW / sqrt(dt) (resp. VRW), so the
         Allan deviation at tau = 1 s equals the ARW whatever the sample rate;
  b      turn-on bias (drawn once) + bias instability as a first-order Gauss-Markov
         process (stationary, exact discretisation over dt) + rate random walk;
  S, M   scale-factor error and axis misalignment, drawn once per unit (seed);
  Q      rounding to the output resolution (LSB).

Defaults: Safran Sensonor STIM300 datasheet (10 g accelerometers), see README.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from proxops.units.common.checks import finite_vector

DEG = np.pi / 180.0
HOUR_S = 3600.0
G0 = 9.80665

# Allan deviation minimum of a first-order Gauss-Markov process is ~0.62 sigma_GM
# (reached at tau ~ 1.9 T_c): used to turn a datasheet bias instability into sigma_GM.
GM_ALLAN_MIN_FACTOR = 0.62


@dataclass
class InertialChannelParams:
    """One sensor triad. Units: rad/s (gyro) or m/s^2 (accelerometer) for rates."""

    white_noise: float            # ARW [rad/s/sqrt(Hz) = rad/sqrt(s)] or VRW [m/s/sqrt(s)]
    bias_instability: float       # Allan-deviation floor [rad/s] or [m/s^2]
    bias_correlation_s: float     # Gauss-Markov correlation time of the instability
    bias_random_walk: float       # [rad/s/sqrt(s)] or [m/s^2/sqrt(s)]
    turn_on_bias_sigma: float     # residual turn-on bias after calibration, 1 sigma
    scale_factor_sigma: float     # 1 sigma, dimensionless
    misalignment_sigma_rad: float
    resolution: float             # output LSB; 0 = no quantisation

    def check(self, label: str) -> None:
        for name, value in vars(self).items():
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"IMU {label} parameter {name} must be finite and >= 0, got {value!r}")
        if self.bias_instability > 0 and self.bias_correlation_s <= 0:
            raise ValueError(f"IMU {label} bias_correlation_s must be > 0 when bias_instability is set")


def stim300_gyro() -> InertialChannelParams:
    return InertialChannelParams(
        white_noise=0.15 * DEG / np.sqrt(HOUR_S),        # ARW 0.15 deg/sqrt(h)
        bias_instability=0.5 * DEG / HOUR_S,             # 0.5 deg/h (Allan floor)
        bias_correlation_s=100.0,                        # our choice: floor near 200 s
        bias_random_walk=0.0,
        turn_on_bias_sigma=0.0,                          # assume calibrated in orbit
        scale_factor_sigma=500e-6 / 3.0,                 # +-500 ppm taken as 3 sigma
        misalignment_sigma_rad=1e-3 / 3.0,               # 1 mrad taken as 3 sigma
        resolution=0.22 * DEG / HOUR_S,                  # output resolution 0.22 deg/h
    )


def stim300_accel() -> InertialChannelParams:
    return InertialChannelParams(
        white_noise=0.06 / np.sqrt(HOUR_S),              # VRW 0.06 m/s/sqrt(h)
        bias_instability=0.05e-3 * G0,                   # 0.05 mg
        bias_correlation_s=100.0,
        bias_random_walk=0.0,
        turn_on_bias_sigma=0.75e-3 * G0 / 3.0,           # +-0.75 mg on/off repeatability as 3 sigma
        scale_factor_sigma=300e-6 / 3.0,                 # +-300 ppm as 3 sigma
        misalignment_sigma_rad=1e-3 / 3.0,
        resolution=1.9e-6 * G0,                          # 1.9 ug LSB (10 g range)
    )


class InertialChannel:
    """One triad's error model, with its own random stream.

    A sample is a dozen operations on three numbers: they run on Python floats
    (numpy's per-call cost on 3-vectors was ~10 times the arithmetic: README
    "Cost"), with the same operations in the same order as the vectorised
    form, the gain product still numpy's and the normal draws taken from a
    block drawn ahead from the same stream (standard_normal fills a block with
    the numbers successive calls would return), so the samples are the same
    bit for bit."""

    #: steps of normal draws taken from the stream at once
    DRAW_BLOCK_STEPS = 64

    def __init__(self, p: InertialChannelParams, rng: np.random.Generator, label: str):
        p.check(label)
        self.p = p
        self.rng = rng
        self.sigma_gm = p.bias_instability / GM_ALLAN_MIN_FACTOR
        self.turn_on_bias = p.turn_on_bias_sigma * rng.standard_normal(3)
        self._bias_gm = (self.sigma_gm * rng.standard_normal(3)).tolist()  # start stationary
        self._bias_rw = [0.0, 0.0, 0.0]
        scale = 1.0 + p.scale_factor_sigma * rng.standard_normal(3)
        tilt = p.misalignment_sigma_rad * rng.standard_normal((3, 3))
        np.fill_diagonal(tilt, 0.0)  # off-diagonal terms: each axis leaning towards the others
        self.gain = (np.eye(3) + tilt) * scale  # columns scaled: (I + M) diag(1 + S)
        self._turn_on = self.turn_on_bias.tolist()
        self._constants: tuple | None = None
        # per sample: 3 draws for the Gauss-Markov bias (if any), 3 for the random
        # walk (if any), 3 for the white noise, in that order
        self._draws_per_step = 3 * (1 + (self.sigma_gm > 0) + (p.bias_random_walk > 0))
        self._draws: list = []
        self._next_draw = 0

    @property
    def bias_gm(self) -> np.ndarray:
        return np.array(self._bias_gm)

    @property
    def bias_rw(self) -> np.ndarray:
        return np.array(self._bias_rw)

    @property
    def bias(self) -> np.ndarray:
        return self.turn_on_bias + self.bias_gm + self.bias_rw

    def _step_constants(self, dt_s: float) -> tuple:
        """(phi, Gauss-Markov drive, random-walk drive, white-noise scale) for a
        step of dt_s: the same scalars as written out in the updates below,
        remembered for the last dt (the step is fixed in a run, and these scalar
        numpy calls cost about as much as the rest of the sample)."""
        cached = self._constants
        if cached is None or cached[0] != dt_s:
            p = self.p
            phi = np.exp(-dt_s / p.bias_correlation_s)
            cached = self._constants = (dt_s, float(phi), float(self.sigma_gm * np.sqrt(1 - phi * phi)),
                                        float(p.bias_random_walk * np.sqrt(dt_s)),
                                        float(p.white_noise / np.sqrt(dt_s)))
        return cached[1:]

    def _step_draws(self) -> list:
        """This sample's standard normal draws (see _draws_per_step)."""
        if self._next_draw == len(self._draws):
            self._draws = self.rng.standard_normal((self.DRAW_BLOCK_STEPS, self._draws_per_step)).tolist()
            self._next_draw = 0
        row = self._draws[self._next_draw]
        self._next_draw += 1
        return row

    def measure(self, truth, dt_s: float) -> np.ndarray:
        phi, gm_drive, rw_drive, noise_scale = self._step_constants(dt_s)
        z = self._step_draws()
        k = 0
        if self.sigma_gm > 0:
            self._bias_gm = [phi * b + gm_drive * n for b, n in zip(self._bias_gm, z[0:3])]
            k = 3
        if self.p.bias_random_walk > 0:
            self._bias_rw = [b + rw_drive * n for b, n in zip(self._bias_rw, z[k:k + 3])]
            k += 3
        sensed = (self.gain @ np.asarray(truth, dtype=float)).tolist()
        value = [g + (t + gm + rw) + noise_scale * n for g, t, gm, rw, n in
                 zip(sensed, self._turn_on, self._bias_gm, self._bias_rw, z[k:k + 3])]
        resolution = self.p.resolution
        if resolution > 0:
            value = [_rint(v / resolution) * resolution for v in value]
        return np.array(value)


def _rint(x: float) -> float:
    """np.rint of one float (half to even, the sign of a zero kept, inf and NaN
    unchanged): Python's round() rounds half to even too but returns an int,
    which has no -0."""
    if not math.isfinite(x):
        return x
    return math.copysign(float(round(x)), x)


@dataclass
class ImuParams:
    gyro: InertialChannelParams
    accel: InertialChannelParams
    seed: int = 0


def default_imu_params(seed: int = 0) -> ImuParams:
    return ImuParams(gyro=stim300_gyro(), accel=stim300_accel(), seed=seed)


class Imu:
    def __init__(self, p: ImuParams):
        # two independent streams from one seed, so switching one channel's noise off
        # leaves the other channel's numbers unchanged
        gyro_seq, accel_seq = np.random.SeedSequence(p.seed).spawn(2)
        self.gyro = InertialChannel(p.gyro, np.random.default_rng(gyro_seq), "gyro")
        self.accel = InertialChannel(p.accel, np.random.default_rng(accel_seq), "accelerometer")

    def step(self, t_s: float, dt_s: float, w_CI_C, f_imu_C) -> dict:
        if dt_s <= 0:
            raise ValueError(f"communication step must be positive, got {dt_s} s")
        for name, v in (("w_CI_C", w_CI_C), ("f_imu_C", f_imu_C)):
            if finite_vector(v, 3) is None:
                raise ValueError(f"IMU input {name} must be three finite values, got {v!r}")
        return {"w_meas_C": self.gyro.measure(w_CI_C, dt_s), "f_meas_C": self.accel.measure(f_imu_C, dt_s)}

    @staticmethod
    def idle_outputs(w_CI_C, f_imu_C) -> dict:
        """Time-zero outputs: no sample has been integrated yet, so the truth passes
        through (a real IMU's first packet comes one sample period after power-on)."""
        return {"w_meas_C": np.asarray(w_CI_C, dtype=float).copy(), "f_meas_C": np.asarray(f_imu_C, dtype=float).copy()}
