"""Opening FMUs and talking to one instance through FMPy.

Two layers:

* :class:`FmuFile` -- the archive: modelDescription, variables, units, the
  extracted folder. Opened once per file and shared by the instances of it.
* :class:`Instance` -- one running FMU instance: the FMI state machine
  (instantiate → initialisation → stepping → terminate → free) and batched,
  pre-allocated value exchange (:class:`ValueBlock`), so that one step costs one
  set call and one get call per variable type.

Co-simulation FMUs are stepped by ``doStep``; model-exchange FMUs are wrapped by
:mod:`proxops.master.me` which integrates them and exposes the same interface.
"""
from __future__ import annotations

import ctypes
import zipfile
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from . import unitdefs
from .errors import FmuCallError, FmuLoadError, FmuTerminated, ScenarioError

# Variable types grouped by how values travel: Real-like (float64 buffers),
# Integer-like, Boolean. Strings are parameters only.
REAL_TYPES = {"Real", "Float64", "Float32"}
INT_TYPES = {"Integer", "Enumeration", "Int8", "UInt8", "Int16", "UInt16", "Int32",
             "UInt32", "Int64", "UInt64"}
BOOL_TYPES = {"Boolean"}


def kind_of(type_name: str) -> str:
    if type_name in REAL_TYPES:
        return "real"
    if type_name in INT_TYPES:
        return "int"
    if type_name in BOOL_TYPES:
        return "bool"
    return "other"


@dataclass
class Element:
    """One scalar element a scenario can address: a scalar variable, or one
    element of an FMI 3.0 array variable."""

    name: str  # as the user writes it: "r_C[2]"
    variable: object  # FMPy ModelVariable
    index: int  # element index within the variable (0 for scalars)

    @property
    def kind(self) -> str:
        return kind_of(self.variable.type)

    @property
    def unit(self):
        v = self.variable
        if v.unit:
            return v.unit
        return v.declaredType.unit if v.declaredType is not None else None


def _number(text):
    if text is None:
        return None
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


