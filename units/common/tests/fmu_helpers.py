"""Test helpers: drive a built FMU through FMPy's low-level FMI 2.0 API."""
from __future__ import annotations

import contextlib
import shutil

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


class Driven:
    """One FMU2Slave instance with name-based get/set and the log messages it sent."""

    def __init__(self, fmu_path, instance_name="inst", unzip_dir=None):
        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.type = {v.name: v.type for v in self.md.modelVariables}
        self._own_dir = unzip_dir is None
        self.dir = unzip_dir or extract(str(fmu_path))
        self.messages: list[tuple[int, str]] = []
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier,
                               instanceName=instance_name)
        try:
            self.slave.instantiate(loggingOn=True, callbacks=self._callbacks())
        except Exception as exc:
            raise RuntimeError(f"cannot instantiate {fmu_path}: {self.messages}") from exc

    def _callbacks(self):
        # FMPy's default logger prints; keep the messages so tests can assert on them.
        from fmpy.fmi2 import (calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)

        def log(env, inst, status, category, message):
            self.messages.append((status, message.decode(errors="replace")))
        self._keep = callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        return callbacks

    def names(self, base, size):
        return [base] if size == 1 else [f"{base}[{i}]" for i in range(1, size + 1)]

    def set(self, base, values):
        values = list(values) if hasattr(values, "__len__") else [values]
        names = self.names(base, len(values))
        kind = self.type[names[0]]
        vrs = [self.vr[n] for n in names]
        {"Real": self.slave.setReal, "Integer": self.slave.setInteger,
         "Boolean": self.slave.setBoolean, "String": self.slave.setString}[kind](vrs, values)

    def get(self, base, size=1):
        names = self.names(base, size)
        kind = self.type[names[0]]
        vrs = [self.vr[n] for n in names]
        return {"Real": self.slave.getReal, "Integer": self.slave.getInteger,
                "Boolean": self.slave.getBoolean, "String": self.slave.getString}[kind](vrs)

    def initialise(self, start_time=0.0, **inputs):
        self.slave.setupExperiment(startTime=start_time)
        self.slave.enterInitializationMode()
        for name, value in inputs.items():
            self.set(name, value)
        self.slave.exitInitializationMode()

    def step(self, t, dt):
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=dt)

    def close(self):
        with contextlib.suppress(Exception):
            self.slave.terminate()
        self.slave.freeInstance()
        if self._own_dir:
            shutil.rmtree(self.dir, ignore_errors=True)


def fmu_fixtures(unit_name: str, scenario: str | None = None, instance: str | None = None):
    """The two fixtures a unit's FMU tests share, assigned at module level as
    ``fmu, unit = fmu_fixtures(...)``: ``fmu``, the unit built once per module,
    and ``unit``, a fresh instance per test (with the values ``scenario`` gives
    its ``instance``, if named: :func:`driven_instance`), closed after it."""
    import pytest

    from proxops.units.build import build_unit

    @pytest.fixture(scope="module", name="fmu")
    def built():
        return build_unit(unit_name)

    @pytest.fixture(name="unit")
    def instance_of(fmu):
        d = Driven(fmu) if scenario is None else driven_instance(fmu, scenario, instance)
        yield d
        d.close()

    return built, instance_of


def driven_instance(fmu_path, scenario: str, instance: str) -> Driven:
    """The FMU with the values scenario ``scenario`` ('sc1', 'sc2') gives its
    instance ``instance`` (parameters and tuning) set, not yet initialised."""
    from .scenario_data import instance_values
    d = Driven(fmu_path)
    for name, value in instance_values(scenario, instance).items():
        d.set(name, value)
    return d


def passthrough_trace(fmu_path, mapping: dict, sizes: dict, n_steps=5, dt=0.01, seed=0,
                      start_time=0.0):
    """Drive an FMU with random inputs and return (sent, received) per communication point.

    mapping: input name -> output name it must reproduce; sizes: input name -> size.
    sent[k][input] are the inputs set before step k (k = 0: during initialisation);
    received[k][output] are the outputs read after step k (k = 0: time zero).
    """
    import numpy as np
    rng = np.random.default_rng(seed)
    d = Driven(fmu_path, "passthrough")
    sent, received = [], []
    try:
        def draw():
            return {name: rng.normal(size=size) * 10.0 ** rng.integers(-6, 7)
                    for name, size in sizes.items()}

        def read():
            return {out: d.get(out, sizes[inp]) for inp, out in mapping.items()}

        values = draw()
        d.initialise(start_time=start_time, **{k: v.tolist() for k, v in values.items()})
        sent.append(values)
        received.append(read())
        t = start_time
        for _ in range(n_steps):
            values = draw()
            for name, v in values.items():
                d.set(name, v.tolist())
            d.step(t, dt)
            t += dt
            sent.append(values)
            received.append(read())
    finally:
        d.close()
    return sent, received


def assert_passes_through(fmu_path, mapping: dict, sizes: dict, **trace_options):
    """Every output of ``mapping`` (input name -> output name) equals its input bit
    for bit at every communication point of a :func:`passthrough_trace`."""
    sent, received = passthrough_trace(fmu_path, mapping, sizes, **trace_options)
    for k, (values, outputs) in enumerate(zip(sent, received)):
        for inp, out in mapping.items():
            assert outputs[out] == values[inp].tolist(), (k, inp, out)
