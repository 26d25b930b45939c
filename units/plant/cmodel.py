"""ctypes access to the plant's C model (debug library) for the tests and bench.py,
and the plant's parameters as the pinocchio model they are compared with.

The library is the same model sources as the FMUs plus src/debug_api.c; it is
built on demand into fmus/.plant-debug/ (git-ignored).
"""
from __future__ import annotations

import ctypes as ct
from pathlib import Path

import numpy as np

from proxops.units.plant import build, variables


def chaser_body(params: dict):
    """The rigid chaser (propellant frozen) and arm of plant parameters ``params``:
    the pinocchio model (arm_model.build_model) the tests and the benchmark
    compare the plant with."""
    from proxops.units.common.arm_model import Arm, ChaserBody, inertia_matrix
    arm = Arm(*(float(x) for x in params["l_arm"]), link_masses_kg=tuple(float(m) for m in params["m_link"]),
              link_radius_m=float(params["r_link"]), r_A0_C=np.asarray(params["r_A0_C"], float),
              q_C_A0=np.asarray(params["q_C_A0"], float))
    return ChaserBody(float(params["m_C"]), np.asarray(params["r_Ccom_C"], float),
                      inertia_matrix(params["I_C_C"]), arm)


def _build_dir() -> Path:
    from proxops.units import build as unit_build  # the project's FMU folder ($PROXOPS_FMU_DIR or fmus/)
    return Path(unit_build.default_out_dir())


BUILD_DIR = _build_dir()
DEBUG_DIR = BUILD_DIR / ".plant-debug"

_VARS = {name: v for v in variables.VARIABLES for name in v.scalar_names()}
_VR = variables.value_references()
_dp = ct.POINTER(ct.c_double)
#: reference-orbit deviation states after [q, v, W_joint] (ENV_NX in src/environment.h)
ORBIT_STATES = 6
#: harmonic-drive states after those, present with drive_model = 1 (DRIVE_NX in src/plant.h)
DRIVE_STATES = 14


def _arr(x) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(x, dtype=float))


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_dp)


def load_library(force: bool = False) -> ct.CDLL:
    lib = ct.CDLL(str(build.build_debug_library(DEBUG_DIR, force=force)))
    lib.dbg_create.restype = ct.c_void_p
    lib.dbg_free.argtypes = [ct.c_void_p]
    lib.dbg_set.argtypes = [ct.c_void_p, ct.c_uint, ct.c_char, ct.c_double, ct.c_int]
    lib.dbg_get_real.argtypes = [ct.c_void_p, ct.c_uint]
    lib.dbg_get_real.restype = ct.c_double
    lib.dbg_initialize.argtypes = [ct.c_void_p]
    lib.dbg_run.argtypes = [ct.c_void_p, ct.c_int, ct.c_double]
    lib.dbg_integrate.argtypes = [ct.c_void_p, ct.c_int, ct.c_double]
    lib.dbg_outputs.argtypes = [ct.c_void_p, ct.c_int]
    lib.dbg_get_int.argtypes = [ct.c_void_p, ct.c_uint, ct.c_char]
    lib.dbg_step.argtypes = [ct.c_void_p, ct.c_double]
    lib.dbg_message.argtypes = [ct.c_void_p]
    lib.dbg_message.restype = ct.c_char_p
    lib.dbg_dims.argtypes = [ct.c_void_p, ct.POINTER(ct.c_int), ct.POINTER(ct.c_int), ct.POINTER(ct.c_int)]
    lib.dbg_state.argtypes = [ct.c_void_p, _dp]
    lib.dbg_crba.argtypes = [ct.c_void_p, _dp, _dp]
    lib.dbg_rnea.argtypes = [ct.c_void_p, _dp, _dp, _dp, _dp]
    lib.dbg_aba.argtypes = [ct.c_void_p, _dp, _dp, _dp, _dp]
    lib.dbg_derivatives.argtypes = [ct.c_void_p, ct.c_int, _dp]
    lib.dbg_aba_repeat.argtypes = [ct.c_void_p, ct.c_int, _dp, _dp, _dp, _dp]
    lib.dbg_clearance.argtypes = [ct.c_void_p, ct.POINTER(ct.c_int), _dp]
    lib.dbg_clearance.restype = ct.c_double
    return lib


