"""Model-exchange FMUs, integrated by the master so they step like co-simulation FMUs.

Over each communication step the inputs are held (zero-order hold, like every
other connection) and the FMU's continuous states are integrated by one of two
integrators, chosen per instance in the scenario (``integrator = ...``):

* ``"rk4"`` (default) -- classic fixed-step Runge-Kutta with ``substeps`` equal
  sub-steps per communication step. Deterministic to the bit, like the rest of
  the master's fixed-step schedule.
* ``"cvode"`` -- SUNDIALS CVode (BDF, dense Newton) as bundled with FMPy, with a
  relative tolerance ``rtol`` and optionally an absolute tolerance ``atol``
  (default: ``rtol`` times each state's nominal value, as FMPy does).

Events, as FMI 2.0 §3.1 / FMI 3.0 §3.1 describe them:

* state events: after every sub-step the event indicators are compared with
  their previous domain (z > 0 or z <= 0); a change is located by bisection on
  the RK4 step length down to the last representable time (CVode locates roots
  with its own root finder);
* time events: ``nextEventTime`` from the event iteration ends a sub-step exactly
  there;
* step events: ``completedIntegratorStep`` asking for event mode.

At every event the FMU goes to event mode and the event iteration
(``newDiscreteStates`` / ``updateDiscreteStates``) is repeated until it asks for
no further pass; then back to continuous-time mode and the states are read again.
A request to terminate ends the run cleanly (:class:`FmuTerminated`).
"""
from __future__ import annotations

import ctypes

import numpy as np

from .errors import FmuCallError, FmuLoadError, FmuTerminated, ScenarioError
from . import fmu as _fmu
from .fmu import Instance
from .ticks import TICKS_PER_SECOND

ME_SUBSTEPS = 4
INTEGRATORS = ("rk4", "cvode")
MAX_EVENTS_AT_ONE_TIME = 100  # more is chattering: the model never leaves its event
# Events closer together than the master's time base (one tick) are at one time for
# it: a Zeno ball or a relay chatters at steps of one ulp of t, never at equal times.
EVENT_TIME_RESOLUTION_S = 1.0 / TICKS_PER_SECOND


def integrator_options(value, file=None, instance=None) -> dict:
    """The scenario's ``integrator`` key: ``"rk4"``, ``"cvode"`` or a table
    ``{ method = "cvode", rtol = 1e-8, atol = 1e-10 }`` / ``{ method = "rk4",
    substeps = 8 }``. Checked here so a typo is one line before time zero."""
    if value is None:
        value = {}
    if isinstance(value, str):
        value = {"method": value}
    if not isinstance(value, dict):
        raise ScenarioError("integrator must be \"rk4\", \"cvode\" or a table "
                            "{ method = ..., rtol = ..., atol = ..., substeps = ... }",
                            file=file, instance=instance)
    allowed = {"method", "rtol", "atol", "substeps"}
    bad = set(value) - allowed
    if bad:
        raise ScenarioError(f"integrator: unknown key(s) {sorted(bad)} (expected some of "
                            f"{sorted(allowed)})", file=file, instance=instance)
    opts = {"method": value.get("method", "rk4"), "rtol": float(value.get("rtol", 1e-6)),
            "atol": value.get("atol"), "substeps": int(value.get("substeps", ME_SUBSTEPS))}
    if opts["method"] not in INTEGRATORS:
        raise ScenarioError(f"integrator method must be one of {INTEGRATORS}, got "
                            f"{opts['method']!r}", file=file, instance=instance)
    if opts["method"] == "rk4" and ("rtol" in value or "atol" in value):
        raise ScenarioError("integrator: rtol/atol apply to cvode; rk4 takes substeps",
                            file=file, instance=instance)
    if opts["method"] == "cvode" and "substeps" in value:
        raise ScenarioError("integrator: substeps apply to rk4; cvode takes rtol/atol",
                            file=file, instance=instance)
    if opts["substeps"] < 1 or not opts["rtol"] > 0 or (opts["atol"] is not None
                                                         and not float(opts["atol"]) > 0):
        raise ScenarioError("integrator: substeps, rtol and atol must be positive",
                            file=file, instance=instance)
    if opts["atol"] is not None:
        opts["atol"] = float(opts["atol"])
    return opts


