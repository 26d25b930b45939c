"""The phase-B joint loop's delay margin (units/control/delay_margin.py): the
poles agree with a plain time recursion of the same loop, and for a fine step
the margin is the continuous PD loop's phase margin over its crossover."""
import numpy as np
import pytest

from proxops.units.control.delay_margin import delay_margin_steps, spectral_radius


def _recursion_grows(kp, kd, dt, tau, n, steps=4000) -> bool:
    """The loop written out step by step (not through the matrix)."""
    beta = 1.0 - np.exp(-dt / tau) if tau > 0 else 1.0
    q, v, q_prev, f = 1e-3, 0.0, 1e-3, 0.0
    pending = [0.0] * n
    peak_late = 0.0
    for k in range(steps):
        f = f + beta * ((q - q_prev) / dt - f)
        pending.append(-kp * q - kd * f)
        a = pending.pop(0)
        q_prev = q
        q, v = q + dt * v + 0.5 * dt * dt * a, v + dt * a
        if k > steps // 2:
            peak_late = max(peak_late, abs(q))
    return peak_late > 1e-3


@pytest.mark.parametrize("kp, kd, tau", [(1.06, 28.6, 0.02), (0.46, 12.69, 0.0), (0.2, 5.08, 0.02)])
def test_poles_agree_with_the_recursion_on_both_sides_of_the_margin(kp, kd, tau):
    dt = 0.01
    n = delay_margin_steps(kp, kd, dt, tau)
    assert n >= 0
    assert spectral_radius(kp, kd, dt, tau, n) < 1.0 <= spectral_radius(kp, kd, dt, tau, n + 1)
    assert not _recursion_grows(kp, kd, dt, tau, n, steps=20000)
    assert _recursion_grows(kp, kd, dt, tau, n + 2, steps=20000)


@pytest.mark.parametrize("kp, kd", [(1.06, 28.6), (0.46, 12.69), (0.59, 16.21)])
def test_fine_step_margin_is_phase_margin_over_crossover(kp, kd):
    # L(s) = (kd s + kp) / s^2: |L(jw)| = 1 at w^2 = (kd^2 + sqrt(kd^4 + 4 kp^2)) / 2,
    # phase margin atan2(kd w, kp); the hold and the count difference add dt
    w = np.sqrt(0.5 * (kd ** 2 + np.sqrt(kd ** 4 + 4.0 * kp ** 2)))
    margin_s = np.arctan2(kd * w, kp) / w
    dt = 1e-3
    n = delay_margin_steps(kp, kd, dt, 0.0, max_steps=1000)
    assert (n + 1) * dt == pytest.approx(margin_s, abs=2 * dt)
