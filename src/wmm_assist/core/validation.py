"""Small validators shared by every parameter dataclass and public function.

Each raises :class:`~wmm_assist.core.errors.ParameterError` naming the argument, its value and the
allowed range, so that a bad input is never silently used.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .errors import ParameterError

_ONES = {n: np.ones(n) for n in range(1, 33)}


def finite_array(name: str, value, shape: Sequence[int | None] | None = None) -> np.ndarray:
    """Return ``value`` as a float64 array after checking shape and finiteness.

    ``shape`` may contain ``None`` for a free dimension.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, value, "an array of real numbers") from exc
    if shape is not None and arr.shape != shape and arr.shape != tuple(shape):
        ok = arr.ndim == len(shape) and all(
            s is None or s == d for s, d in zip(shape, arr.shape, strict=False)
        )
        if not ok:
            want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
            raise ParameterError(f"{name}.shape", arr.shape, f"shape {want}")
    # the sum is finite for every finite array short of overflow; only then is the exact test run
    # (a short vector's sum as a dot with ones: same value and warnings, several times cheaper)
    ones = _ONES.get(arr.shape[0]) if arr.ndim == 1 else None
    total = arr.sum() if ones is None else arr.dot(ones)
    if not math.isfinite(total) and not np.isfinite(arr).all():
        raise ParameterError(name, value, "finite values (no NaN or inf)")
    return arr


def positive(name: str, value: float) -> float:
    """Check ``value > 0`` and finite."""
    v = _real(name, value)
    if not v > 0.0:
        raise ParameterError(name, value, "a finite number > 0")
    return v


def nonnegative(name: str, value: float) -> float:
    """Check ``value >= 0`` and finite."""
    v = _real(name, value)
    if not v >= 0.0:
        raise ParameterError(name, value, "a finite number >= 0")
    return v


def in_range(
    name: str, value: float, low: float, high: float, *, low_open=False, high_open=False
) -> float:
    """Check ``low <= value <= high`` (bounds optionally open)."""
    v = _real(name, value)
    lo_ok = v > low if low_open else v >= low
    hi_ok = v < high if high_open else v <= high
    if not (lo_ok and hi_ok):
        lb = "(" if low_open else "["
        hb = ")" if high_open else "]"
        raise ParameterError(name, value, f"a number in {lb}{low}, {high}{hb}")
    return v


def positive_int(name: str, value: int, minimum: int = 1) -> int:
    """Check an integer ``>= minimum``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ParameterError(name, value, f"an integer >= {minimum}")
    return int(value)


def _real(name: str, value) -> float:
    if isinstance(value, bool):
        raise ParameterError(name, value, "a real number")
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, value, "a real number") from exc
    if not math.isfinite(v):
        raise ParameterError(name, value, "a finite number")
    return v


def positive_tuple(name: str, value) -> tuple[float, ...]:
    """``value`` as a non-empty tuple of finite numbers > 0, or a :class:`ParameterError`
    naming ``name`` (and the index of a bad entry)."""
    try:
        vals = tuple(float(v) for v in value)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, value, "a sequence of finite numbers > 0") from exc
    if not vals:
        raise ParameterError(name, value, "at least one entry")
    for i, v in enumerate(vals):
        positive(f"{name}[{i}]", v)
    return vals
