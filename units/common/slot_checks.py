"""Behavioural checks of the actuator and sensor slots, for the conformance checker.

A slot contract names them in its ``[behaviour] checks`` list as
``"proxops.units.common.slot_checks:<function>"``; the checker runs each in
its probe process against a fresh FMU instance. A check receives the harness
``h`` (``start``, ``step``, ``get``, ``set`` in contract port names, ``step_size``)
and the contract's ``[behaviour]`` table, and returns ``[(passed, message)]``.
Pure Python on purpose: it talks to the FMU only through the harness.
"""
from __future__ import annotations


def applicable_parameters(h, table: dict) -> dict:
    """The entries of ``table`` the FMU has, by variable name: a vector given as a
    list goes to the FMU's array or, in FMI 2.0, to its structured names
    ``name[1]``..; a parameter the FMU lacks is left out (a third-party unit
    need not have it)."""
    out = {}
    for name, value in table.items():
        try:
            h._vars(name)
            out[name] = value
            continue
        except KeyError:
            if not isinstance(value, (list, tuple)):
                continue
        elements = {f"{name}[{k + 1}]": v for k, v in enumerate(value)}
        try:
            for element in elements:
                h._vars(element)
        except KeyError:
            continue
        out.update(elements)
    return out


def wheel_momentum_reaction(h, settings: dict) -> list[tuple[bool, str]]:
    """The wheels' momentum changes by minus the torque they put on the bus.

    With a constant command, after ``samples`` steps:
    h_rw_C(t1) - h_rw_C(t0) = -sum(tau_rw_C dt), to a relative 1e-6 (plus
    1e-12 N m s): angular momentum exchanged between wheels and bus is
    conserved, whatever the unit's friction, lag or limits.
    """
    command = settings.get("truth", {}).get("tau_rw_cmd_C", [0.01, -0.02, 0.015])
    h.start(parameters=settings.get("parameters"), inputs={"tau_rw_cmd_C": command})
    h.step(int(settings.get("settle_steps", 10)))
    h0 = [float(x) for x in h.get("h_rw_C")]
    impulse = [0.0, 0.0, 0.0]
    n = int(settings.get("samples", 200))
    for _ in range(n):
        h.step()
        tau = h.get("tau_rw_C")
        impulse = [i + float(t) * h.step_size for i, t in zip(impulse, tau)]
    h1 = [float(x) for x in h.get("h_rw_C")]
    worst_i, worst_err, worst_bound = 0, -1.0, 1.0
    for i in range(3):
        err = abs((h1[i] - h0[i]) + impulse[i])
        bound = 1e-6 * abs(impulse[i]) + 1e-12
        if err / bound > worst_err / worst_bound:
            worst_i, worst_err, worst_bound = i, err, bound
    ok = worst_err <= worst_bound
    return [(ok, f"h_rw_C[{worst_i + 1}]: change {h1[worst_i] - h0[worst_i]:.6g} N.m.s vs "
                 f"-impulse {-impulse[worst_i]:.6g} N.m.s over {n} steps "
                 f"(error {worst_err:.3g} {'<=' if ok else '>'} {worst_bound:.3g})")]
