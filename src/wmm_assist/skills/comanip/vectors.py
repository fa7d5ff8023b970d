"""Norms and norm caps of the small vectors of one control tick (tool velocities, errors)."""

from __future__ import annotations

import math

import numpy as np


def norm(v: np.ndarray) -> float:
    """``np.linalg.norm(v)`` by numpy's own formula for floats, ``sqrt(x . x)`` (the same value)."""
    x = v.ravel(order="K")
    return math.sqrt(x.dot(x)) if v.dtype.kind == "f" else float(np.linalg.norm(v))


def cap_norm(v: np.ndarray, cap: float) -> np.ndarray:
    """``v`` scaled down to norm ``cap`` when longer (direction kept)."""
    n = norm(v)
    return v * (cap / n) if n > cap else v


def toward_zero(v: np.ndarray, step: float) -> np.ndarray:
    """``v`` (3,) shortened by ``step`` in norm (direction kept), exactly zero at the end."""
    n = float(np.linalg.norm(v))
    return np.zeros(3) if n <= step else v * ((n - step) / n)