class FmuFile:
    """An FMU archive, checked and extracted once."""

    def __init__(self, path, safety_check=None, structural=None):
        self.path = Path(path)
        # FMI 3.0 structural parameters the scenario sets ({name: value}): they size
        # arrays, so an instance that changes one gets its own FmuFile
        self.structural = dict(structural or {})
        if not self.path.is_file():
            raise FmuLoadError("FMU file not found", file=self.path)
        if not zipfile.is_zipfile(self.path):
            raise FmuLoadError("not an FMU: the file is not a zip archive", file=self.path)
        if safety_check is not None:
            safety_check(self.path)  # refuses hostile archives before anything is extracted
        try:
            self.md = read_model_description(str(self.path), validate=False)
        except Exception as exc:  # FMPy raises plain Exceptions / lxml errors here
            raise FmuLoadError(f"invalid modelDescription.xml: {exc}", file=self.path) from exc
        self.fmi_version = self.md.fmiVersion
        if self.fmi_version not in ("2.0",) and not str(self.fmi_version).startswith("3."):
            raise FmuLoadError(f"FMI version {self.fmi_version} is not supported (2.0, 3.0)",
                               file=self.path)
        if self.md.coSimulation is not None:
            self.interface = "cs"
            self.model_identifier = self.md.coSimulation.modelIdentifier
        elif self.md.modelExchange is not None:
            self.interface = "me"
            self.model_identifier = self.md.modelExchange.modelIdentifier
        elif getattr(self.md, "scheduledExecution", None) is not None:
            raise FmuLoadError("the FMU offers only Scheduled Execution (FMI 3.0 clocks), which is "
                               "not supported by this master", file=self.path)
        else:
            raise FmuLoadError("the FMU offers neither co-simulation nor model exchange",
                               file=self.path)
        self.units = unitdefs.from_model_description(self.md)
        self.variables = {v.name: v for v in self.md.modelVariables}
        self._tmp = None
        self._dir = None
        self.n_instances = 0  # in the master's process (canBeInstantiatedOnlyOncePerProcess)

    @property
    def is_fmi3(self) -> bool:
        return str(self.fmi_version).startswith("3.")

    @property
    def unzip_dir(self) -> str:
        """Extracted once, into a private folder removed by close() (or at exit): the
        safe extractor refuses hostile archives instead of rewriting their paths."""
        if self._dir is None:
            from .conformance.safe_archive import open_fmu
            self._tmp = open_fmu(self.path)  # raises UnsafeArchiveError (an FmuLoadError)
            self._dir = str(self._tmp.path)
        return self._dir

    def can_vary_step(self) -> bool:
        if self.interface == "me":
            return True
        return bool(self.md.coSimulation.canHandleVariableCommunicationStepSize)

    def close(self):
        if self._tmp is not None:
            self._tmp.close()
            self._tmp = self._dir = None

    # -- addressing -----------------------------------------------------------
    def elements(self, ref: str) -> list[Element] | None:
        """Scalar elements a reference names, or None when nothing matches.

        ``x`` names a scalar, an FMI 3.0 array (all its elements) or a
        structured-name vector ``x[1]``..``x[n]``; ``x[k]`` names one element.
        """
        var = self.variables.get(ref)
        if var is not None:
            n = self._array_size(var)
            return [Element(ref if n == 1 and not var.dimensions else f"{ref}[{k + 1}]", var, k)
                    for k in range(n)]
        if ref.endswith("]") and "[" in ref:
            base, idx = ref[:-1].rsplit("[", 1)
            if idx.isdigit() and base in self.variables:
                var = self.variables[base]
                k = int(idx) - 1
                if 0 <= k < self._array_size(var):
                    return [Element(ref, var, k)]
        found, k = [], 1
        while f"{ref}[{k}]" in self.variables:
            found.append(Element(f"{ref}[{k}]", self.variables[f"{ref}[{k}]"], 0))
            k += 1
        return found or None

    def _array_size(self, var) -> int:
        if not var.dimensions:
            return 1
        n = 1
        for dim in var.dimensions:
            if dim.start is not None:
                n *= int(dim.start)
            else:
                size_var = next(v for v in self.md.modelVariables
                                if v.valueReference == dim.valueReference)
                n *= int(self.structural.get(size_var.name, size_var.start))
        return n

    def xml_attributes(self, name: str) -> dict:
        """A variable's attributes as written in modelDescription.xml (FMPy keeps
        min/max only for Real variables)."""
        if not hasattr(self, "_xml_attrs"):
            from .conformance.xmlsafe import parse_xml
            with zipfile.ZipFile(self.path) as zf:
                root = parse_xml(zf.read("modelDescription.xml")).getroot()
            mv = root.find("ModelVariables")
            self._xml_attrs = {}
            for el in (mv if mv is not None else []):
                if not isinstance(el.tag, str):
                    continue
                attrs = dict(el.attrib)
                if el.tag == "ScalarVariable" and len(el):  # FMI 2.0: <Real min=...> inside
                    attrs = {**dict(el[0].attrib), **attrs}
                self._xml_attrs[attrs.get("name")] = attrs
        return self._xml_attrs.get(name, {})

    def structural_values(self, values: dict, instance=None, file=None) -> dict:
        """The FMI 3.0 structural parameters among a scenario's values, checked
        against their min/max (a size out of range would make every buffer wrong)."""
        found = {}
        for ref, value in values.items():
            var = self.variables.get(ref)
            if var is None or var.causality != "structuralParameter":
                continue
            if var.dimensions or isinstance(value, (list, tuple)):
                raise ScenarioError("array structural parameters are not supported by this master",
                                    file=file, instance=instance, variable=ref)
            try:
                number = int(value) if kind_of(var.type) == "int" else value
            except (TypeError, ValueError):
                raise ScenarioError(f"bad value {value!r} for a structural parameter of type "
                                    f"{var.type}", file=file, instance=instance,
                                    variable=ref) from None
            attrs = self.xml_attributes(ref)
            lo, hi = _number(attrs.get("min")), _number(attrs.get("max"))
            if (lo is not None and number < lo) or (hi is not None and number > hi):
                raise ScenarioError(f"structural parameter {number!r} outside its range "
                                    f"(min {attrs.get('min')}, max {attrs.get('max')})", file=file,
                                    instance=instance, variable=ref)
            found[ref] = number
        return found

    def unrecorded_outputs(self) -> list[str]:
        """Outputs the master cannot carry (String, Binary, Clock): named in a
        warning, because the recorders and connections carry numbers only."""
        return [f"{v.name} ({v.type})" for v in self.md.modelVariables
                if v.causality == "output" and kind_of(v.type) == "other"]

    def outputs(self) -> list[Element]:
        out = []
        for v in self.md.modelVariables:
            if v.causality == "output" and kind_of(v.type) != "other":
                out.extend(self.elements(v.name))
        return out


