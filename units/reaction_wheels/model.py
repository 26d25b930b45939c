"""Reaction-wheel assembly: four wheels in a pyramid (paper §2.2).

Sign conventions (docs/signals.md):
  tau_rw_C  torque the assembly exerts ON THE BUS, in C (N m). A wheel spun up by
            its motor with torque tau_i (on the wheel, along its axis a_i) pushes
            the bus with -tau_i a_i, so tau_rw_C = -A tau_net.
  h_rw_C    total angular momentum of the wheels relative to the bus, in C (N m s):
            h_rw_C = A J Omega. (The bus rate's share J a_i . w is left to the plant,
            which owns the bus rate; it is negligible for J << bus inertia.)
  The plant adds the gyroscopic coupling -w x h_rw_C itself.

Per wheel i (axis a_i, column i of A): the commanded bus torque is distributed by the
minimum-norm pseudo-inverse, tau_cmd_i = -(A^+ tau_rw_cmd_C)_i, scaled down as a
whole (keeping its direction) if any wheel would exceed the torque limit; the motor
follows with a first-order lag; friction is Coulomb (tanh-regularised near zero speed
so the integrator does not chatter) plus viscous; the motor cannot drive a wheel
beyond its speed limit (momentum limit / J). Integrated on an internal clock (1 ms).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proxops.units.common.checks import finite_vector
from proxops.units.common.sampling import TickClock

N_WHEELS = 4


def pyramid_axes(elevation_rad: float) -> np.ndarray:
    """3 x 4 matrix of wheel spin axes in C: azimuths 45, 135, 225, 315 deg about z,
    each axis raised by `elevation_rad` out of the x-y plane towards +z."""
    az = np.deg2rad([45.0, 135.0, 225.0, 315.0])
    ce, se = np.cos(elevation_rad), np.sin(elevation_rad)
    return np.vstack((ce * np.cos(az), ce * np.sin(az), np.full(4, se)))


@dataclass
class WheelParams:
    # the spacecraft's, no default: the scenario's [system.wheels] (README.md, Parameters)
    torque_max_Nm: float                     # motor torque limit of one wheel
    momentum_max_Nms: float                  # momentum capacity of one wheel
    inertia_kgm2: float                      # spin-axis inertia of one wheel
    motor_time_constant_s: float = 0.02      # current loop + drive electronics (assumed)
    # friction: the Honeywell Constellation series datasheet (HR12/HR14/HR16: 0.5 mN m
    # static friction; README.md), the same for every scenario's wheels
    coulomb_friction_Nm: float = 0.0005
    viscous_friction_Nms: float = 1.0e-6     # N m per rad/s
    coulomb_smoothing_rad_s: float = 0.5     # speed over which Coulomb friction builds up
    elevation_rad: float = float(np.arcsin(1.0 / np.sqrt(3.0)))  # 35.26 deg: equal authority per axis
    tick_s: float = 0.001
    wheel_speed0_rad_s: tuple = (0.0, 0.0, 0.0, 0.0)

    def check(self) -> None:
        for name in ("torque_max_Nm", "momentum_max_Nms", "inertia_kgm2", "motor_time_constant_s", "tick_s",
                     "coulomb_smoothing_rad_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"reaction wheel parameter {name} must be positive, got {getattr(self, name)!r}")
        for name in ("coulomb_friction_Nm", "viscous_friction_Nms"):
            if getattr(self, name) < 0:
                raise ValueError(f"reaction wheel parameter {name} must be >= 0, got {getattr(self, name)!r}")
        if len(self.wheel_speed0_rad_s) != N_WHEELS:
            raise ValueError("wheel_speed0_rad_s needs four values")


class ReactionWheelAssembly:
    def __init__(self, p: WheelParams, t0_s: float = 0.0):
        p.check()
        self.p = p
        self.A = pyramid_axes(p.elevation_rad)
        self.A_pinv = np.linalg.pinv(self.A)
        self.speed_max_rad_s = p.momentum_max_Nms / p.inertia_kgm2
        self.speed_rad_s = np.array(p.wheel_speed0_rad_s, dtype=float)
        if np.any(np.abs(self.speed_rad_s) > self.speed_max_rad_s):
            raise ValueError("wheel_speed0_rad_s exceeds the speed limit momentum_max_Nms / inertia_kgm2")
        self.motor_torque_Nm = np.zeros(N_WHEELS)  # lagged motor torque on each wheel
        self.lag = float(np.exp(-p.tick_s / p.motor_time_constant_s))
        self.clock = TickClock(p.tick_s, t0_s)
        self.saturated = False

    def wheel_torque_commands(self, tau_rw_cmd_C) -> tuple[np.ndarray, bool]:
        """Minimum-norm wheel motor torques for a bus torque, scaled to the limit."""
        tau_w = -self.A_pinv @ np.asarray(tau_rw_cmd_C, dtype=float)
        peak = np.max(np.abs(tau_w))
        if peak > self.p.torque_max_Nm:
            return tau_w * (self.p.torque_max_Nm / peak), True
        return tau_w, False

    def friction_Nm(self, speed_rad_s: np.ndarray) -> np.ndarray:
        return -(self.p.coulomb_friction_Nm * np.tanh(speed_rad_s / self.p.coulomb_smoothing_rad_s)
                 + self.p.viscous_friction_Nms * speed_rad_s)

    def step(self, t_s: float, dt_s: float, tau_rw_cmd_C) -> dict:
        if dt_s <= 0:
            raise ValueError(f"communication step must be positive, got {dt_s} s")
        command = finite_vector(tau_rw_cmd_C, 3)
        if command is None:
            raise ValueError(f"tau_rw_cmd_C must be three finite torques, got {tau_rw_cmd_C!r}")
        tau_target, torque_limited = self.wheel_torque_commands(command)
        # The 1 kHz loop runs on Python floats, wheel by wheel: on four values the
        # ~20 numpy calls per tick cost ten times the arithmetic (a 10 ms step:
        # README "Cost"). Each operation is the vectorised update's, in its
        # order, and tanh is still numpy's (one call on the four speeds; libm's
        # may round differently), so the results are the same bit for bit.
        p = self.p
        lag, speed_max, inertia = self.lag, self.speed_max_rad_s, p.inertia_kgm2
        coulomb, viscous, smoothing = p.coulomb_friction_Nm, p.viscous_friction_Nms, p.coulomb_smoothing_rad_s
        target = tau_target.tolist()
        motor = self.motor_torque_Nm.tolist()
        speed = self.speed_rad_s.tolist()
        impulse = [0.0] * N_WHEELS  # integral of net torque on each wheel
        wheels = range(N_WHEELS)
        speed_limited = False
        for span, tick in self.clock.advance(t_s + dt_s):
            if tick:
                motor = [target[i] + (motor[i] - target[i]) * lag for i in wheels]
            coulomb_shape = np.tanh(np.array(speed) / smoothing).tolist()
            for i in wheels:
                drive, w = motor[i], speed[i]
                # the drive cannot push a wheel past its speed limit (back-EMF / software limit)
                if abs(w) >= speed_max and drive * w > 0:
                    drive = 0.0
                    speed_limited = True
                net = drive + -(coulomb * coulomb_shape[i] + viscous * w)
                speed[i] = w + net * span / inertia
                impulse[i] += net * span
        self.motor_torque_Nm = np.array(motor)
        self.speed_rad_s = np.array(speed)
        self.saturated = torque_limited or speed_limited
        return {
            "tau_rw_C": -(self.A @ np.array(impulse)) / dt_s,
            **self.state_outputs(),
        }

    def state_outputs(self) -> dict:
        return {
            "h_rw_C": self.A @ (self.p.inertia_kgm2 * self.speed_rad_s),
            "wheel_speed": self.speed_rad_s.copy(),
            "saturated": self.saturated,
        }

    def idle_outputs(self) -> dict:
        return {"tau_rw_C": np.zeros(3), **self.state_outputs()}
