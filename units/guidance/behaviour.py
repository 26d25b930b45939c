"""Behavioural conformance checks of the guidance slot (run by ``proxops check``).

FMU-level code only (the Harness speaks contract port names), so they judge a
third-party guidance as well as ours. Parameters named in the settings are
applied only where the FMU has them (a foreign guidance may time its manoeuvre
otherwise; the contract's timeline parameters are the slot's own). The
contract's ``[behaviour.system]`` table is the spacecraft of both checks (the
nominal arm a guidance is told about), applied the same way.

* :func:`holds_the_rest_pose`: at a consistent rest state with the manoeuvre
  not started, the references are the state itself, at rest: bus pose = its
  estimate, joints = their estimates, every rate and acceleration zero; phase
  A, gripper open.
* :func:`reaches_the_grasp_point`: with a grasping point at rest and a short
  timeline, the end-effector reference ends on the grasping point at t_grasp
  (attitude aligned with G), the phases run 0 → 1 → 2 at t_grasp and
  t_grasp + capture_duration, and the gripper closes at t_grasp.
"""
from __future__ import annotations

import math

from proxops.units.common.slot_checks import applicable_parameters as _applicable


def _qangle_deg(a, b) -> float:
    dot = abs(sum(x * y for x, y in zip(a, b)))
    na = math.sqrt(sum(x * x for x in a))
    nb = math.sqrt(sum(x * x for x in b))
    return math.degrees(2.0 * math.acos(min(1.0, dot / (na * nb))))


_AT_REST = ("v_C_O_ref", "a_C_O_ref", "w_CO_C_ref", "dw_CO_C_ref", "v_E_O_ref", "w_EO_E_ref",
            "qd_ref", "qdd_ref")


def holds_the_rest_pose(h, settings: dict) -> list[tuple[bool, str]]:
    truth = dict(settings.get("truth", {}))
    h.start(parameters=_applicable(h, {**settings.get("system", {}), **settings.get("parameters", {})}),
            inputs=truth)
    tol = float(settings.get("tolerance", 1e-9))
    r_C = truth.get("r_C_O_est", [0.0, 0.0, 0.0])
    q_C = truth.get("q_O_C_est", [1.0, 0.0, 0.0, 0.0])
    q = truth.get("q_est", [0.0] * 7)
    worst = {"bus position": 0.0, "bus attitude": 0.0, "joints": 0.0, "rates": 0.0}
    gripped, phases = False, set()
    for _ in range(int(settings.get("samples", 50))):
        h.step()
        worst["bus position"] = max(worst["bus position"],
                                    max(abs(a - b) for a, b in zip(h.get("r_C_O_ref"), r_C)))
        worst["bus attitude"] = max(worst["bus attitude"],
                                    math.radians(_qangle_deg(h.get("q_O_C_ref"), q_C)))
        worst["joints"] = max(worst["joints"], max(abs(a - b) for a, b in zip(h.get("q_ref"), q)))
        for name in _AT_REST:
            worst["rates"] = max([worst["rates"]] + [abs(float(x)) for x in h.get(name)])
        gripped |= bool(h.get("grip")[0])
        phases.add(int(h.get("phase")[0]))
    results = [(v <= tol, f"{k}: largest reference offset from the rest state {v:.3g} "
                          f"{'<=' if v <= tol else '>'} {tol:.3g}") for k, v in worst.items()]
    results.append((not gripped, "gripper stays open at rest" if not gripped else "gripper closed at rest"))
    results.append((phases == {0}, f"phase at rest: {sorted(phases)} (expected [0])"))
    return results


def reaches_the_grasp_point(h, settings: dict) -> list[tuple[bool, str]]:
    truth = dict(settings.get("truth", {}))
    timeline = {"t_start_s": 0.0, "t_point_s": 2.0, "t_grasp_s": 3.0, "capture_duration_s": 0.5}
    timeline.update(settings.get("reach_parameters", {}))
    h.start(parameters=_applicable(h, {**settings.get("system", {}), **timeline}), inputs=truth)
    t_grasp = float(timeline["t_grasp_s"])
    t_b = t_grasp + float(timeline["capture_duration_s"])
    dt = h.step_size
    r_G = truth.get("r_G_O_est", [0.0, 0.0, 0.0])
    q_G = truth.get("q_O_G_est", [1.0, 0.0, 0.0, 0.0])
    tol_r = float(settings.get("reach_position_tolerance_m", 1e-3))
    tol_q = float(settings.get("reach_attitude_tolerance_deg", 0.1))
    # phase and grip are judged away from the switch times (one step either way
    # is the slot's timing freedom: outputs valid at the end of the step)
    bad_phase, bad_grip = [], []
    at_grasp = None
    t = h.t
    while t < t_b + 1.0 - 1e-9:
        h.step()
        t = h.t
        phase, grip = int(h.get("phase")[0]), bool(h.get("grip")[0])
        expected = 0 if t < t_grasp else (1 if t < t_b else 2)
        near = min(abs(t - t_grasp), abs(t - t_b)) <= 1.5 * dt
        if not near and phase != expected:
            bad_phase.append((round(t, 6), phase, expected))
        if abs(t - t_grasp) > 1.5 * dt and grip != (t >= t_grasp):
            bad_grip.append((round(t, 6), grip))
        if at_grasp is None and t >= t_grasp - 1e-9:
            at_grasp = (list(h.get("r_E_O_ref")), list(h.get("q_O_E_ref")))
    if at_grasp is None:
        return [(False, "the run did not reach t_grasp")]
    e_r = math.sqrt(sum((a - b) ** 2 for a, b in zip(at_grasp[0], r_G)))
    e_q = _qangle_deg(at_grasp[1], q_G)
    return [
        (e_r <= tol_r, f"end-effector reference {e_r * 1e3:.3g} mm from the grasping point at "
                       f"t_grasp = {t_grasp:g} s (tolerance {tol_r * 1e3:g} mm)"),
        (e_q <= tol_q, f"end-effector reference attitude {e_q:.3g} deg from G's at t_grasp "
                       f"(tolerance {tol_q:g} deg)"),
        (not bad_phase, "phases 0 -> 1 -> 2 at t_grasp and t_grasp + capture_duration" if not bad_phase
         else f"phase wrong at (t, phase, expected) {bad_phase[:3]}"),
        (not bad_grip, "gripper closes at t_grasp" if not bad_grip
         else f"gripper wrong at (t, grip) {bad_grip[:3]}"),
    ]
