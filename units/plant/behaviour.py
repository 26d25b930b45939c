"""Behavioural conformance check of the plant slot (run by ``proxops check``).

"A free system conserves its momentum": with every input at its contract start
value (no actuator force or torque) and the external fields switched off by
the contract's ``[behaviour.parameters]`` (orbital gravity and its gradient
change momentum), the plant's total linear and angular momentum outputs must
stay where they started.

FMU-level code only (the Harness speaks contract port names), so it judges a
third-party plant as well as ours.
"""
from __future__ import annotations

import math


def momentum_conserved(h, settings: dict) -> list[tuple[bool, str]]:
    """Inputs at their contract start values (zero forces and torques): the momentum ports
    must stay where they started.

    settings: momentum_ports (default: p_tot_O, L_tot_O where present), steps (200),
    parameters {name: value}, truth {input port: values}, tolerance {port: abs value},
    relative_tolerance (1e-9, times the port's starting norm, plus 1e-12).
    """
    ports = settings.get("momentum_ports") or [p for p in ("p_tot_O", "L_tot_O") if h.has(p)]
    if not ports:
        return [(False, "no momentum ports: name them in [behaviour] momentum_ports")]
    inputs = {name: v for name, v in settings.get("truth", {}).items()}
    h.start(parameters=settings.get("parameters"), inputs=inputs)
    start = {p: [float(x) for x in h.get(p)] for p in ports}
    worst = {p: 0.0 for p in ports}
    steps = int(settings.get("steps", 200))
    for _ in range(steps):
        h.step()
        for p in ports:
            now = [float(x) for x in h.get(p)]
            worst[p] = max(worst[p], math.sqrt(sum((a - b) ** 2 for a, b in zip(now, start[p]))))
    results = []
    rel = float(settings.get("relative_tolerance", 1e-9))
    for p in ports:
        norm = math.sqrt(sum(x * x for x in start[p]))
        bound = float(settings.get("tolerance", {}).get(p, rel * norm + 1e-12))
        unit = h.ports.get(p, {}).get("unit") or ""
        ok = worst[p] <= bound
        results.append((ok, f"{p}: largest drift {worst[p]:.3g} {unit} {'<=' if ok else '>'} "
                            f"{bound:.3g} {unit} over {steps} steps of {h.step_size:g} s "
                            f"(|start| {norm:.3g})"))
    return results
