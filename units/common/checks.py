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
