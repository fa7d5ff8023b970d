"""Minimum-jerk (quintic) point-to-point motion.

With the normalised time ``s = clip(t / T, 0, 1)`` the minimum-jerk path from ``a`` to ``b`` in
duration ``T`` (zero velocity and acceleration at both ends) is

    x(t)   = a + (b - a) (10 s^3 - 15 s^4 + 6 s^5)
    x'(t)  = (b - a) / T   (30 s^2 - 60 s^3 + 30 s^4)
    x''(t) = (b - a) / T^2 (60 s - 180 s^2 + 120 s^3)

Before ``t = 0`` the point rests at ``a``; after ``t = T`` it rests at ``b``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import finite_array, positive


class MinJerkSample(NamedTuple):
    """Position (m), velocity (m/s) and acceleration (m/s^2), each of shape ``t.shape + a.shape``."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


def min_jerk_unit(s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The normalised profile ``sigma(s)`` and its derivatives ``d sigma/ds``, ``d2 sigma/ds2``.

    Parameters
    ----------
    s : float or array
        Normalised time; values outside [0, 1] are clipped (rest before and after).
    """
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    s2 = s * s
    s3 = s2 * s
    sigma = s3 * (10.0 - 15.0 * s + 6.0 * s2)
    dsigma = 30.0 * s2 * (1.0 - 2.0 * s + s2)
    ddsigma = 60.0 * s * (1.0 - 3.0 * s + 2.0 * s2)
    return sigma, dsigma, ddsigma


def minimum_jerk(t, duration: float, start=0.0, goal=1.0) -> MinJerkSample:
    """Evaluate the minimum-jerk motion from ``start`` to ``goal`` in ``duration`` at times ``t``.

    Parameters
    ----------
    t : float or array, shape (n,)
        Time since the motion began, s.
    duration : float
        Motion duration ``T`` > 0, s.
    start, goal : float or array, shape (d,)
        End points, m (any unit; velocity and acceleration follow it per s and s^2).

    Returns
    -------
    MinJerkSample
        Arrays of shape ``t.shape + start.shape``.
    """
    T = positive("duration", duration)
    a = finite_array("start", start)
    b = finite_array("goal", goal)
    if a.shape != b.shape:
        raise ParameterError("goal.shape", b.shape, f"shape {a.shape} (the shape of start)")
    tt = finite_array("t", t)
    sigma, ds, dds = min_jerk_unit(tt / T)
    expand = (...,) + (None,) * a.ndim
    delta = b - a
    return MinJerkSample(
        a + delta * sigma[expand],
        delta * (ds / T)[expand],
        delta * (dds / (T * T))[expand],
    )
