"""Behavioural conformance checks of the control slot (run by ``proxops check``).

"A law at its set point commands nothing": with every estimate at a consistent
rest state and the guidance references on that state (phase A), every actuator
command must be zero. "It closes a stable loop": a rigid bus knocked off a held
reference is brought back.

FMU-level code only (the Harness speaks contract port names), so it judges a
third-party law as well as ours. Parameters named in the contract's
``[behaviour.system]`` (the checks' spacecraft: the nominal model a law is told
about) and ``[behaviour.parameters]`` tables are applied only where the FMU has
them.
"""
from __future__ import annotations

from proxops.units.common.slot_checks import applicable_parameters

COMMANDS = ("F_cmd_C", "tau_cmd_C", "tau_rw_cmd_C", "tau_q_cmd")


def _present(h, values: dict) -> dict:
    """The entries the FMU has: a law may lack the slot's optional inputs."""
    out = {}
    for name, value in values.items():
        try:
            h._vars(name)
        except KeyError:
            continue
        out[name] = value
    return out


def at_rest_commands_nothing(h, settings: dict) -> list[tuple[bool, str]]:
    h.start(parameters=applicable_parameters(h, {**settings.get("system", {}),
                                                 **settings.get("parameters", {})}),
            inputs=_present(h, settings.get("truth", {})))
    tolerance = float(settings.get("tolerance", 1e-9))
    worst = {name: 0.0 for name in COMMANDS}
    for _ in range(int(settings.get("samples", 50))):
        h.step()
        for name in COMMANDS:
            worst[name] = max([worst[name]] + [abs(float(x)) for x in h.get(name)])
    return [(worst[n] <= tolerance, f"{n}: largest |command| {worst[n]:.3g} "
                                    f"{'<=' if worst[n] <= tolerance else '>'} {tolerance:.3g}")
            for n in COMMANDS]


def holds_a_rigid_base(h, settings: dict) -> list[tuple[bool, str]]:
    """"Closes a stable loop on a reference plant model".

    The reference plant is the chaser as one rigid body (mass and inertia from the
    settings; the arm is not integrated: its references are the joints where
    they are, at rest). The guidance references hold the bus at its start pose
    (the settings' ``truth``). After one second there the body is knocked 12 mm
    and 0.5 deg off; the law's base force and torque commands (thruster + wheel
    shares) drive it back, its estimates being the true state. Passing means: both offsets at least halve
    within the horizon, nothing grows, and every command stays bounded. Explicit
    integration is enough: the loop is slow (tens of seconds) against the step.
    """
    import numpy as np

    from proxops.units.common import quaternion as quat

    parameters = applicable_parameters(h, {**settings.get("system", {}), **settings.get("parameters", {}),
                                           **settings.get("hold_parameters", {})})
    truth = dict(settings.get("truth", {}))
    m = float(settings.get("mass_kg", 392.0))
    inertia = np.diag(settings.get("inertia_kgm2", [200.0, 220.0, 160.0]))
    r0 = np.array(truth.get("r_C_O_est", [-2.5, 0.0, 0.0]), dtype=float)
    r, v, q, w = r0.copy(), np.zeros(3), quat.IDENTITY.copy(), np.zeros(3)
    h.start(parameters=parameters, inputs=_present(h, truth))
    dt = h.step_size
    horizon = float(settings.get("horizon_s", 60.0))
    settle = int(round(1.0 / dt))
    worst_cmd, grew = 0.0, False
    e_r0 = e_q0 = None
    n_total = settle + int(horizon / dt)
    tail_r = tail_q = 0.0  # largest offsets over the last quarter: an undamped swing fails
    for k in range(n_total):
        if k == settle:  # the knock
            r = r0 + np.array([0.01, -0.005, 0.005])
            q = quat.from_axis_angle([0.3, 1.0, -0.2], np.radians(0.5))
            v, w = np.zeros(3), np.zeros(3)
            e_r0, e_q0 = np.linalg.norm(r - r0), quat.angle_between(q, quat.IDENTITY)
        h.set("r_C_O_est", list(r))
        h.set("v_C_O_est", list(v))
        h.set("q_O_C_est", list(q))
        h.set("w_CO_C_est", list(w))
        h.step()
        force_C = np.array(h.get("F_cmd_C"), dtype=float)
        torque_C = np.array(h.get("tau_cmd_C"), dtype=float) + np.array(h.get("tau_rw_cmd_C"), dtype=float)
        worst_cmd = max(worst_cmd, float(np.max(np.abs(np.concatenate([force_C, torque_C])))))
        v = v + quat.rotate(q, force_C) / m * dt
        r = r + v * dt
        w = w + np.linalg.solve(inertia, torque_C - np.cross(w, inertia @ w)) * dt
        q = quat.propagate(q, w, dt)
        if e_r0 is not None and (np.linalg.norm(r - r0) > 3 * e_r0 or
                                 quat.angle_between(q, quat.IDENTITY) > 3 * e_q0):
            grew = True
            break
        if k >= n_total - int(horizon / dt / 4):
            tail_r = max(tail_r, float(np.linalg.norm(r - r0)))
            tail_q = max(tail_q, quat.angle_between(q, quat.IDENTITY))
    e_r, e_q = (np.linalg.norm(r - r0), quat.angle_between(q, quat.IDENTITY)) if grew else (tail_r, tail_q)
    limit = float(settings.get("max_command", 100.0))
    return [
        (not grew and e_r <= 0.5 * e_r0,
         f"position offset {e_r0 * 1e3:.1f} mm -> at most {e_r * 1e3:.2f} mm over the last "
         f"{horizon / 4:.0f} s of {horizon:.0f} s" + (" (diverged)" if grew else "")),
        (not grew and e_q <= 0.5 * e_q0,
         f"attitude offset {np.degrees(e_q0):.2f} deg -> at most {np.degrees(e_q):.3f} deg over "
         f"the last {horizon / 4:.0f} s" + (" (diverged)" if grew else "")),
        (worst_cmd <= limit, f"largest base command {worst_cmd:.3g} (bound {limit:g})"),
    ]