class _HeldInputs:
    """FMPy's CVode wrapper re-applies inputs inside its callbacks; the master sets
    inputs once per communication step and holds them, so there is nothing to do."""

    def apply(self, *_args, **_kwargs):
        pass


class MEInstance(Instance):
    def __init__(self, name, fmu, step_ticks, integrator=None):
        super().__init__(name, fmu, step_ticks)
        self.options = integrator_options(integrator, instance=name)
        self.n_events = 0  # state, time and step events handled (for tests and reports)
        self.n_state_events = 0
        self.n_time_events = 0
        self.next_event_s = None
        self.solver = None

    def instantiate(self):
        fmu = self.fmu
        me = fmu.md.modelExchange
        common = dict(guid=fmu.md.guid, unzipDirectory=fmu.unzip_dir,
                      modelIdentifier=me.modelIdentifier, instanceName=self.name)
        try:
            if fmu.is_fmi3:
                from fmpy.fmi3 import FMU3Model
                self.fmpy = FMU3Model(**common)
                self.fmpy.instantiate(logMessage=self._fmi3_logger())
            else:
                from fmpy.fmi2 import FMU2Model
                self.fmpy = FMU2Model(**common)
                self.fmpy.instantiate(callbacks=self._fmi2_callbacks())
        except Exception as exc:
            self.state = "failed"
            raise FmuLoadError(f"cannot instantiate: {exc}{self._log_tail()}", file=fmu.path,
                               instance=self.name) from None
        self.nx = int(fmu.md.numberOfContinuousStates or 0)
        self.nz = int(fmu.md.numberOfEventIndicators or 0)
        self._x = (ctypes.c_double * max(1, self.nx))()
        self._dx = (ctypes.c_double * max(1, self.nx))()
        self._zbuf = (ctypes.c_double * max(1, self.nz))()
        self.x = np.ctypeslib.as_array(self._x)[: self.nx]
        self.dx = np.ctypeslib.as_array(self._dx)[: self.nx]
        self.zv = np.ctypeslib.as_array(self._zbuf)[: self.nz]
        # inputs change at communication points: CVode must restart there
        self.has_inputs = any(v.causality == "input" for v in fmu.md.modelVariables)
        self.state = "instantiated"

    # -- initialisation -------------------------------------------------------
    def exit_initialization(self):
        super().exit_initialization()
        self._event_iteration(self._start_s)
        self._call("EnterContinuousTimeMode", self.fmpy.enterContinuousTimeMode,
                   time_s=self._start_s)
        if self.nx:
            self._call("GetContinuousStates", self.fmpy.getContinuousStates, self._x, self.nx,
                       time_s=self._start_s)
        self._z_prev = self._indicators(self._start_s)
        if self.options["method"] == "cvode":
            self._make_solver()

    def _make_solver(self):
        from fmpy.sundials import CVodeSolver
        from fmpy.sundials.cvode import CVodeSVtolerances

        f, atol = self.fmpy, self.options["atol"]

        class Solver(CVodeSolver):
            def _abs_tolerance(self):
                if atol is not None:
                    self.npabstol[:] = atol
                    CVodeSVtolerances(self.cvode_mem, self.reltol, self.abstol)

            def reset(self, time):
                super().reset(time)
                self._abs_tolerance()

        get_dx = f.getContinuousStateDerivatives if self.fmu.is_fmi3 else f.getDerivatives
        self.solver = Solver(nx=self.nx, nz=self.nz, get_x=f.getContinuousStates,
                             set_x=f.setContinuousStates, get_dx=get_dx,
                             get_z=f.getEventIndicators,
                             get_nominals=f.getNominalsOfContinuousStates, set_time=f.setTime,
                             input=_HeldInputs(), startTime=self._start_s,
                             maxStep=self.step_ticks / 1e9, relativeTolerance=self.options["rtol"],
                             maxNumSteps=100_000)
        self.solver._abs_tolerance()

    # -- events -------------------------------------------------------------
    def _event_iteration(self, t_s):
        f = self.fmpy
        self.next_event_s = None
        for _ in range(MAX_EVENTS_AT_ONE_TIME):
            if self.fmu.is_fmi3:
                need, terminate, _, _, defined, t_next = self._call(
                    "fmi3UpdateDiscreteStates", f.updateDiscreteStates, time_s=t_s)
            else:
                need, terminate, _, _, defined, t_next = self._call(
                    "fmi2NewDiscreteStates", f.newDiscreteStates, time_s=t_s)
            if terminate:
                self._terminated(t_s)
            if defined:
                self.next_event_s = t_next
            if not need:
                return
        raise FmuCallError(f"the event iteration did not settle in {MAX_EVENTS_AT_ONE_TIME} "
                           "passes", instance=self.name, time_s=t_s)

    def _terminated(self, t_s):
        self.time_s = t_s
        raise FmuTerminated("the FMU asked to terminate the simulation; the run ends here",
                            instance=self.name, time_s=t_s)

    def _handle_event(self, t_s):
        """Event mode at t_s: the event iteration, then continuous-time mode again."""
        f = self.fmpy
        self.n_events += 1
        self._call("EnterEventMode", f.enterEventMode, time_s=t_s)
        self._event_iteration(t_s)
        self._call("EnterContinuousTimeMode", f.enterContinuousTimeMode, time_s=t_s)
        if self.nx:
            self._call("GetContinuousStates", f.getContinuousStates, self._x, self.nx, time_s=t_s)
        self._z_prev = self._indicators(t_s)

    def _indicators(self, t_s):
        if not self.nz:
            return self.zv.copy()
        self._call("GetEventIndicators", self.fmpy.getEventIndicators, self._zbuf, self.nz,
                   time_s=t_s)
        return self.zv.copy()

    def _completed_step(self, t_s) -> bool:
        enter_event, terminate = self._call("CompletedIntegratorStep",
                                            self.fmpy.completedIntegratorStep, time_s=t_s)
        if terminate:
            self._terminated(t_s)
        return bool(enter_event)

    # -- stepping -------------------------------------------------------------
    def do_step(self, t_s: float, h_s: float):
        if _fmu.CALL_NOTE is not None:
            _fmu.CALL_NOTE.mark(self.name, "doStep", t_s)
        try:
            if self.solver is not None:
                self._cvode(t_s, h_s)
            else:
                self._rk4(t_s, h_s)
        except (FmuCallError, FmuTerminated):
            raise
        except Exception as exc:  # FMICallException from FMPy's wrappers, CVode failures
            self.state = "failed"
            raise FmuCallError(f"the FMU failed during integration: {exc}{self._log_tail()}",
                               instance=self.name, time_s=t_s) from None
        self.time_s = t_s + h_s

    def _derivatives(self, t_s, x):
        f = self.fmpy
        f.setTime(t_s)
        self.x[:] = x
        f.setContinuousStates(self._x, self.nx)
        if self.fmu.is_fmi3:
            f.getContinuousStateDerivatives(self._dx, self.nx)
        else:
            f.getDerivatives(self._dx, self.nx)
        return self.dx.copy()

    def _rk4_to(self, t, x, dt):
        """One RK4 step of length dt from (t, x); leaves the FMU at t + dt with the
        new states and returns them with the event indicators there."""
        if self.nx and dt > 0:
            k1 = self._derivatives(t, x)
            k2 = self._derivatives(t + dt / 2, x + dt / 2 * k1)
            k3 = self._derivatives(t + dt / 2, x + dt / 2 * k2)
            k4 = self._derivatives(t + dt, x + dt * k3)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        self.fmpy.setTime(t + dt)
        if self.nx:
            self.x[:] = x
            self.fmpy.setContinuousStates(self._x, self.nx)
        return x, self._indicators(t + dt)

    def _rk4(self, t_s, h_s):
        n = self.options["substeps"]
        t_end = t_s + h_s
        grid = [t_s + (k + 1) * h_s / n for k in range(n - 1)] + [t_end]  # land exactly on t_end
        t, x, k = t_s, self.x.copy(), 0
        events_here, t_last_event = 0, None
        while k < n:
            t_next = grid[k]
            te = self.next_event_s
            time_event = te is not None and te <= t_next
            if time_event:
                t_next = max(te, t)
            x1, z1 = self._rk4_to(t, x, t_next - t)
            domain = self._z_prev > 0
            state_event = bool(self.nz) and bool(np.any((z1 > 0) != domain))
            if state_event:
                # bisection on the step length: [a, b] keeps "no change at a, change at b"
                a, b, xb = 0.0, t_next - t, x1
                while True:
                    m = 0.5 * (a + b)
                    if not (a < m < b) or t + m in (t + a, t + b):
                        break
                    xm, zm = self._rk4_to(t, x, m)
                    if np.any((zm > 0) != domain):
                        b, xb = m, xm
                    else:
                        a = m
                t_next, x1 = t + b, xb
                time_event = te is not None and te <= t_next
                self._rk4_to(t, x, b)  # leave the FMU at the located point
                self.n_state_events += 1
            step_event = self._completed_step(t_next)
            if state_event or time_event or step_event:
                events_here, t_last_event = self._event_at(t_next, time_event,
                                                           events_here, t_last_event)
                x = self.x.copy()
            else:
                x, self._z_prev = x1, z1
            t = t_next
            if t == grid[k]:
                k += 1

    def _event_at(self, t_event, time_event, events_here, t_last_event):
        """Count and handle one event at t_event, for either integrator; returns the
        updated (events at this time, time of the last event). Too many events at one
        time is chattering and ends the run."""
        if time_event:
            self.n_time_events += 1
        close = t_last_event is not None and t_event - t_last_event < EVENT_TIME_RESOLUTION_S
        events_here = events_here + 1 if close else 1
        if events_here > MAX_EVENTS_AT_ONE_TIME:
            raise FmuCallError(f"more than {MAX_EVENTS_AT_ONE_TIME} events within "
                               f"{EVENT_TIME_RESOLUTION_S:g} s of each other (chattering)",
                               instance=self.name, time_s=t_event)
        self._handle_event(t_event)
        return events_here, t_event

    def _cvode(self, t_s, h_s):
        solver = self.solver
        t_end = t_s + h_s
        if self.has_inputs:
            solver.reset(t_s)  # the inputs just changed: a discontinuity for the integrator
        t = t_s
        events_here, t_last_event = 0, None
        while t < t_end:
            te = self.next_event_s
            time_event = te is not None and te <= t_end
            t_next = max(te, t) if time_event else t_end
            if t_next > t:
                state_event, _roots, t_ret = solver.step(t, t_next)
            else:
                state_event, t_ret = False, t
            if state_event:
                time_event = te is not None and te <= t_ret
                self.n_state_events += 1
            else:
                t_ret = t_next
            self.fmpy.setTime(t_ret)
            step_event = self._completed_step(t_ret)
            if state_event or time_event or step_event:
                events_here, t_last_event = self._event_at(t_ret, time_event,
                                                           events_here, t_last_event)
                solver.reset(t_ret)
            t = t_ret
        if self.nx:
            self.fmpy.getContinuousStates(self._x, self.nx)
