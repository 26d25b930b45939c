"""Behavioural checks per slot: does the FMU do what the slot promises?

A check is a function ``check(h: Harness, settings: dict) -> list[(passed, message)]``
run in the probe child process against a fresh instance of the FMU. ``h`` talks
in contract port names (the mapping file is already applied); ``settings`` is the
contract's ``[behaviour]`` table (tolerances, truth values, pairs ...).

Which checks run for a slot: the contract's ``[behaviour] checks =
["sensor_unbiased", "pkg.mod:func"]``, else none (an info finding says so). The
checks here are generic (they know port roles, not slots); a slot's own checks
live with its unit and are named by module path in its contract. A check is
FMU-level code: it judges a third-party FMU in the slot as well as the unit's own.
"""
from __future__ import annotations

import importlib
import math
from typing import Callable

from .dynamic import build_spec, events_to_findings, run_child
from .report import Finding, finding
from .rules import INFO

CheckResult = list[tuple[bool, str]]
_NAMED: dict[str, str] = {}                  # short name -> "module:function"


def named_check(name: str):
    """Decorator: make a check available under a short name for contracts."""
    def wrap(func: Callable) -> Callable:
        _NAMED[name] = f"{func.__module__}:{func.__qualname__}"
        return func
    return wrap


def checks_for(contract) -> list[str]:
    """The contract's ``[behaviour] checks``: a slot's checks live with its contract."""
    return [_NAMED.get(n, n) for n in contract.behaviour.get("checks", [])]


def _load(ref: str) -> Callable:
    if ":" not in ref:
        raise ValueError(f"behavioural check {ref!r} is neither a known name "
                         f"({', '.join(sorted(_NAMED))}) nor 'module:function'")
    module, _, attr = ref.partition(":")
    return getattr(importlib.import_module(module), attr)


# ---------------------------------------------------------------- parent side
def _to_contract_units(port, var, model) -> tuple[float, float]:
    """(a, b) with contract value = a * FMU value + b: the checks speak the slot's
    units, as the run does after its unit conversion (a controller in deg and kN
    is judged on the same numbers as one in rad and N)."""
    from .contract import _unit_dimension
    from proxops.contract.si import parse as parse_unit
    if port.type != "Real" or not port.unit or not var.unit or var.unit == port.unit:
        return 1.0, 0.0
    want, have = parse_unit(port.unit), _unit_dimension(model, var.unit)
    if want is None or have is None or want[0] != have[0]:
        return 1.0, 0.0   # SLOT-UNIT already reports a unit that does not convert
    return have[1] / want[1], (have[2] - want[2]) / want[1]


def _port_records(bindings, model=None) -> dict:
    ports = {}
    for name, b in bindings.items():
        ports[name] = {"causality": b.port.causality, "size": b.port.size, "unit": b.port.unit,
                       "start": b.port.start,
                       "vars": [{"name": v.name, "vr": v.vr, "type": v.type, "count": n,
                                 "to_contract": _to_contract_units(b.port, v, model)
                                 if model is not None else (1.0, 0.0)}
                                for v, n in zip(b.variables, b.counts)]}
    return ports


def check_behaviour(model, fmu_dir, contract, bindings, timeout_s: float) -> list[Finding]:
    refs = checks_for(contract)
    if not refs:
        return [finding("SLOT-BEHAVIOUR-NONE", f"the contract of slot '{contract.slot}' names no "
                                               "behavioural check ([behaviour] checks)", severity=INFO)]
    spec = build_spec(model, fmu_dir, contract.default_step_s)
    spec.update(mode="behaviour", checks=refs, settings=contract.behaviour,
                ports=_port_records(bindings, model),
                # optional contract ports this FMU does not have: a check's value for one
                # of them is not set (the run drops their connections the same way)
                absent=[p.name for p in contract.ports if p.name not in bindings])
    events, tail, rc, timed_out = run_child(spec, timeout_s)
    return events_to_findings(events, tail, rc, timed_out, timeout_s)


# ----------------------------------------------------------------- child side
class Harness:
    """A fresh FMU instance addressed by contract port names."""

    def __init__(self, probe, spec: dict):
        self.probe = probe
        self.spec = spec
        self.ports = spec["ports"]
        self.step_size = float(spec["step_size"])
        self.t = float(spec["start_time"])
        self.inst = None

    def has(self, port: str) -> bool:
        return port in self.ports

    def start(self, parameters: dict | None = None, inputs: dict | None = None) -> None:
        """Instantiate and initialise; ``parameters``/``inputs`` by port or FMU variable name."""
        from .fmi_instance import Instance
        self.inst = Instance(self.spec, "behaviour")
        self.inst.instantiate()
        if self.inst.fmi3:
            self.inst.call("enterInitializationMode", startTime=self.t)
        else:
            self.inst.call("setupExperiment", startTime=self.t)
            self.inst.call("enterInitializationMode")
        self.inst.set_start_inputs()
        absent = set(self.spec.get("absent", ()))
        for name, value in {**(parameters or {}), **(inputs or {})}.items():
            if name in absent:
                continue
            self.set(name, value)
        self.inst.call("exitInitializationMode")

    def _vars(self, name: str) -> list[dict]:
        if name in self.ports:
            return self.ports[name]["vars"]
        for var in self.spec["inputs"] + self.spec.get("parameters", []):
            if var["name"] == name:
                return [var]
        raise KeyError(f"'{name}' is neither a contract port nor a known FMU variable")

    @staticmethod
    def _to_fmu(var: dict, values: list) -> list:
        a, b = var.get("to_contract", (1.0, 0.0))
        if (a, b) == (1.0, 0.0):
            return values
        return [(float(x) - b) / a for x in values]

    @staticmethod
    def _from_fmu(var: dict, values: list) -> list:
        a, b = var.get("to_contract", (1.0, 0.0))
        if (a, b) == (1.0, 0.0):
            return values
        return [a * float(x) + b for x in values]

    def set(self, name: str, values) -> None:
        """Set a port in the contract's units (converted to the FMU's)."""
        values = list(values) if isinstance(values, (list, tuple)) else [values]
        variables = self._vars(name)
        if len(variables) == 1:
            self.inst.set(variables[0], self._to_fmu(variables[0], values))
        else:
            for var, value in zip(variables, values):
                self.inst.set(var, self._to_fmu(var, [value]))

    def get(self, port: str) -> list:
        """A port's values in the contract's units."""
        out = []
        for var in self._vars(port):
            out += self._from_fmu(var, self.inst.get(var))
        return out

    def step(self, n: int = 1, dt: float | None = None) -> None:
        dt = dt or self.step_size
        for _ in range(n):
            self.inst.do_step(self.t, dt)
            self.t += dt

    def stop(self) -> None:
        if self.inst is not None:
            self.inst.terminate_and_free()


def run_in_child(probe, spec: dict) -> None:
    for ref in spec["checks"]:
        probe.phase(f"behaviour {ref}")
        harness = Harness(probe, spec)
        try:
            results = _load(ref)(harness, spec.get("settings", {}))
        except Exception as err:       # a failed FMI call or a broken check: report, go on
            log = harness.inst.recent_log() if harness.inst else ""
            probe.finding("SLOT-BEHAVIOUR", f"{ref.split(':')[-1]}: {type(err).__name__}: {err}"
                          + (f"; FMU log: {log}" if log else ""))
            continue
        finally:
            try:
                harness.stop()
            except Exception:
                pass
        short = ref.split(":")[-1]
        for passed, message in results:
            probe.finding("SLOT-BEHAVIOUR", f"{short}: {message}",
                          severity=None if not passed else INFO)


# ------------------------------------------------------------------- checks
def _pairs(h: Harness, settings: dict) -> dict[str, str]:
    """measured output port -> truth input port (settings, else the X_meas <- X naming rule)."""
    if "pairs" in settings:
        return dict(settings["pairs"])
    pairs = {}
    for name, port in h.ports.items():
        if port["causality"] == "output" and "_meas" in name:
            truth = name.replace("_meas", "")
            if truth in h.ports and h.ports[truth]["causality"] == "input":
                pairs[name] = truth
    return pairs


def _align_quaternion(sample: list[float], truth: list[float]) -> list[float]:
    """q and -q are the same attitude: compare the measured one on the truth's side."""
    dot = sum(a * b for a, b in zip(sample, truth))
    return [-x for x in sample] if dot < 0 else sample