class DebugPlant:
    """One plant instance driven directly through the C model (no FMI)."""

    def __init__(self, lib: ct.CDLL, **params):
        self.lib = lib
        self.h = lib.dbg_create()
        for name, value in params.items():
            self.set(name, value)

    def __del__(self):
        if getattr(self, "h", None):
            self.lib.dbg_free(self.h)
            self.h = None

    def set(self, name: str, value) -> None:
        values = np.atleast_1d(value)
        if name in _VARS:
            names = [name]
        else:
            size = next((v.size for v in variables.VARIABLES if v.name == name), None)
            if size is None:
                raise KeyError(f"plant has no variable {name!r}")
            if len(values) != size:
                raise ValueError(f"{name} has {size} elements, got {len(values)}")
            names = [f"{name}[{k + 1}]" for k in range(size)]
        for scalar, val in zip(names, values):
            var = _VARS[scalar]
            kind = {"Real": b"r", "Integer": b"i", "Boolean": b"b"}[var.type]
            rc = self.lib.dbg_set(self.h, _VR[scalar], kind, float(val), int(val) if var.type != "Real" else 0)
            if rc != 0:
                raise ValueError(f"cannot set {scalar} (code {rc})")

    def get(self, name: str) -> np.ndarray | float | int:
        if name in _VARS:
            var = _VARS[name]
            if var.type != "Real":
                return self.lib.dbg_get_int(self.h, _VR[name], b"i" if var.type == "Integer" else b"b")
            return self.lib.dbg_get_real(self.h, _VR[name])
        size = next(v.size for v in variables.VARIABLES if v.name == name)
        return np.array([self.lib.dbg_get_real(self.h, _VR[f"{name}[{k + 1}]"]) for k in range(size)])

    def initialize(self) -> None:
        if self.lib.dbg_initialize(self.h) != 0:
            raise RuntimeError(self.message())

    def step(self, h: float) -> None:
        if self.lib.dbg_step(self.h, h) != 0:
            raise RuntimeError(self.message())

    def message(self) -> str:
        return self.lib.dbg_message(self.h).decode()

    def dims(self) -> tuple[int, int, int]:
        nq, nv, nb = ct.c_int(), ct.c_int(), ct.c_int()
        self.lib.dbg_dims(self.h, ct.byref(nq), ct.byref(nv), ct.byref(nb))
        return nq.value, nv.value, nb.value

    def state(self) -> np.ndarray:
        """[q, v, W_joint] (the reference-orbit deviation that follows is left off)."""
        nq, nv, _ = self.dims()
        x = np.zeros(nq + nv + 1 + ORBIT_STATES + DRIVE_STATES)  # room for the largest state
        self.lib.dbg_state(self.h, _ptr(x))
        return x[:nq + nv + 1]

    def derivatives(self) -> np.ndarray:
        """The state derivative at the current state and inputs, [q', v', W_joint']
        (the reference orbit's and the drives' that follow are left off)."""
        nq, nv, _ = self.dims()
        xdot = np.zeros(nq + nv + 1 + ORBIT_STATES + DRIVE_STATES)
        if self.lib.dbg_derivatives(self.h, 1, _ptr(xdot)) != 0:
            raise RuntimeError(self.message())
        return xdot[:nq + nv + 1]

    def clearance(self) -> tuple[float, tuple[int, int], float]:
        """(chaser-target clearance, body indices of that pair, arm self clearance)."""
        pair = (ct.c_int * 2)()
        self_clr = np.zeros(1)
        d = self.lib.dbg_clearance(self.h, pair, _ptr(self_clr))
        return d, (pair[0], pair[1]), float(self_clr[0])

    def crba(self, q) -> np.ndarray:
        nv = self.dims()[1]
        q = _arr(q)
        H = np.zeros((nv, nv))
        self.lib.dbg_crba(self.h, _ptr(q), _ptr(H))
        return H

    def rnea(self, q, v, vdot=None) -> np.ndarray:
        nv = self.dims()[1]
        q, v = _arr(q), _arr(v)
        vd = _arr(np.zeros(nv) if vdot is None else vdot)
        tau = np.zeros(nv)
        self.lib.dbg_rnea(self.h, _ptr(q), _ptr(v), _ptr(vd), _ptr(tau))
        return tau

    def aba(self, q, v, tau) -> np.ndarray:
        nv = self.dims()[1]
        q, v, tau = _arr(q), _arr(v), _arr(tau)
        vdot = np.zeros(nv)
        if self.lib.dbg_aba(self.h, _ptr(q), _ptr(v), _ptr(tau), _ptr(vdot)) != 0:
            raise RuntimeError("aba failed")
        return vdot


def pin_to_c_q(q_pin: np.ndarray) -> np.ndarray:
    """pinocchio free-flyer q [r, x y z w, joints] -> plant [r, w x y z, joints]."""
    return np.concatenate((q_pin[:3], q_pin[6:7], q_pin[3:6], q_pin[7:]))


def c_to_pin_v_perm(nv: int) -> np.ndarray:
    """Index array P with v_pin = v_c[P]: plant [w, v, qd] vs pinocchio [v, w, qd]."""
    return np.concatenate(([3, 4, 5, 0, 1, 2], np.arange(6, nv)))
