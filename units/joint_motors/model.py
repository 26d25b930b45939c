"""Seven BLDC joint drives with their low-level current (torque) loop (paper §2.2,
§6.1.1: the PID loop is what delays the joint torques and makes them overshoot).

Per joint, with gear ratio N (motor turns per joint turn):
  torque reference      i_ref = clip(tau_cmd, +-tau_max) / (N kt)
  digital PID at loop_rate_Hz on the current error plus back-EMF feedforward
  ke N qd (the drive's own speed measurement, as field-oriented drives do), output
  voltage clipped to the bus voltage, conditional-integration anti-windup, and one loop period of
  computation delay (the voltage computed at tick k is applied from tick k+1, as in a
  drive whose PWM is updated once per control cycle);
  winding (per phase-equivalent DC model of a BLDC motor)
                        L di/dt = V - R i - ke N qd      (back-EMF from the joint rate)
  joint torque          tau = clip(N kt i, +-tau_max)    (driver current limit)
The winding equation is solved exactly between loop ticks (V and qd constant), so the
result does not depend on the communication step; the output is the torque averaged
over the step, which is the impulse the plant (holding its inputs) must receive.
Rotor inertia, gear friction and compliance are left out: the plant's harmonic
drives (drive_model = 1, units/plant/src/drives.c) own the mechanics.

Position loop (``position_loop``, off by default): around the current loop, a PID
on the motor-side angle and rate (joint side, q_motor and qd_motor of the plant:
the drive's own motor encoder) against the guidance's joint references, added to
the controller's torque command, which becomes its feed-forward:
  tau_ref = tau_cmd + kp (q_ref - q_motor) + kd (qd_ref - qd_motor) + ki integral(q_ref - q_motor)
It is sampled once per communication step (the plant gives the motor's states at
that rate), and its integral is what carries the gear friction the feed-forward
alone leaves as a steady error (README.md: structure, gains, their derivation).
While ``ref_valid`` is false (no reference yet) the loop is off and its integral
held at zero.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proxops.units.common.sampling import TickClock

N_JOINTS = 7


@dataclass
class MotorParams:
    # the motor's hardware, no default: the scenario's [system.drives] (README.md,
    # "Parameters and their source")
    resistance_ohm: float                   # terminal resistance phase to phase
    inductance_H: float                     # terminal inductance phase to phase
    torque_constant_Nm_A: float             # motor side
    back_emf_V_s_rad: float                 # motor side
    gear_ratio: float                       # motor turns per joint turn
    bus_voltage_V: float
    torque_max_Nm: float                    # joint side
    kp_V_A: float                           # PI gains on the current error, tuned on the winding
    ki_V_As: float                          # (README.md; the scenario's [system.drives])
    loop_rate_Hz: float = 1000.0
    kd_V_s_A: float = 0.0
    compute_delay_ticks: int = 1
    # Without it the PID alone must reject the back-EMF, which changes each time the
    # plant's joint rate is re-sampled: over a 10 ms communication step that acts as
    # a delayed ~20 N m/(rad/s) damper, and on the light wrist link (~0.01 kg m2) the
    # co-simulation loop diverges by x(-20) per step.
    emf_feedforward: bool = True
    # position/rate loop around the current loop (module docstring, README.md)
    position_loop: bool = False
    kp_pos_Nm_rad: float = 0.0
    kd_pos_Nm_s_rad: float = 0.0
    ki_pos_Nm_rad_s: float = 0.0

    def check(self) -> None:
        for name in ("resistance_ohm", "inductance_H", "torque_constant_Nm_A", "gear_ratio", "bus_voltage_V",
                     "torque_max_Nm", "loop_rate_Hz"):
            if not getattr(self, name) > 0:
                raise ValueError(f"joint motor parameter {name} must be positive, got {getattr(self, name)!r}")
        for name in ("back_emf_V_s_rad", "kp_V_A", "ki_V_As", "kd_V_s_A", "kp_pos_Nm_rad",
                     "kd_pos_Nm_s_rad", "ki_pos_Nm_rad_s"):
            if getattr(self, name) < 0:
                raise ValueError(f"joint motor parameter {name} must be >= 0, got {getattr(self, name)!r}")
        if self.compute_delay_ticks not in (0, 1):
            raise ValueError(f"compute_delay_ticks must be 0 or 1, got {self.compute_delay_ticks!r}")


class JointMotorDrives:
    def __init__(self, p: MotorParams, t0_s: float = 0.0):
        p.check()
        self.p = p
        self.period_s = 1.0 / p.loop_rate_Hz
        self.torque_per_amp = p.gear_ratio * p.torque_constant_Nm_A  # N m (joint) per A
        self.current_A = np.zeros(N_JOINTS)
        self.integral_V = np.zeros(N_JOINTS)
        self.error_prev_A = np.zeros(N_JOINTS)
        self.voltage_applied_V = np.zeros(N_JOINTS)
        self.voltage_next_V = np.zeros(N_JOINTS)
        self.clock = TickClock(self.period_s, t0_s)
        self.tau_e_s = p.inductance_H / p.resistance_ohm
        self._decays: dict[float, float] = {}
        self.position_integral_rad_s = np.zeros(N_JOINTS)

    def _pid_tick(self, current_ref_A: np.ndarray, emf_V: np.ndarray, rails_V=None) -> None:
        """One current-loop sample; ``rails_V`` = (low, high) PID output limits,
        constant over a communication step (computed here when not given)."""
        p = self.p
        error = current_ref_A - self.current_A
        derivative = (error - self.error_prev_A) / self.period_s
        self.error_prev_A = error
        integral_try = self.integral_V + p.ki_V_As * error * self.period_s
        unclipped = p.kp_V_A * error + integral_try + p.kd_V_s_A * derivative
        low_V, high_V = self._rails(emf_V) if rails_V is None else rails_V
        # maximum/minimum is what np.clip computes (NaN included), without its
        # Python-level dispatch: this runs 7 joints x 1000 ticks per second
        voltage = np.minimum(np.maximum(unclipped, low_V), high_V)
        # anti-windup: keep integrating only while the output is not pinned at the rail
        winding_up = (voltage != unclipped) & (np.sign(error) == np.sign(unclipped))
        self.integral_V = np.where(winding_up, self.integral_V, integral_try)
        if p.compute_delay_ticks:
            self.voltage_applied_V, self.voltage_next_V = self.voltage_next_V, voltage
        else:
            self.voltage_applied_V = voltage

    def _rails(self, emf_V: np.ndarray):
        """The PID's share of the bus: what the back-EMF feedforward leaves of it."""
        p = self.p
        ff = emf_V if p.emf_feedforward else 0.0
        return -p.bus_voltage_V - ff, p.bus_voltage_V - ff

    def _winding(self, span_s: float, emf_V: np.ndarray) -> np.ndarray:
        """Exact RL response over span_s; returns the integral of the current (A s)."""
        volts = self.voltage_applied_V
        if self.p.emf_feedforward:  # from the rate now: it is not a computed quantity
            volts = np.minimum(np.maximum(volts + emf_V, -self.p.bus_voltage_V), self.p.bus_voltage_V)
        i_inf = (volts - emf_V) / self.p.resistance_ohm
        decay = self._decay(span_s)
        charge = i_inf * span_s + (self.current_A - i_inf) * self.tau_e_s * (1.0 - decay)
        self.current_A = i_inf + (self.current_A - i_inf) * decay
        return charge

    def _decay(self, span_s: float):
        """exp(-span / tau_e), remembered per span: the spans repeat (ticks at
        1 kHz in fixed communication steps), the scalar np.exp call is not free."""
        decay = self._decays.get(span_s)
        if decay is None:
            if len(self._decays) > 64:   # irregular steps: keep the table small
                self._decays.clear()
            decay = self._decays[span_s] = np.exp(-span_s / self.tau_e_s)
        return decay

    def _position_loop_torque(self, dt_s, tau_cmd, q_motor, qd_motor, q_ref, qd_ref, ref_valid):
        """The loop's torque over this step, added to the feed-forward tau_cmd.
        Anti-windup: the integral stands still while the total is at the torque
        limit in the direction the error pushes."""
        p = self.p
        if not (p.position_loop and ref_valid):
            self.position_integral_rad_s[:] = 0.0
            return np.zeros(N_JOINTS)
        error = q_ref - q_motor
        pd = p.kp_pos_Nm_rad * error + p.kd_pos_Nm_s_rad * (qd_ref - qd_motor)
        integral_try = self.position_integral_rad_s + error * dt_s
        total = tau_cmd + pd + p.ki_pos_Nm_rad_s * integral_try
        pinned = (np.abs(total) > p.torque_max_Nm) & (np.sign(error) == np.sign(total))
        self.position_integral_rad_s = np.where(pinned, self.position_integral_rad_s, integral_try)
        return pd + p.ki_pos_Nm_rad_s * self.position_integral_rad_s

    def step(self, t_s: float, dt_s: float, tau_q_cmd, qd, q_motor=None, q_ref=None, qd_ref=None,
             ref_valid: bool = True) -> dict:
        """One communication step. ``qd`` is the motor's rate (joint side, back-EMF
        and the position loop's rate); ``q_motor``, ``q_ref``, ``qd_ref`` are read
        only with ``position_loop`` on."""
        if dt_s <= 0:
            raise ValueError(f"communication step must be positive, got {dt_s} s")
        tau_cmd = np.asarray(tau_q_cmd, dtype=float)
        qd = np.asarray(qd, dtype=float)
        inputs = [("tau_q_cmd", tau_cmd), ("qd", qd)]
        if self.p.position_loop:
            q_motor, q_ref, qd_ref = (np.asarray(v, dtype=float) for v in (q_motor, q_ref, qd_ref))
            inputs += [("q_motor", q_motor), ("q_ref", q_ref), ("qd_ref", qd_ref)]
        for name, v in inputs:
            if v.shape != (N_JOINTS,) or not np.all(np.isfinite(v)):
                raise ValueError(f"{name} must be {N_JOINTS} finite values, got {v!r}")
        tau_max = self.p.torque_max_Nm
        tau_ref = tau_cmd + self._position_loop_torque(dt_s, tau_cmd, q_motor, qd, q_ref, qd_ref,
                                                       bool(ref_valid))
        current_ref = np.clip(tau_ref, -tau_max, tau_max) / self.torque_per_amp
        emf = self.p.back_emf_V_s_rad * self.p.gear_ratio * qd
        charge = np.zeros(N_JOINTS)
        rails = self._rails(emf)
        for span, tick in self.clock.advance(t_s + dt_s):
            if tick:
                self._pid_tick(current_ref, emf, rails)
            if span > 0:
                charge += self._winding(span, emf)
        tau = np.clip(self.torque_per_amp * charge / dt_s, -tau_max, tau_max)
        return {"tau_q": tau}

    def idle_outputs(self) -> dict:
        return {"tau_q": np.clip(self.torque_per_amp * self.current_A, -self.p.torque_max_Nm, self.p.torque_max_Nm)}