# ctypes element type per (FMI version, variable type) for the batched buffers.
_C_TYPES_2 = {"real": ctypes.c_double, "int": ctypes.c_int, "bool": ctypes.c_int}
_FMI3_CALL = {
    "Float64": ("Float64", ctypes.c_double), "Float32": ("Float32", ctypes.c_float),
    "Int8": ("Int8", ctypes.c_int8), "UInt8": ("UInt8", ctypes.c_uint8),
    "Int16": ("Int16", ctypes.c_int16), "UInt16": ("UInt16", ctypes.c_uint16),
    "Int32": ("Int32", ctypes.c_int32), "UInt32": ("UInt32", ctypes.c_uint32),
    "Int64": ("Int64", ctypes.c_int64), "UInt64": ("UInt64", ctypes.c_uint64),
    "Enumeration": ("Int64", ctypes.c_int64), "Boolean": ("Boolean", ctypes.c_bool),
}
_FMI2_CALL = {"real": "Real", "int": "Integer", "bool": "Boolean"}

# Under `run --isolate`, a lifecycle.CallNote where each instance marks the call it
# enters, so that the parent can name instance and call if the process dies in it.
CALL_NOTE = None


class BlockLayout:
    """Where each element of a batched get/set sits in the value buffer, and the
    FMI functions and C type of that buffer: shared by :class:`ValueBlock` and the
    parent's side of an isolated instance (master/isolation.py), so both hold
    the same values in the same order."""

    def __init__(self, fmu: FmuFile, elements: list[Element], kind: str):
        # one value reference per variable, in order of first appearance;
        # elements of the same FMI 3.0 array are contiguous in the value buffer
        vrs, seen = [], set()
        for el in elements:
            vr = el.variable.valueReference
            if vr not in seen:
                seen.add(vr)
                vrs.append((vr, el.variable))
        position, cursor = {}, 0
        for vr, var in vrs:
            position[vr] = cursor
            cursor += fmu._array_size(var)
        self.kind = kind
        self.n_values = cursor
        self.index = np.array([position[el.variable.valueReference] + el.index for el in elements],
                              dtype=np.intp)
        self.vrs = [vr for vr, _ in vrs]
        if fmu.is_fmi3:
            types = {_FMI3_CALL[var.type] for _, var in vrs}
            if len(types) != 1:
                raise ValueError("a ValueBlock holds one FMI 3.0 type")
            (name, self.ctype), = types
            self.get_name, self.set_name = f"fmi3Get{name}", f"fmi3Set{name}"
        else:
            self.ctype = _C_TYPES_2[kind]
            self.get_name = f"fmi2Get{_FMI2_CALL[kind]}"
            self.set_name = f"fmi2Set{_FMI2_CALL[kind]}"

    @property
    def dtype(self) -> np.dtype:
        return np.dtype(self.ctype)

    def zeros(self):
        """The all-zero vector whose dot product with the values is NaN iff one of
        them is not finite (the engine's one-call NaN check); None if not Real."""
        if self.kind != "real" or not self.n_values:
            return None
        return np.zeros(self.n_values, dtype=self.dtype)


