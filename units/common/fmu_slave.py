"""`UnitSlave`: the one FMI 2.0 co-simulation slave base of every Python unit.

A unit writes its model in plain Python and a thin slave::

    class ThrustersSlave(UnitSlave):
        slot = "thrusters"                  # ports come from units/thrusters/contract.toml
        parameters = [Param("thrust_N", 1.0, unit="N", description="...")]
        extra_outputs = [Port("duty", size=24, unit="1", description="...")]
        omit_ports = ("thruster_on",)       # optional (required = false) contract ports it lacks

        def setup(self, p): ...             # p.thrust_N, ...: when leaving initialisation mode
        def initial(self, t, u): ...        # -> {output: value} at the start time
        def step(self, t, dt, u): ...       # -> {output: value} at t + dt

The base class registers every port and parameter as FMI scalar variables with
structured names (``F_C[1]``..), keeps their values in numpy arrays, computes
the time-zero outputs when initialisation ends (pythonfmu alone only computes
in ``do_step``; during initialisation mode a get after a set recomputes them),
and turns a Python exception into a logged Error-status
message instead of a Fatal crash. Its modelDescription comes from the project's
one writer (as the C FMUs'), which `fmpy validate` accepts: units with SI base
units, a complete ModelStructure.

Inputs: ``u`` maps port name -> float/int/bool (scalars) or a read-only numpy
view (vectors, live: copy it to keep it). Values set before ``doStep(t, dt)``
are the inputs at t; outputs returned by ``step`` are valid at t + dt.
Parameters: ``p`` (also ``self.p``) holds float/int/bool or numpy array copies.

Status mapping (pythonfmu 0.7 limits): a Python exception escaping a callback
always becomes fmi2Fatal, and ``do_step`` can only answer OK or Discard. So a
failure inside ``setup``/``initial``/``step`` -- or a bad parameter value
(non-finite, outside a Param's min/max), or an output returned with the wrong
shape, a non-finite value or an unknown name -- is logged with status Error (the
message names instance, unit and variable), the instance enters an error
state, and every later ``fmi2DoStep`` returns fmi2Discard with the same
message until ``fmi2Reset``. The master treats an Error-status log message or a
Discard from a Python unit as a failed step.
"""
from __future__ import annotations

import copy
import functools
import hashlib
import math
import pickle
import traceback
import types
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, TypeVar

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu._version import __version__ as PYTHONFMU_VERSION
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability
from pythonfmu.fmi2slave import FMI2_MODEL_OPTIONS
from pythonfmu.variables import Boolean, Integer, Real, ScalarVariable, String

from proxops.contract.cfmu import model_description as md

from .contract import ContractError, Port, base_units, find_contract

__all__ = ["UnitSlave", "Param", "Port", "UnitError"]

_DTYPES = {"Real": np.float64, "Integer": np.int64, "Boolean": np.bool_}
_VARIABLE_CLASSES = {"Real": Real, "Integer": Integer, "Boolean": Boolean}
_PY_SCALAR = {"Real": float, "Integer": int, "Boolean": bool, "String": str}
_LAYOUT_ORDER = {"output": 0, "input": 1}   # then parameters: see _register_ports
# at most this many different value-reference lists get a kept access plan per
# type and direction (a master uses a handful, the same ones at every step)
_MAX_PLANS = 256
# up to this many Real outputs their finiteness is checked by a Python sum (see
# _check_finite), from there on by numpy (which is then quicker)
_SUM_CHECK_MAX_VALUES = 64

_Model = TypeVar("_Model")


class UnitError(RuntimeError):
    """A unit failed in a way its own message explains (no traceback needed)."""


