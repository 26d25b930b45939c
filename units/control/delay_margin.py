"""Delay margin of the post-capture joint loop, from a linearised discrete loop.

With the computed-torque law and an exact model each joint is a double
integrator driven by its virtual input, q̈ = a, held over the control step dt
(zero-order hold). Around the hold reference the law is
a = −kp q − kd ṙ, with ṙ the encoder rate: the count difference over one step
(q_k − q_{k−1}) / dt through the encoders' first-order low-pass (time
constant ``rate_tau_s``, exact discretisation, as units/encoders does). In the
project's step order (plant → sensors → navigation → control → actuators in
each tick) the command computed from the samples at t_k acts over
[t_k, t_k+1]: no delay beyond the hold. ``extra_steps`` n delays it by n more
steps. The drives' current loop (kHz) and the quantisation are left out.

The margin is the largest n for which every closed-loop pole (eigenvalue of the
companion matrix below) lies inside the unit circle.
"""
from __future__ import annotations

import numpy as np


def loop_matrix(kp: float, kd: float, dt: float, rate_tau_s: float, extra_steps: int) -> np.ndarray:
    """Closed-loop transition matrix on x_k = [q_k, v_k, q_{k−1}, f_{k−1}, u_{k−1}..u_{k−n}]."""
    n = int(extra_steps)
    size = 4 + n
    beta = 1.0 - np.exp(-dt / rate_tau_s) if rate_tau_s > 0.0 else 1.0

    def advance(x):
        q, v, q_prev, f_prev = x[:4]
        f = f_prev + beta * ((q - q_prev) / dt - f_prev)
        u = -kp * q - kd * f
        history = np.concatenate(([u], x[4:]))      # u_k, u_{k−1}, .., u_{k−n}
        a = history[n]                              # the command computed n steps ago
        return np.concatenate(([q + dt * v + 0.5 * dt * dt * a, v + dt * a, q, f], history[:n]))

    return np.column_stack([advance(e) for e in np.eye(size)])


def spectral_radius(kp, kd, dt, rate_tau_s, extra_steps) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(loop_matrix(kp, kd, dt, rate_tau_s, extra_steps)))))


def delay_margin_steps(kp: float, kd: float, dt: float, rate_tau_s: float, max_steps: int = 2000) -> int:
    """Largest number of extra steps of delay with a stable loop (−1: unstable
    without; ``max_steps`` when stable up to there). Bisection: more delay never
    stabilises this loop again (a PD loop's phase only falls with delay), which
    the tests check at the boundary."""
    def stable(n):
        return spectral_radius(kp, kd, dt, rate_tau_s, n) < 1.0
    if not stable(0):
        return -1
    lo, hi = 0, 1                  # doubling up to the first unstable delay
    while stable(hi):
        if hi >= max_steps:
            return max_steps
        lo, hi = hi, min(2 * hi, max_steps)
    while hi - lo > 1:             # stable(lo), not stable(hi)
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo
