"""A unit's parameters as a composed scenario gives them, for the unit's own tools
(benchmarks, mode surveys).

Units never read scenario files themselves: composing one (``extends``, the
``[system]`` table and its ``${...}`` references) is the master's job. ``proxops
bench NAME --scenario S`` composes S and hands the unit's benchmark a function
that does so (master/bench.py); this module picks one unit's instance from the
result.
"""
from __future__ import annotations


def instance_parameters(composed: dict, instance: str) -> dict:
    """Parameters of ``instance`` in a composed scenario."""
    instances = composed.get("instance", {})
    if instance not in instances:
        name = composed.get("scenario", {}).get("name", "the scenario")
        raise ValueError(f"{name}: no instance {instance!r} (instances: {', '.join(sorted(instances))})")
    return dict(instances[instance].get("parameters", {}))


def unit_parameters(composed: dict, unit: str) -> dict:
    """Parameters of the one instance of ``unit`` in a composed scenario."""
    found = sorted(name for name, spec in composed.get("instance", {}).items() if spec.get("unit") == unit)
    if len(found) != 1:
        name = composed.get("scenario", {}).get("name", "the scenario")
        raise ValueError(f"{name}: expected one instance of unit {unit!r}, found "
                         f"{len(found)} ({', '.join(found) or 'none'})")
    return instance_parameters(composed, found[0])


def composer(compose, scenario: str):
    """The master's ``compose`` (None when the tool was not started by ``proxops bench``)."""
    if compose is None:
        raise SystemExit(f"error: this tool reads a scenario; run it as `proxops bench ... --scenario {scenario}`")
    return compose


def from_scenario(compose, scenario: str, unit: str) -> dict:
    """``unit``'s parameters in ``scenario``, composed by the master's ``compose``."""
    return unit_parameters(composer(compose, scenario)(scenario), unit)