@dataclass(frozen=True)
class Param:
    """A unit parameter; a list default makes a vector (structured names ``name[i]``).

    ``type`` is inferred from the default (bool -> Boolean, int -> Integer,
    str -> String, float/list -> Real) unless given. ``min``/``max`` bound every
    element. A String parameter is a scalar (e.g. a folder the master names).
    """
    name: str
    default: Any
    unit: str | None = None
    type: str | None = None
    description: str = ""
    min: float | None = None
    max: float | None = None

    def to_port(self) -> Port:
        default = self.default
        values = list(default) if isinstance(default, (list, tuple, np.ndarray)) else [default]
        if not values:
            raise ContractError(f"parameter {self.name!r}: empty default")
        type_ = self.type or _infer_type(values)
        # numpy scalars (np.float64, np.int64, np.bool_) are accepted as defaults;
        # anything else is left for Port's validation to reject with a message
        convert = _PY_SCALAR.get(type_)
        if convert is not None:
            values = [convert(v) if _same_kind(v, type_) else v for v in values]
        unit = self.unit if type_ == "Real" else None
        if type_ == "Real" and unit is None:
            unit = "1"
        return Port(name=self.name, causality="parameter", type=type_, size=len(values),
                    unit=unit, start=tuple(values), description=self.description)


def _same_kind(value, type_: str) -> bool:
    """Whether a default value may be converted to the parameter's type (no bool -> number)."""
    if type_ == "Boolean":
        return isinstance(value, (bool, np.bool_))
    if type_ == "String":
        return isinstance(value, str)
    if isinstance(value, (bool, np.bool_)):
        return False
    if type_ == "Integer":
        return isinstance(value, (int, np.integer))
    return isinstance(value, (int, float, np.integer, np.floating))


def _infer_type(values) -> str:
    if all(isinstance(v, str) for v in values):
        return "String"
    if all(isinstance(v, (bool, np.bool_)) for v in values):
        return "Boolean"
    if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in values) \
            and len(values) == 1:
        return "Integer"
    return "Real"


@dataclass(frozen=True)
class _Spec:
    """Everything about a UnitSlave class that does not change per instance."""
    ports: tuple[Port, ...]
    params: dict[str, Param]
    default_step_s: float | None
    summary: str


def _class_spec(cls) -> _Spec:
    """Build (once per class) the port list: contract ports, extra ports, parameters."""
    cached = cls.__dict__.get("_proxops_spec")
    if cached is not None:
        return cached
    where = f"{cls.__module__}.{cls.__qualname__}"
    ports: list[Port] = []
    default_step = None
    summary = ""
    if cls.slot:
        contract = find_contract(cls.slot)
        omitted = set(cls.omit_ports)
        for name in sorted(omitted - {p.name for p in contract.ports}):
            raise ContractError(f"{where}: omit_ports names {name!r}, which slot "
                                f"{cls.slot!r} does not have")
        for port in contract.ports:
            if port.name in omitted and port.required:
                raise ContractError(f"{where}: cannot omit port {port.name!r}: the "
                                    f"{cls.slot!r} contract ({contract.path}) requires it")
        ports.extend(p for p in contract.ports if p.name not in omitted)
        default_step = contract.default_step_s
        summary = contract.summary
    for causality, extras in (("input", cls.extra_inputs), ("output", cls.extra_outputs)):
        for p in extras:
            if not isinstance(p, Port):
                raise ContractError(f"{where}: extra_{causality}s must hold Port(...), got {p!r}")
            if p.causality != causality:
                raise ContractError(f"{where}: extra_{causality}s port {p.name!r} has causality "
                                    f"{p.causality!r}")
            ports.append(p)
    params: dict[str, Param] = {}
    for param in cls.parameters:
        if not isinstance(param, Param):
            raise ContractError(f"{where}: parameters must be Param(...), got {param!r}")
        if param.name in params:
            raise ContractError(f"{where}: Param {param.name!r} is declared twice (used twice)")
        try:
            port = param.to_port()
        except ContractError as exc:
            raise ContractError(f"{where}: {exc}") from None
        existing = next((i for i, q in enumerate(ports) if q.name == port.name), None)
        if existing is not None:
            _check_override(ports[existing], port, where)
            ports[existing] = port
        else:
            ports.append(port)
        params[param.name] = param
    for p in ports:
        if p.type == "String" and (p.causality != "parameter" or p.size != 1):
            # a master connects no Strings; a String is a scalar setting such as a folder
            raise ContractError(f"{where}: String port {p.name!r} must be a scalar parameter")
    names = [p.name for p in ports]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ContractError(f"{where}: port/parameter name(s) used twice: {', '.join(dupes)}")
    for p in ports:
        if p.unit:
            try:
                base_units(p.unit)   # fail at build time on an unknown unit symbol
            except ContractError as exc:
                raise ContractError(f"{where}: port {p.name!r}: {exc}") from None
    spec = _Spec(tuple(ports), params, default_step, summary)
    setattr(cls, "_proxops_spec", spec)
    return spec