class ValueBlock:
    """Pre-built value-reference and value arrays for one batched get or set.

    ``values`` is a numpy view on the ctypes buffer the FMU reads or writes, so
    moving data between instances is a numpy operation, not a Python loop.
    """

    def __init__(self, instance: "Instance", elements: list[Element], kind: str):
        self.instance = instance
        self.elements = elements
        self.kind = kind
        fmu = instance.fmu
        layout = BlockLayout(fmu, elements, kind)
        self.n_values, self.index, self.n_vr = layout.n_values, layout.index, len(layout.vrs)
        self._vr = (ctypes.c_uint32 * self.n_vr)(*layout.vrs)
        self._get_name, self._set_name = layout.get_name, layout.set_name
        self._get = raw_function(instance.fmpy, self._get_name)
        self._set = raw_function(instance.fmpy, self._set_name)
        cursor = self.n_values
        self._buf = (layout.ctype * max(1, cursor))()
        self.raw = np.ctypeslib.as_array(self._buf)[:cursor]
        self.zeros = layout.zeros()
        self._fmi3 = fmu.is_fmi3
        # An FMI 3.0 array is set whole: the elements no connection drives must
        # keep the FMU's own values (start values, or what the scenario set), so
        # they are read from the FMU before the first set (see set()).
        self._unfed = np.setdiff1d(np.arange(cursor, dtype=np.intp), self.index)

    def get(self):
        c = self.instance.fmpy.component
        status = (self._get(c, self._vr, self.n_vr, self._buf, self.n_values) if self._fmi3
                  else self._get(c, self._vr, self.n_vr, self._buf))
        if status > 1:
            raise FMICallException(self._get_name, status)

    def set(self):
        c = self.instance.fmpy.component
        if self._unfed.size:
            fed = self.raw[self.index].copy()
            self.get()  # the FMU's current values of the whole arrays
            self.raw[self.index] = fed
            self._unfed = self._unfed[:0]  # from now on raw holds them between sets
        status = (self._set(c, self._vr, self.n_vr, self._buf, self.n_values) if self._fmi3
                  else self._set(c, self._vr, self.n_vr, self._buf))
        if status > 1:
            raise FMICallException(self._set_name, status)


def raw_function(fmpy_obj, name):
    """The bare ctypes function behind one of FMPy's wrappers.

    The hot path calls these directly and checks the status itself: FMPy's
    wrapper adds a Python call and a logging check per FMI call, which is most of
    the master's overhead on small FMUs. Falls back to the wrapper if FMPy's
    internals change (fmpy is pinned in pyproject.toml).
    """
    functions = getattr(fmpy_obj, "_functions", None)
    if isinstance(functions, dict) and name in functions:
        return functions[name]
    return getattr(fmpy_obj, name)


def _raise(function, status):
    raise FMICallException(function=function, status=status)


