"""A fixed-rate internal clock for units that run faster (or slower) than their
communication step: PWM modulators, motor current loops, sensors with their own
update rate.

Ticks fall at absolute times ``t0 + k * period`` computed from the integer k, so a
unit's internal schedule never drifts and does not depend on how the master slices
time into communication steps (a 10 ms step and ten 1 ms steps give the same ticks).
A tick exactly at the end of a step belongs to the next step, so each tick is
processed once, at the start of the interval it governs.
"""
from __future__ import annotations

import math
from collections.abc import Iterator

# Two times closer than this are the same instant (float times built by a master
# that counts integer ticks agree far better than 1 ns).
TIME_EPS_S = 1e-9


class TickClock:
    """Splits [t, t_end) into spans between internal ticks.

    ``advance(t_end)`` yields ``(span_s, tick)`` pairs in time order: first the tick
    flag says whether a tick happens at the *start* of the span (handle it, then
    integrate over ``span_s``). Spans sum to ``t_end - t`` exactly (up to rounding).
    """

    def __init__(self, period_s: float, t0_s: float = 0.0):
        if not (period_s > 0.0 and math.isfinite(period_s)):
            raise ValueError(f"tick period must be a positive finite time, got {period_s!r} s")
        self.period_s = float(period_s)
        self.t0_s = float(t0_s)
        self.k_next = 0          # index of the next tick not yet handled
        self.t_s = float(t0_s)   # time up to which the owner has been advanced

    def tick_time(self, k: int) -> float:
        return self.t0_s + k * self.period_s

    def advance(self, t_end_s: float) -> Iterator[tuple[float, bool]]:
        if t_end_s < self.t_s - TIME_EPS_S:
            raise ValueError(f"time went backwards: {t_end_s!r} s < {self.t_s!r} s")
        # tick_time, min and max written out on locals (the same operations, so
        # the same spans): this runs at every tick of several units, where the
        # calls cost more than the arithmetic. The clock's state is stored at
        # the same points as before, so a consumer may stop early or read it.
        t0, period = self.t0_s, self.period_s
        t_last = t_end_s - TIME_EPS_S
        k, t = self.k_next, self.t_s
        while True:
            t_tick = t0 + k * period
            if t_tick < t_last:
                if t_tick > t + TIME_EPS_S:
                    yield t_tick - t, False  # plain span up to the tick
                    self.t_s = t = t_tick
                self.k_next = k = k + 1
                t_following = t0 + k * period
                if t_end_s < t_following:
                    t_following = t_end_s
                span = t_following - t
                if not span > 0.0:
                    span = 0.0
                if t_following > t:
                    t = t_following
                self.t_s = t
                yield span, True
            else:
                if t_end_s > t:
                    yield t_end_s - t, False
                    self.t_s = t = t_end_s
                return