def _check_override(contract_port: Port, port: Port, where: str):
    """A unit may give a contract parameter its own default, nothing else."""
    if contract_port.causality != "parameter":
        raise ContractError(f"{where}: Param {port.name!r} clashes with the contract's "
                            f"{contract_port.causality} port of that name")
    for attr in ("type", "size", "unit"):
        if getattr(contract_port, attr) != getattr(port, attr):
            raise ContractError(f"{where}: Param {port.name!r} has {attr} {getattr(port, attr)!r}, "
                                f"the contract says {getattr(contract_port, attr)!r}")


def _variability(port: Port) -> Fmi2Variability:
    if port.causality == "parameter":
        return Fmi2Variability.fixed
    return Fmi2Variability.continuous if port.type == "Real" else Fmi2Variability.discrete


class UnitSlave(Fmi2Slave):
    """Base of every proxops Python unit (see the module docstring)."""

    slot: ClassVar[str | None] = None
    parameters: ClassVar[list[Param]] = []
    extra_inputs: ClassVar[list[Port]] = []
    extra_outputs: ClassVar[list[Port]] = []
    #: contract ports with ``required = false`` this unit does not have
    omit_ports: ClassVar[tuple[str, ...]] = ()
    #: set by the generated build script: the unit's name (modelName in the XML)
    unit_name: ClassVar[str | None] = None
    #: set by the generated build script: interface_digest() at build time
    built_interface: ClassVar[str | None] = None
    #: the unit's internal state is deep-copyable (FMU state get/set, serialisation)
    can_get_set_state: ClassVar[bool] = True
    #: attributes that are constant after setup() (models, detectors, lookup
    #: tables): shared by reference, not copied, by FMU state snapshots
    state_shared: ClassVar[tuple[str, ...]] = ()
    author = "proxops"
    license = "BSD-3-Clause"

    # ------------------------------------------------------------- unit API
    def setup(self, p: types.SimpleNamespace) -> None:
        """Build the model from parameter values (after initialisation / reset)."""

    def initial(self, t: float, u: dict) -> dict:
        """Outputs at the start time, from the inputs set during initialisation."""
        return {}

    def step(self, t: float, dt: float, u: dict) -> dict:
        """Advance from t to t + dt; return outputs (by port name) valid at t + dt."""
        raise NotImplementedError(f"{type(self).__name__} does not implement step()")

    def warn(self, msg: str):
        self.log(f"{self._who()}: {msg}", Fmi2Status.warning)

    def info(self, msg: str):
        self.log(f"{self._who()}: {msg}", Fmi2Status.ok)

    def model_from_parameters(self, make: Callable[[types.SimpleNamespace], _Model],
                              p: types.SimpleNamespace,
                              placeholders_left: Callable[[types.SimpleNamespace], str | None] | None = None
                              ) -> _Model:
        """``make(p)`` for :meth:`setup`: a ValueError it raises (its message names
        the offending parameter) stops set-up with that one line, no traceback;
        then ``placeholders_left(p)``, if given, is the line naming parameters
        still at a placeholder start value, logged as a warning."""
        try:
            model = make(p)
        except ValueError as exc:
            raise UnitError(str(exc)) from None
        unset = placeholders_left(p) if placeholders_left is not None else None
        if unset:
            self.warn(unset)
        return model

    # ------------------------------------------------------------- machinery
    @classmethod
    def interface_digest(cls) -> str:
        """Hash of the FMI interface (variable names, order, types, causalities, units)."""
        rows = [(p.name, p.causality, p.type, p.size, p.unit or "") for p in _class_spec(cls).ports]
        return hashlib.sha256(repr(rows).encode()).hexdigest()[:16]

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        spec = _class_spec(type(self))
        if self.built_interface and self.built_interface != self.interface_digest():
            # The FMU's modelDescription (fixed at build) and the installed unit
            # code (imported at run time) disagree: value references would point
            # at the wrong variables. Refuse to instantiate.
            raise UnitError(f"{self._who()}: this FMU was built from another version of the "
                            f"unit's interface ({self.built_interface} != "
                            f"{self.interface_digest()}); rebuild it with `proxops build`")
        self._spec = spec
        self._values: dict[str, np.ndarray] = {}
        self._outputs: dict[str, np.ndarray] = {}
        self._inputs: dict[str, Any] = {}
        self._scalar_inputs: list[tuple[str, np.ndarray, type]] = []
        self._strings: dict[str, str] = {}   # String parameters (not in the flat arrays)
        self._start_time = 0.0
        self._error: str | None = None
        self._in_init = False
        self._init_dirty = False
        self._initialised = False
        self._register_ports(spec.ports)
        self.p = types.SimpleNamespace()
        if spec.default_step_s:
            self.default_experiment = DefaultExperiment(step_size=spec.default_step_s)
        if spec.summary:
            self.description = spec.summary

    def _register_ports(self, ports):
        # The values of all variables of one type live in one flat array, each
        # port's array being a view into it: a get/set is then one numpy slice or
        # gather/scatter (see _plan) instead of a Python call per scalar, and
        # one finiteness check covers every Real output. Outputs come first,
        # then inputs, so the Real outputs are one contiguous block and the Real
        # inputs the next (one check covers them too: _current_inputs).
        self._register_strings([p for p in ports if p.type == "String"])
        ports = [p for p in ports if p.type != "String"]
        layout = sorted(ports, key=lambda port: _LAYOUT_ORDER.get(port.causality, 2))
        sizes = {kind: sum(p.size for p in ports if p.type == kind) for kind in _DTYPES}
        self._flat = {kind: np.zeros(n, dtype=_DTYPES[kind]) for kind, n in sizes.items()}
        offset = dict.fromkeys(_DTYPES, 0)
        slices = {}
        for port in layout:
            start = offset[port.type]
            offset[port.type] = start + port.size
            slices[port.name] = slice(start, start + port.size)
        n_out, n_in = (sum(p.size for p in ports if p.type == "Real" and p.causality == c)
                       for c in ("output", "input"))
        self._real_outputs = self._flat["Real"][:n_out]
        self._real_inputs = self._flat["Real"][n_out:n_out + n_in]
        self._zero_inputs = np.zeros(n_in)
        self._integer_outputs = frozenset(p.name for p in ports
                                          if p.type == "Integer" and p.causality == "output")
        positions: dict[str, list[tuple[int, int, bool]]] = {kind: [] for kind in _DTYPES}
        for port in ports:
            arr = self._flat[port.type][slices[port.name]]
            arr[...] = port.start_values
            self._values[port.name] = arr
            cls = _VARIABLE_CLASSES[port.type]
            causality = Fmi2Causality[port.causality]
            initial = {"parameter": Fmi2Initial.exact, "output": Fmi2Initial.calculated}.get(
                port.causality)
            for i, scalar in enumerate(port.scalar_names):
                setter = None if port.causality == "output" else functools.partial(arr.__setitem__, i)
                var = cls(scalar, causality=causality, variability=_variability(port),
                          initial=initial, description=port.description or None,
                          getter=functools.partial(arr.__getitem__, i), setter=setter)
                self.register_variable(var, nested=False)
                positions[port.type].append((var.value_reference, slices[port.name].start + i,
                                             port.causality != "output"))
            if port.causality == "output":
                self._outputs[port.name] = arr
            elif port.causality == "input":
                if port.size == 1:
                    self._scalar_inputs.append((port.name, arr, _PY_SCALAR[port.type]))
                else:
                    view = arr.view()
                    view.flags.writeable = False   # units must not modify their inputs
                    self._inputs[port.name] = view
        # value reference -> position in the flat array of its type (-1: another
        # type, or, for setting, an output)
        n_vars = len(self.vars)
        self._get_index, self._set_index = {}, {}
        for kind, rows in positions.items():
            get_index = np.full(n_vars, -1, dtype=np.intp)
            set_index = np.full(n_vars, -1, dtype=np.intp)
            for vr, position, settable in rows:
                get_index[vr] = position
                if settable:
                    set_index[vr] = position
            self._get_index[kind], self._set_index[kind] = get_index, set_index
        # per type: (flat array, position table, plans by value-reference tuple)
        self._get_plans = {kind: (self._flat[kind], self._get_index[kind], {}) for kind in _DTYPES}
        self._set_plans = {kind: (self._flat[kind], self._set_index[kind], {}) for kind in _DTYPES}

    def _register_strings(self, ports):
        # looked up in self._strings at each call, so an FMU state restore (which
        # replaces the dict) keeps the variables pointing at the current values
        for port in ports:
            self._strings[port.name] = port.start_values[0]
            var = String(port.name, causality=Fmi2Causality.parameter,
                         variability=Fmi2Variability.fixed, initial=Fmi2Initial.exact,
                         description=port.description or None,
                         getter=functools.partial(self._strings_get, port.name),
                         setter=functools.partial(self._strings_set, port.name))
            self.register_variable(var, nested=False)

    def _strings_get(self, name: str) -> str:
        return self._strings[name]

    def _strings_set(self, name: str, value) -> None:
        self._strings[name] = str(value)

    @staticmethod
    def _plan(plans: dict, table: np.ndarray, key: tuple, unique: bool):
        """How to reach the values of the value references ``key`` in the flat
        array: a slice when their positions are consecutive (a master's usual
        request: a whole port, or all outputs), else an index array; False if
        one is not in the table (another type, or, for setting, an output) or,
        with ``unique``, appears twice: pythonfmu's per-scalar path then
        handles the call, with its errors and its order. Kept per key, as a
        master repeats the same requests at every step."""
        plan = False
        try:
            usable = bool(key) and min(key) >= 0 and (not unique or len(set(key)) == len(key))
            positions = table[list(key)] if usable else None
        except (IndexError, TypeError, ValueError):
            positions = None
        if positions is not None and positions.min() >= 0:
            start = int(positions[0])
            consecutive = np.array_equal(positions, np.arange(start, start + positions.size))
            plan = slice(start, start + positions.size) if consecutive else positions
        if len(plans) < _MAX_PLANS:
            plans[key] = plan
        return plan

    def _who(self) -> str:
        return f"instance {self.instance_name!r} (unit {self.unit_name or type(self).__name__})"

    def _current_inputs(self) -> dict:
        """The input dict: vectors are live read-only views, scalars refreshed here.

        The missing-data rule (docs/signals.md, Missing data): no port carries NaN
        or Inf as data -- a missing measurement is its ``*_valid`` flag false, an
        absent optional input reads its contract start -- so a non-finite Real
        input is refused here, once for every unit, naming the input. One dot
        product with zeros over the block of all Real inputs first (NaN iff some
        value is NaN or +-Inf; half the cost of isfinite + all): the usual case is
        one numpy call."""
        if self._real_inputs.dot(self._zero_inputs) != 0.0:
            bad = next(p.name for p in self._spec.ports if p.causality == "input"
                       and p.type == "Real" and not np.isfinite(self._values[p.name]).all())
            raise UnitError(f"input {bad!r} is not finite: {self._values[bad].tolist()} "
                            "(missing data is a *_valid flag or an absent optional port, "
                            "never NaN: docs/signals.md, Missing data)")
        for name, arr, to_py in self._scalar_inputs:
            self._inputs[name] = to_py(arr[0])
        return self._inputs

    def _read_parameters(self) -> types.SimpleNamespace:
        values = {}
        for port in self._spec.ports:
            if port.causality != "parameter":
                continue
            if port.type == "String":
                values[port.name] = self._strings[port.name]
                continue
            arr = self._values[port.name]
            if port.type == "Real" and not np.isfinite(arr).all():
                bad = [s for s, v in zip(port.scalar_names, arr) if not math.isfinite(v)]
                raise UnitError(f"parameter {', '.join(bad)} = {arr[~np.isfinite(arr)][0]} "
                                f"is not finite")
            param = self._spec.params.get(port.name)
            if param is not None:
                _check_bounds(param, port, arr)
            values[port.name] = _PY_SCALAR[port.type](arr[0]) if port.size == 1 else arr.copy()
        return types.SimpleNamespace(**values)

    def _write_outputs(self, out, during: str):
        if out is None:
            return
        if not isinstance(out, dict):
            raise UnitError(f"{during}() must return a dict of outputs, got {type(out).__name__}")
        outputs, integers = self._outputs, self._integer_outputs
        for name, value in out.items():
            arr = outputs.get(name)
            if arr is None:
                self._check_finite(_keys_before(out, name), during)
                raise UnitError(f"{during}() returned {name!r}, which is not an output "
                                f"(outputs: {', '.join(outputs)})")
            try:
                arr[...] = value
            except (ValueError, TypeError) as exc:
                self._check_finite(_keys_before(out, name), during)
                raise UnitError(f"{during}() returned output {name!r} of shape "
                                f"{np.shape(value)}, expected ({arr.size},): {exc}") from None
            if name in integers and not np.all(arr == np.asarray(value)):
                self._check_finite(_keys_before(out, name) + [name], during)
                raise UnitError(f"{during}() returned a non-integer value for Integer output "
                                f"{name!r}: {value!r}")
        self._check_finite(out, during)

    def _check_finite(self, names, during: str):
        """The first of the written Real outputs that is not finite raises.
        One check over the block of all Real outputs comes first, so the usual
        all-finite case costs no loop over the outputs. On a small block it is
        the Python sum of its values (~1 us for 30, np.isfinite(...).all() is
        ~3 us): a NaN stays NaN, an infinity stays infinite or makes a NaN, and
        Python floats raise no warning on the way; a sum that overflows from
        finite values only sends the check on to the per-output test below."""
        block = self._real_outputs
        if block.size <= _SUM_CHECK_MAX_VALUES:
            if math.isfinite(sum(block.tolist())):
                return
        elif np.isfinite(block).all():
            return
        for name in names:
            arr = self._outputs[name]
            if arr.dtype == np.float64 and not np.isfinite(arr).all():
                raise UnitError(f"{during}() returned a non-finite value for output "
                                f"{name!r}: {arr.tolist()}")

    def _fail(self, during: str, exc: BaseException):
        if isinstance(exc, (UnitError, ContractError)):
            detail = str(exc)
        else:
            frames = traceback.extract_tb(exc.__traceback__)
            where = f" at {frames[-1].filename}:{frames[-1].lineno}" if frames else ""
            detail = f"{type(exc).__name__}: {exc}{where}"
        self._error = f"{self._who()}: {during} failed: {detail}"
        self.log(self._error, Fmi2Status.error)

    # ------------------------------------------------------------- FMI callbacks
    def setup_experiment(self, start_time: float = 0.0, stop_time=None, tolerance=None):
        self._start_time = float(start_time)

    def enter_initialization_mode(self):
        self._in_init = True
        self._init_dirty = True

    def exit_initialization_mode(self):
        if self._init_dirty or not self._in_init:
            self._initialise()
        self._in_init = False
        self._initialised = True

    def _initialise(self):
        """setup() + initial(): the outputs at the start time from current values."""
        self._error = None
        self._init_dirty = False
        try:
            self.p = self._read_parameters()
            self.setup(self.p)
            self._write_outputs(self.initial(self._start_time, self._current_inputs()), "initial")
        except Exception as exc:  # noqa: BLE001 -- reported through the FMI logger
            self._fail("initialisation", exc)

    # In initialisation mode the outputs follow the inputs and parameters (they
    # are InitialUnknowns depending on them): a get after a set recomputes them,
    # so a master can iterate the initial exchange. Outside it, get/set only
    # touch the value arrays.
    def _set(self, kind, setter, vrs, values):
        if self._in_init:
            self._init_dirty = True
        flat, table, plans = self._set_plans[kind]
        key = tuple(vrs)
        plan = plans.get(key)
        if plan is None:
            plan = self._plan(plans, table, key, unique=True)
        if plan is False or len(values) != len(key):
            setter(self, vrs, values)
        else:
            flat[plan] = values

    def _get(self, kind, getter, vrs):
        if self._init_dirty and self._in_init:
            self._initialise()
        flat, table, plans = self._get_plans[kind]
        key = tuple(vrs)
        plan = plans.get(key)
        if plan is None:
            plan = self._plan(plans, table, key, unique=False)
        return getter(self, vrs) if plan is False else flat[plan].tolist()

    def set_real(self, vrs, values):
        self._set("Real", Fmi2Slave.set_real, vrs, values)

    def set_integer(self, vrs, values):
        self._set("Integer", Fmi2Slave.set_integer, vrs, values)

    def set_boolean(self, vrs, values):
        self._set("Boolean", Fmi2Slave.set_boolean, vrs, values)

    def set_string(self, vrs, values):
        if self._in_init:
            self._init_dirty = True
        Fmi2Slave.set_string(self, vrs, values)

    def get_real(self, vrs):
        return self._get("Real", Fmi2Slave.get_real, vrs)

    def get_integer(self, vrs):
        return self._get("Integer", Fmi2Slave.get_integer, vrs)

    def get_boolean(self, vrs):
        return self._get("Boolean", Fmi2Slave.get_boolean, vrs)

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._in_init or not self._initialised:
            self.log(f"{self._who()}: fmi2DoStep called "
                     f"{'in initialisation mode' if self._in_init else 'before initialisation'}; "
                     f"call fmi2EnterInitializationMode/fmi2ExitInitializationMode first",
                     Fmi2Status.error)
            return False
        if self._error is not None:
            self.log(f"{self._error} (the instance needs fmi2Reset)", Fmi2Status.error)
            return False
        try:
            if not step_size > 0.0:
                raise UnitError(f"communication step size must be > 0 s, got {step_size}")
            out = self.step(current_time, step_size, self._current_inputs())
            self._write_outputs(out, "step")
            return True
        except Exception as exc:  # noqa: BLE001 -- reported through the FMI logger
            self._fail(f"step at t={current_time:.9g} s (dt={step_size:.9g} s)", exc)
            return False

    # ------------------------------------------------------------- FMU state
    # Everything except the FMI plumbing (variables with their closures, the log
    # queue) and the attributes a unit lists in ``state_shared`` is the unit's
    # state; value arrays are copied in place because the variable
    # getters/setters hold references to them.
    _NOT_STATE = frozenset({"vars", "log_queue", "_spec", "_values", "_outputs", "_inputs",
                            "_scalar_inputs", "logger", "_flat", "_real_outputs", "_real_inputs", "_zero_inputs",
                            "_get_index", "_set_index", "_get_plans", "_set_plans",
                            "_integer_outputs"})

    def _state_items(self):
        skip = self._NOT_STATE | set(self.state_shared)
        return {k: v for k, v in self.__dict__.items() if k not in skip}

    def _get_fmu_state(self):
        try:
            state = copy.deepcopy(self._state_items())
        except Exception as exc:
            bad = [k for k, v in self._state_items().items() if not _copyable(v)]
            self.log(f"{self._who()}: cannot snapshot the FMU state: attribute(s) "
                     f"{', '.join(bad) or '?'} cannot be copied ({type(exc).__name__}: {exc}); "
                     f"list constant ones in state_shared or set can_get_set_state = False",
                     Fmi2Status.error)
            raise
        state["_values"] = {k: v.copy() for k, v in self._values.items()}
        return state

    def _set_fmu_state(self, state):
        state = copy.deepcopy(state)
        for name, values in state.pop("_values").items():
            self._values[name][...] = values
        self.__dict__.update(state)

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        # Pickle output depends on how objects inside the state share references
        # (numpy dtypes, memo order), so a freshly snapshotted state and its
        # deserialised copy would serialise to different bytes. One round trip
        # brings any state to the "as unpickled" form, which pickles to the same
        # bytes again: serialise(deserialise(b)) == b, as masters expect.
        once = pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)
        return pickle.dumps(pickle.loads(once), protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        return pickle.loads(data)

    # ------------------------------------------------------------- modelDescription
    def to_xml(self, model_options: dict | None = None) -> ET.Element:
        """What pythonfmu's builder asks for: the tree of :meth:`model_description`
        (the build then puts that text itself into the FMU, units/build.py)."""
        return ET.fromstring(self.model_description(model_options).encode())

    def model_description(self, model_options: dict | None = None) -> str:
        """This unit's modelDescription.xml, from the project's one writer
        (proxops.contract.cfmu.model_description): every port and parameter as
        FMI 2.0 scalar variables with SI units; every output in Outputs with no
        direct dependency on inputs (a unit's outputs change only in doStep), and
        in InitialUnknowns depending on the inputs and parameters (they are
        computed from them when initialisation ends)."""
        variables = self._described_variables()
        knowns = tuple(v.name for v in variables if v.causality in ("input", "parameter"))
        outputs = [v.name for v in variables if v.causality == "output"]
        return md.write(
            2, model_name=self.unit_name or self.modelName, token=str(self.guid),
            description=self._model_attribute("description"),
            generation_tool=f"PythonFMU {PYTHONFMU_VERSION}",
            attributes=_attrs_present(**{k: self._model_attribute(k)
                                         for k in ("author", "license", "version", "copyright")}),
            variables=variables, interfaces={"CoSimulation": self._co_simulation_options(model_options)},
            log_categories=list(self.log_categories.items()),
            default_experiment=self._default_experiment_attributes(),
            annotations={"proxops": [("Unit", self._unit_annotation())]},
            outputs=[md.Unknown(name, dependencies=()) for name in outputs],
            initial_unknowns=[md.Unknown(name, dependencies=knowns, kinds=("dependent",) * len(knowns))
                              for name in outputs])

    def _model_attribute(self, name: str):
        """pythonfmu's rule: a class attribute first (its __init__ sets the instance's to None)."""
        return getattr(type(self), name, getattr(self, name, None))

    def _described_variables(self) -> list:
        """The registered FMI variables as the writer's Variables, starts read
        through the variables' getters (what the instance holds now)."""
        unit_of = {s: p.unit for p in self._spec.ports if p.unit for s in p.scalar_names}
        out = []
        for v in self.vars.values():
            kind = type(v).__name__          # pythonfmu's Real, Integer, Boolean, String
            start = (v.getter(),) if ScalarVariable.requires_start(v) else None
            out.append(md.Variable(
                name=v.name, vr=v.value_reference, type=kind, causality=v.causality.name,
                variability=v.variability.name, initial=v.initial.name if v.initial else None,
                unit=unit_of.get(v.name) if kind == "Real" else None, start=start,
                description=v.description))
        return out

    def _co_simulation_options(self, model_options: dict | None) -> dict[str, str]:
        """pythonfmu's CoSimulation capability flags, with FMU state when the unit offers it."""
        options = dict(model_options or {})
        if self.can_get_set_state:
            options.setdefault("canGetAndSetFMUstate", True)
            options.setdefault("canSerializeFMUstate", True)
        flags = {o.name: str(options.get(o.name, o.value)).lower() for o in FMI2_MODEL_OPTIONS}
        return flags | {"modelIdentifier": self.modelName, "canNotUseMemoryManagementFunctions": "true"}

    def _default_experiment_attributes(self) -> dict[str, str] | None:
        experiment = getattr(self, "default_experiment", None)
        if experiment is None:
            return None
        return _attrs_present(startTime=experiment.start_time, stopTime=experiment.stop_time,
                              stepSize=experiment.step_size, tolerance=experiment.tolerance)

    def _unit_annotation(self) -> dict[str, str]:
        """Which unit and slot this FMU is, for tools (``proxops check`` can take the
        slot from here); FMI 2.0 lets a tool put its own content under Tool."""
        attrs = {"unit": self.unit_name or type(self).__name__,
                 "interface": self.interface_digest()}
        if self.slot:
            attrs["slot"] = self.slot
        return attrs


def _keys_before(d: dict, key) -> list:
    """The keys of d before key (the outputs written before a bad one)."""
    keys = list(d)
    return keys[:keys.index(key)]


def _attrs_present(**values) -> dict[str, str]:
    return {k: str(v) for k, v in values.items() if v is not None}


def _copyable(value) -> bool:
    try:
        copy.deepcopy(value)
        return True
    except Exception:  # noqa: BLE001 -- any failure means "not copyable"
        return False


def _check_bounds(param: Param, port: Port, arr: np.ndarray):
    for scalar, v in zip(port.scalar_names, arr):
        if param.min is not None and v < param.min:
            raise UnitError(f"parameter {scalar} = {v} is below its minimum {param.min}")
        if param.max is not None and v > param.max:
            raise UnitError(f"parameter {scalar} = {v} is above its maximum {param.max}")