class Instance:
    """One co-simulation FMU instance driven by the master."""

    def __init__(self, name: str, fmu: FmuFile, step_ticks: int):
        self.name = name
        self.fmu = fmu
        self.step_ticks = step_ticks
        self.log = deque(maxlen=200)  # the FMU's own messages, for error reports
        self.fmpy = None
        self.state = "loaded"  # loaded, instantiated, initializing, stepping, failed, terminated
        self.last_call = None
        self.time_s = 0.0
        self._do_step2 = None
        self.n_logged = 0

    def block(self, elements: list[Element], kind: str) -> "ValueBlock":
        """The batched get/set for these elements (an isolated instance returns its
        own kind, which carries the values across to its process)."""
        return ValueBlock(self, elements, kind)

    # -- FMI calls, each wrapped so that failures name the instance ----------
    def _call(self, what: str, fn, *args, time_s=None):
        self.last_call = what
        if CALL_NOTE is not None:
            CALL_NOTE.mark(self.name, what, time_s)
        try:
            return fn(*args)
        except FMICallException as exc:
            self.state = "failed"
            status = {2: "Discard", 3: "Error", 4: "Fatal"}.get(exc.status, f"status {exc.status}")
            raise FmuCallError(f"the FMU returned {status}{self._log_tail()}", instance=self.name,
                               call=exc.function, time_s=time_s) from None
        except OSError as exc:  # an access violation inside the FMU's code
            self.state = "failed"
            raise FmuCallError(f"the FMU crashed ({exc}){self._log_tail()}", instance=self.name,
                               call=what, time_s=time_s) from None

    def _log_tail(self) -> str:
        errors = [m[1] for m in self.log if m[0] >= 2] or [m[1] for m in self.log]
        unique = list(dict.fromkeys(errors))  # FMUs often repeat the same message per call
        if not unique:
            return ""
        return "; its log says: " + " | ".join(unique[-3:])

    def _on_log(self, status: int, category: str, message: str):
        self.log.append((status, f"[{category}] {message}".strip()))
        self.n_logged += 1

    def instantiate(self):
        fmu = self.fmu
        common = dict(unzipDirectory=fmu.unzip_dir, modelIdentifier=fmu.model_identifier,
                      instanceName=self.name)
        try:
            if fmu.is_fmi3:
                from fmpy.fmi3 import FMU3Slave
                self.fmpy = FMU3Slave(guid=fmu.md.guid, **common)
                self.fmpy.instantiate(logMessage=self._fmi3_logger())
            else:
                from fmpy.fmi2 import FMU2Slave
                self.fmpy = FMU2Slave(guid=fmu.md.guid, **common)
                self.fmpy.instantiate(callbacks=self._fmi2_callbacks(), loggingOn=True)
        except FmuCallError:
            raise
        except Exception as exc:  # missing binary, wrong platform, instantiate returned NULL
            self.state = "failed"
            raise FmuLoadError(f"cannot instantiate: {exc}{self._log_tail()}", file=fmu.path,
                               instance=self.name) from None
        self.state = "instantiated"

    def _fmi2_callbacks(self):
        from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, \
            fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
        from fmpy import calloc, free

        def logger(_env, _name, status, category, message):
            self._on_log(status, (category or b"").decode(errors="replace"),
                         (message or b"").decode(errors="replace"))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._callbacks = cb  # keep the ctypes callbacks alive with the instance
        return cb

    def _fmi3_logger(self):
        def logger(_env, status, category, message):
            self._on_log(status, (category or b"").decode(errors="replace"),
                         (message or b"").decode(errors="replace"))
        return logger

    def setup(self, start_s: float, stop_s: float | None):
        if not self.fmu.is_fmi3:
            self._call("fmi2SetupExperiment", self.fmpy.setupExperiment, None, start_s, stop_s,
                       time_s=start_s)
        self._start_s, self._stop_s = start_s, stop_s
        self.time_s = start_s

    def enter_initialization(self):
        if self.fmu.is_fmi3:
            self._call("fmi3EnterInitializationMode", self.fmpy.enterInitializationMode, None,
                       self._start_s, self._stop_s, time_s=self._start_s)
        else:
            self._call("fmi2EnterInitializationMode", self.fmpy.enterInitializationMode,
                       time_s=self._start_s)
        self.state = "initializing"

    def exit_initialization(self):
        self._call("ExitInitializationMode", self.fmpy.exitInitializationMode, time_s=self._start_s)
        self.state = "stepping"

    def _errors_logged_since(self, since: int) -> list[str]:
        """The Error/Fatal messages the FMU logged after message number ``since``."""
        fresh = max(0, self.n_logged - since)
        new = list(self.log)[-fresh:] if fresh else []
        return [m for status, m in new if status >= 3]

    def raise_on_logged_error(self, call, since, time_s):
        """Some FMUs (pythonfmu units) can only *log* an Error during initialisation and
        answer OK; treat such a message (logged after message number ``since``) as the
        failed call it reports."""
        errors = self._errors_logged_since(since)
        if errors:
            self.state = "failed"
            raise FmuCallError(f"the FMU logged an error: {' | '.join(dict.fromkeys(errors))}",
                               instance=self.name, call=call, time_s=time_s)

    def do_step(self, t_s: float, h_s: float):
        if CALL_NOTE is not None:
            CALL_NOTE.mark(self.name, "doStep", t_s)
        if self.fmu.is_fmi3:
            self._step3(t_s, h_s)
        else:
            if self._do_step2 is None:
                self._do_step2 = raw_function(self.fmpy, "fmi2DoStep")
            since = self.n_logged
            status = self._do_step2(self.fmpy.component, t_s, h_s, 1)
            if status == 2:
                self._discarded2(t_s, since)
            if status > 1:
                self._call("fmi2DoStep", _raise, "fmi2DoStep", status, time_s=t_s)
        self.time_s = t_s + h_s

    def _step3(self, t_s, h_s):
        if not hasattr(self, "_step3_args"):
            self._flags = [ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double()]
            self._step3_args = [ctypes.byref(f) for f in self._flags]
            self._do_step3 = raw_function(self.fmpy, "fmi3DoStep")
        status = self._do_step3(self.fmpy.component, t_s, h_s, True, *self._step3_args)
        if status > 1:
            self._call("fmi3DoStep", _raise, "fmi3DoStep", status, time_s=t_s)
        if self._flags[1].value:  # terminateSimulation: FMI 3.0 §4.2.1, a clean end
            self.time_s = self._flags[3].value if self._flags[2].value else t_s + h_s
            raise FmuTerminated("the FMU asked to terminate the simulation; the run ends here",
                                instance=self.name, call="fmi3DoStep", time_s=self.time_s)

    def _discarded2(self, t_s, since: int):
        """fmi2DoStep returned Discard. If fmi2GetBooleanStatus(fmi2Terminated) says
        the FMU wants the simulation to end (FMI 2.0 §4.2.3), that is a clean end at
        fmi2LastSuccessfulTime; otherwise Discard stays a failure of the step. A step
        that logged an Error (after message number ``since``) failed whatever the
        status says: pythonfmu 0.7 answers fmi2Terminated = true after every Discard,
        so a Python unit's failed step would otherwise end the run as if asked to."""
        if self._errors_logged_since(since):
            return
        try:
            terminated = self.fmpy.getBooleanStatus(3)  # fmi2Terminated
        except Exception:
            return
        if not terminated:
            return
        try:
            self.time_s = float(self.fmpy.getRealStatus(2))  # fmi2LastSuccessfulTime
        except Exception:
            self.time_s = t_s
        raise FmuTerminated("the FMU returned Discard and asked to terminate the simulation; "
                            "the run ends here", instance=self.name, call="fmi2DoStep",
                            time_s=self.time_s)

    def set_start_values(self, values: dict):
        """Apply parameters / start values ``{reference: value}`` before initialisation.

        A reference is anything :meth:`FmuFile.elements` understands; vector
        values go to the elements in order.
        """
        structural = self.fmu.structural_values(values, instance=self.name)
        if structural and self.fmu.is_fmi3:
            # FMI 3.0 §3.2.1: structural parameters are set in configuration mode,
            # entered from Instantiated and left before initialisation
            self._call("fmi3EnterConfigurationMode", self.fmpy.enterConfigurationMode)
            for ref, value in structural.items():
                for el in self.fmu.elements(ref):
                    self._set_one(el, value)
            self._call("fmi3ExitConfigurationMode", self.fmpy.exitConfigurationMode)
        for ref, value in values.items():
            if ref in structural:
                continue
            elements = self.fmu.elements(ref)
            if elements is None:
                raise FmuCallError("no such variable in the FMU", instance=self.name, variable=ref,
                                   hint="check the name against `proxops info FMU`")
            seq = list(value) if isinstance(value, (list, tuple, np.ndarray)) else [value]
            if len(seq) != len(elements):
                raise FmuCallError(f"{len(seq)} value(s) given for {len(elements)} element(s)",
                                   instance=self.name, variable=ref)
            for el, v in zip(elements, seq):
                self._set_one(el, v)

    def _set_one(self, el: Element, value):
        var = el.variable
        if var.causality not in ("parameter", "input", "structuralParameter"):
            raise FmuCallError(f"cannot set a variable of causality '{var.causality}'",
                               instance=self.name, variable=el.name,
                               hint="only parameters and inputs take values")
        vr = [var.valueReference]
        f = self.fmpy
        kind = kind_of(var.type)
        try:
            if var.dimensions:  # FMI 3.0 array: read-modify-write the whole array
                getter = getattr(f, f"get{_FMI3_CALL[var.type][0]}")
                setter = getattr(f, f"set{_FMI3_CALL[var.type][0]}")
                arr = list(getter(vr, nValues=self.fmu._array_size(var)))
                arr[el.index] = value
                self._call("set start value", setter, vr, arr)
            elif kind == "real":
                name = _FMI3_CALL[var.type][0] if self.fmu.is_fmi3 else "Real"
                self._call("set start value", getattr(f, f"set{name}"), vr, [float(value)])
            elif kind == "int":
                name = _FMI3_CALL[var.type][0] if self.fmu.is_fmi3 else "Integer"
                self._call("set start value", getattr(f, f"set{name}"), vr, [int(value)])
            elif kind == "bool":
                self._call("set start value", f.setBoolean, vr, [bool(value)])
            elif var.type == "String":
                self._call("set start value", f.setString, vr, [str(value)])
            else:
                raise FmuCallError(f"cannot set a variable of type {var.type}", instance=self.name,
                                   variable=el.name)
        except (TypeError, ValueError) as exc:
            raise FmuCallError(f"bad value {value!r}: {exc}", instance=self.name,
                               variable=el.name) from None

    def terminate(self):
        if self.state in ("stepping", "initializing"):
            try:
                self.fmpy.terminate()
            except Exception:
                pass  # terminate is best effort on the way out; the run's result stands
            self.state = "terminated"

    def free(self):
        if self.fmpy is not None and self.state not in ("failed", "loaded"):
            # after Error/Fatal further calls may crash the process (docs/master.md, Failures): skip free
            try:
                self.fmpy.freeInstance()
            except Exception:
                pass
        self.fmpy = None


