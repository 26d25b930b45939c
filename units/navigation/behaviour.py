"""Behavioural conformance check of the navigation slot (run by ``proxops check``).

"A navigation unit reports the scene its sensors describe": a static scene —
target 2.5 m ahead of the chaser along x_O, both at rest with the attitudes
of O, the arm still — is fed as steady body-camera fixes and encoder readings
(the ``[behaviour]`` table of the contract holds the values, computed for the
unit's neutral default mounting), or, for a unit without sensor inputs (the ideal twin),
as the truth inputs it declares. After settling, the estimates must place the
target relative to the chaser as the camera says, with a unit-norm attitude
that matches, the joints where the encoders read, zero relative rates, and
finite, non-negative covariance diagonals when the unit has them.

FMU-level code only (the harness speaks contract port names and FMU variable
names), so it judges a third-party navigation FMU as well as ours.
"""
from __future__ import annotations

import math


def _norm(v) -> float:
    return math.sqrt(sum(float(x) ** 2 for x in v))


def _sub(a, b):
    return [float(x) - float(y) for x, y in zip(a, b)]


def _relative_angle_rad(q_a, q_b) -> float:
    dot = abs(sum(float(x) * float(y) for x, y in zip(q_a, q_b)))
    return 2.0 * math.acos(min(1.0, dot / (_norm(q_a) * _norm(q_b))))


def _feed_sensors(h, s: dict, frame: int) -> None:
    h.set("cs_r_F_S", s["cs_r_F_S"])
    h.set("cs_q_S_F", s["cs_q_S_F"])
    h.set("cs_valid", True)
    h.set("cs_t_image", h.t)  # a new frame every step, taken now (the chaser's gyro
    # reads zero: it is inertially fixed, so it turns by the orbit rate relative to
    # O and the relative position in O moves by ~2.5 mm in 1 s -- inside tolerance)
    h.set("q_meas", s["q_rad"])
    h.set("qd_meas", [0.0] * 7)


def _set_vector(h, name: str, values) -> None:
    """A non-contract vector input goes element by element (structured names)."""
    for i, value in enumerate(values, start=1):
        h.set(f"{name}[{i}]", float(value))


def _feed_truth(h, s: dict) -> None:
    r_T_O = [0.0, 0.0, 0.0]
    r_C_O = _sub(r_T_O, s["r_TC_O"])
    for name, value in (("r_C_O", r_C_O), ("r_T_O", r_T_O), ("q", s["q_rad"])):
        _set_vector(h, name, value)


def navigation_reports_static_scene(h, settings: dict) -> list[tuple[bool, str]]:
    sensors = h.has("cs_r_F_S")
    h.start(parameters=settings.get("parameters"))
    steps = int(settings.get("settle_steps", 50))
    for k in range(steps):
        if sensors:
            _feed_sensors(h, settings, k)
        else:
            _feed_truth(h, settings)
        h.step()
    r_C, r_T = h.get("r_C_O_est"), h.get("r_T_O_est")
    q_C, q_T = h.get("q_O_C_est"), h.get("q_O_T_est")
    expected = [float(x) for x in settings["r_TC_O"]]
    tol_r = float(settings.get("tolerance_m", 0.01))
    tol_a = math.radians(float(settings.get("tolerance_deg", 0.5)))
    r_err = _norm(_sub(_sub(r_T, r_C), expected))
    results = [
        (r_err <= tol_r, f"target relative to the chaser: error {r_err * 1e3:.2f} mm "
                         f"({'<=' if r_err <= tol_r else '>'} {tol_r * 1e3:g} mm)"),
        (max(abs(_norm(q_C) - 1.0), abs(_norm(q_T) - 1.0)) < 1e-6, "attitude estimates have unit norm"),
    ]
    rel = _relative_angle_rad(q_C, q_T)
    results.append((rel <= tol_a, f"relative attitude of T and C: {math.degrees(rel):.3f} deg "
                                  f"(scene: 0, tolerance {math.degrees(tol_a):g} deg)"))
    q_err = max(abs(a - b) for a, b in zip(h.get("q_est"), settings["q_rad"]))
    results.append((q_err <= 1e-3, f"joint angles: max error {q_err:.2e} rad"))
    w_rel = _norm(_sub(h.get("w_TO_T_est"), h.get("w_CO_C_est")))
    tol_w = math.radians(float(settings.get("tolerance_rate_deg_s", 0.1)))
    results.append((w_rel <= tol_w, f"relative rate of T and C: {math.degrees(w_rel):.4f} deg/s "
                                    f"(scene: 0, tolerance {math.degrees(tol_w):g} deg/s)"))
    covs = [p for p in ("P_r_C_O", "P_att_T", "P_r_G_O", "P_q") if h.has(p)]
    bad = [p for p in covs if not all(math.isfinite(x) and x >= 0.0 for x in h.get(p))]
    if covs:
        results.append((not bad, "covariance diagonals finite and >= 0" if not bad
                        else f"covariance diagonals negative or not finite: {', '.join(bad)}"))
    return results
