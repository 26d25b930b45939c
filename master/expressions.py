"""Small expressions over recorded signals, for metrics, requirements and plots.

A scenario declares what it wants computed, e.g.::

    signal = "norm(arm.r_E_O - guide.r_E_O_ref)"
    signal = "qangle_deg(body.q_O_B, guide.q_O_B_ref)"

``inst.field`` names a recorded output (a vector field is an (n, k) array,
``inst.field[2]`` one 1-based element). Only arithmetic, comparisons, indexing and
the functions in FUNCTIONS are allowed; the expression is checked on its syntax
tree before it is evaluated, so a scenario cannot run arbitrary code. The master
stays spacecraft-agnostic: the physics of a metric lives in the scenario.
"""
from __future__ import annotations

import ast
import re

import numpy as np

from .errors import ScenarioError

_REF = re.compile(r"\b([A-Za-z_]\w*)\.([A-Za-z_]\w*)(?:\[(\d+)\])?")


def _rows(a):
    a = np.asarray(a, dtype=float)
    return a if a.ndim == 2 else a[:, None]


def norm(v):
    v = np.asarray(v, dtype=float)
    return np.linalg.norm(v, axis=-1) if v.ndim == 2 else np.abs(v)


def qangle_deg(q1, q2):
    """Rotation angle between two quaternion time series (scalar-first), in degrees."""
    q1, q2 = _rows(q1), _rows(q2)
    d = np.abs(np.sum(q1 * q2, axis=1)) / (np.linalg.norm(q1, axis=1) * np.linalg.norm(q2, axis=1))
    return np.degrees(2.0 * np.arccos(np.clip(d, 0.0, 1.0)))


def qerr(q_true, q_est):
    """Small-rotation error of an estimated attitude, in the estimate's own (child)
    frame, rad: the rotation vector of q_est^-1 q_true (scalar-first quaternions,
    q_true = q_est exp(dtheta)), one 3-vector per sample; scipy's Rotation does the
    quaternion algebra."""
    from scipy.spatial.transform import Rotation

    one = np.ndim(q_true) == 1 and np.ndim(q_est) == 1   # a single sample (on-line checks)
    rot = [Rotation.from_quat(np.atleast_2d(np.asarray(q, dtype=float))[:, [1, 2, 3, 0]])
           for q in (q_true, q_est)]
    dtheta = (rot[1].inv() * rot[0]).as_rotvec()
    return dtheta[0] if one else dtheta


def nees(err, var):
    """Normalised estimation error squared with a diagonal covariance: sum_i err_i^2 /
    var_i over a vector's elements, per sample (chi-square with as many degrees of
    freedom as elements when the variances are right)."""
    err, var = np.asarray(err, dtype=float), np.asarray(var, dtype=float)
    return np.sum(err * err / var, axis=-1)


FUNCTIONS = {
    "norm": norm,
    "qangle_deg": qangle_deg,
    "qerr": qerr,
    "nees": nees,
    "abs": np.abs,
    "deg": np.degrees,
    "maxabs": lambda v: np.max(np.abs(_rows(v)), axis=1),
    "sqrt": np.sqrt,
}

_ALLOWED = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Compare, ast.BoolOp, ast.Call, ast.Name,
            ast.Load, ast.Constant, ast.Subscript, ast.Slice, ast.Tuple, ast.Add, ast.Sub,
            ast.Mult, ast.Div, ast.Pow, ast.USub, ast.UAdd, ast.Gt, ast.GtE, ast.Lt, ast.LtE,
            ast.Eq, ast.NotEq, ast.And, ast.Or, ast.BitAnd, ast.BitOr)


class Expression:
    def __init__(self, text: str, where: str = "expression"):
        self.text = text
        self.refs = []  # (instance, field, element index or None)
        names = {}

        def repl(m):
            inst, field, idx = m.group(1), m.group(2), m.group(3)
            key = (inst, field, int(idx) - 1 if idx else None)
            if key not in names:
                names[key] = f"_s{len(names)}"
                self.refs.append(key)
            return names[key]

        code = _REF.sub(repl, text)
        self._names = names
        try:
            tree = ast.parse(code, mode="eval")
        except SyntaxError as exc:
            raise ScenarioError(f"{where}: cannot parse {text!r}: {exc.msg}") from None
        for node in ast.walk(tree):
            if not isinstance(node, _ALLOWED):
                raise ScenarioError(f"{where}: {type(node).__name__} is not allowed in {text!r}")
            if isinstance(node, ast.Call) and not (isinstance(node.func, ast.Name)
                                                   and node.func.id in FUNCTIONS):
                raise ScenarioError(f"{where}: unknown function in {text!r}; "
                                    f"available: {', '.join(sorted(FUNCTIONS))}")
            if isinstance(node, ast.Name) and node.id not in FUNCTIONS \
                    and node.id not in names.values():
                raise ScenarioError(f"{where}: unknown name {node.id!r} in {text!r}")
        self._code = compile(tree, where, "eval")

    def evaluate(self, values: dict):
        """values: {(inst, field, index): array} for every ref."""
        env = dict(FUNCTIONS)
        for key, name in self._names.items():
            env[name] = values[key]
        with np.errstate(invalid="ignore"):
            return eval(self._code, {"__builtins__": {}}, env)  # noqa: S307 -- AST whitelisted above
