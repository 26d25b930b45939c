"""Input checks cheap enough for a unit's every step."""
from __future__ import annotations

import math

import numpy as np


def finite_vector(value, size: int) -> np.ndarray | None:
    """``value`` as a float array of shape (size,) when it is one with every
    element finite, else None. The elements are tested one by one with
    math.isfinite: on a few values np.all(np.isfinite(v)) costs ~3 us in
    numpy's reduction wrappers, a good part of a small sensor's step."""
    v = np.asarray(value, dtype=float)
    if v.shape != (size,):
        return None
    for x in v.tolist():
        if not math.isfinite(x):
            return None
    return v


def check_signs(what: str, params, non_negative=(), positive=()) -> None:
    """Raise ValueError naming the first attribute of ``params`` in ``non_negative``
    that is not >= 0, then in ``positive`` that is not > 0 (NaN is neither):
    ``<what> parameter <name> must be >= 0, got <value>``."""
    for names, test, bound in ((non_negative, lambda v: v >= 0, ">= 0"), (positive, lambda v: v > 0, "> 0")):
        for name in names:
            value = getattr(params, name)
            if not test(value):
                raise ValueError(f"{what} parameter {name} must be {bound}, got {value!r}")