def describe(path) -> list[str]:
    """What ``proxops info`` prints: the interfaces offered, then one row per input,
    output, parameter and structural parameter (structured vectors x[1..n] and
    FMI 3.0 arrays as one row with their size). The archive passes the same
    safe-archive checks as for ``check`` and ``run`` first; an FMU this master
    cannot run (Scheduled Execution only) is still described, with a note."""
    from .conformance.safe_archive import check_archive
    path = Path(path)
    if not path.is_file():
        raise FmuLoadError("FMU file not found", file=path)
    if not zipfile.is_zipfile(path):
        raise FmuLoadError("not an FMU: the file is not a zip archive", file=path)
    check_archive(path)  # raises UnsafeArchiveError (an FmuLoadError), one line
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:
        raise FmuLoadError(f"invalid modelDescription.xml: {exc}", file=path) from None
    offered = [name for name, d in (("CS", md.coSimulation), ("ME", md.modelExchange),
                                    ("SE", getattr(md, "scheduledExecution", None)))
               if d is not None]
    note = ("; Scheduled Execution is not supported by this master" if offered == ["SE"]
            else "; runs as CS unless the scenario says interface = \"me\""
            if {"CS", "ME"} <= set(offered) else "")
    lines = [f"{path}: FMI {md.fmiVersion} {'+'.join(offered) or 'no interface'}, model "
             f"'{md.modelName}', generated by {md.generationTool or '?'}{note}"]
    by_vr = {v.valueReference: v for v in md.modelVariables}

    def size(v):
        parts = []
        for dim in v.dimensions or []:
            if dim.start is not None:
                parts.append(str(dim.start))
            else:
                sv = by_vr.get(dim.valueReference)
                parts.append(f"{sv.name}={sv.start}" if sv is not None else "?")
        return "[" + ",".join(parts) + "]" if parts else ""

    rows = {}
    for v in md.modelVariables:
        if v.causality not in ("input", "output", "parameter", "structuralParameter"):
            continue
        base = v.name
        if v.name.endswith("]") and "[" in v.name and v.name[:-1].rsplit("[", 1)[1].isdigit():
            base = v.name[:-1].rsplit("[", 1)[0]
        unit = v.unit or (v.declaredType.unit if v.declaredType else "") or ""
        key = (v.causality, base)
        if key in rows:
            rows[key][3] += 1
        else:
            rows[key] = [v.causality, v.type, unit, 1, v.description or "", v.start, size(v)]
    for (_, base), (caus, typ, unit, n, desc, start, dims) in rows.items():
        name = f"{base}[{n}]" if n > 1 else base + dims
        default = (f" (start {start})" if caus in ("parameter", "structuralParameter")
                   and start is not None and n == 1 else "")
        caus = "structural" if caus == "structuralParameter" else caus
        lines.append(f"  {caus:<10} {typ:<8} {name:<24} {unit:<8} {desc}{default}".rstrip())
    return lines