@named_check("sensor_unbiased")
def sensor_unbiased(h: Harness, settings: dict) -> CheckResult:
    """Constant truth in -> the mean measurement equals the truth within spec.

    settings: pairs {measured: truth}, truth {port: values}, tolerance {measured: abs value},
    samples (200), settle_steps (10), parameters {name: value}, valid {measured: flag port}.
    Without a tolerance the mean must lie within 5 standard errors of the truth.
    """
    pairs = _pairs(h, settings)
    if not pairs:
        return [(False, "no (measured output, truth input) pairs: name them in the contract's "
                        "[behaviour] pairs table")]
    truth = {name: [float(x) for x in (v if isinstance(v, list) else [v])]
             for name, v in settings.get("truth", {}).items()}    # also constant non-paired inputs
    for measured, source in pairs.items():
        value = truth.get(source, h.ports[source]["start"])
        if value is None:
            return [(False, f"no truth value for {source}: give [behaviour] truth.{source} "
                            "or a start value in the contract")]
        truth[source] = [float(x) for x in value]
    h.start(parameters=settings.get("parameters"), inputs=truth)
    h.step(int(settings.get("settle_steps", 10)))
    n = int(settings.get("samples", 200))
    samples: dict[str, list[list[float]]] = {m: [] for m in pairs}
    valid = settings.get("valid", {})
    for _ in range(n):
        h.step()
        for measured, source in pairs.items():
            if measured in valid and not h.get(valid[measured])[0]:
                continue
            sample = [float(x) for x in h.get(measured)]
            if len(sample) == 4 and measured.startswith("q"):
                sample = _align_quaternion(sample, truth[source])
            samples[measured].append(sample)
    return [_judge(m, samples[m], truth[pairs[m]], settings.get("tolerance", {}).get(m),
                   h.ports[m]["unit"]) for m in pairs]


def _judge(measured: str, samples: list[list[float]], truth: list[float], tolerance, unit) -> tuple[bool, str]:
    if len(samples) < 2:
        return False, f"{measured}: only {len(samples)} valid samples"
    n, unit = len(samples), "" if unit in (None, "1") else unit
    worst, worst_bound = 0.0, 0.0
    for i, t in enumerate(truth):
        column = [s[i] for s in samples]
        mean = sum(column) / n
        std = math.sqrt(sum((x - mean) ** 2 for x in column) / (n - 1))
        bound = (float(tolerance[i] if isinstance(tolerance, list) else tolerance) if tolerance is not None
                 else 5.0 * std / math.sqrt(n) + 1e-9 * max(1.0, abs(t)))
        error = abs(mean - t)
        if error / bound > (worst / worst_bound if worst_bound else -1.0):
            worst, worst_bound, worst_i = error, bound, i
    ok = worst <= worst_bound
    label = f"{measured}[{worst_i + 1}]" if len(truth) > 1 else measured
    how = "tolerance" if tolerance is not None else "5 standard errors"
    return ok, (f"{label}: mean error {worst:.3g} {unit} {'<=' if ok else '>'} {worst_bound:.3g} {unit} "
                f"({how}, {n} samples)")


@named_check("reference_response")
def reference_response(h: Harness, settings: dict) -> CheckResult:
    """Constant inputs from a reference case -> the outputs settle on the expected values.

    For checks such as "a sensor reports the known value of a reference case" or "a
    controller at its set point commands zero". settings: truth {input: values},
    parameters, settle_steps (10), expected {output: values}, tolerance {output: abs}
    (default 1e-9), valid {output: flag port that must be true}.
    """
    expected = settings.get("expected", {})
    if not expected:
        return [(False, "no [behaviour.expected] outputs to compare")]
    h.start(parameters=settings.get("parameters"), inputs=settings.get("truth", {}))
    h.step(int(settings.get("settle_steps", 10)))
    results = []
    for port, want in expected.items():
        want = [float(x) for x in (want if isinstance(want, list) else [want])]
        flag = settings.get("valid", {}).get(port)
        if flag and not h.get(flag)[0]:
            results.append((False, f"{port}: {flag} is false after settling"))
            continue
        got = [float(x) for x in h.get(port)]
        if len(got) == 4 and port.startswith("q"):
            got = _align_quaternion(got, want)
        error = max(abs(a - b) for a, b in zip(got, want))
        bound = float(settings.get("tolerance", {}).get(port, 1e-9))
        unit = "" if h.ports.get(port, {}).get("unit") in (None, "1") else h.ports[port]["unit"]
        ok = error <= bound
        results.append((ok, f"{port}: largest error {error:.3g} {unit} {'<=' if ok else '>'} "
                            f"{bound:.3g} {unit} after {settings.get('settle_steps', 10)} steps"))
    return results

