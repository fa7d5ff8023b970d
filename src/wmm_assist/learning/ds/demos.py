"""Demonstrations for learning a dynamical system: positions and velocities of N-D paths.

A demonstration is a path ``x(t)`` sampled at ``T`` instants, shape ``(T, D)`` (any unit, the
same in every dimension, e.g. m), with either its sample times ``(T,)`` in s or its velocities
``(T, D)`` (units per s). Velocities from times are central differences (``numpy.gradient``,
second order, uneven spacing allowed), optionally of a Savitzky-Golay-smoothed path.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_filter

from ...core.errors import ParameterError
from ...core.validation import finite_array, positive_int

__all__ = ["Demonstration", "as_demonstrations", "bounding_box_diagonal"]


@dataclass(frozen=True, eq=False)
class Demonstration:
    """One demonstrated path.

    Attributes
    ----------
    positions : array, shape (T, D)
    velocities : array, shape (T, D), position units per second
    """

    positions: np.ndarray
    velocities: np.ndarray

    def __post_init__(self):
        pos = finite_array("positions", self.positions, (None, None))
        if pos.shape[0] < 2 or pos.shape[1] < 1:
            raise ParameterError("positions.shape", pos.shape, "shape (T, D) with T >= 2, D >= 1")
        vel = finite_array("velocities", self.velocities, pos.shape)
        for name, arr in (("positions", pos), ("velocities", vel)):
            arr = arr.copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @classmethod
    def from_times(cls, positions, times, smooth_window: int = 0) -> Demonstration:
        """Velocities by differentiating ``positions`` (T, D) over strictly increasing ``times``.

        ``smooth_window`` (odd number of samples, 0 = off) first smooths the path with a cubic
        Savitzky-Golay filter (meant for near-uniform sampling).
        """
        pos = finite_array("positions", positions, (None, None))
        t = finite_array("times", times, (pos.shape[0],))
        if pos.shape[0] < 2:
            raise ParameterError("positions.shape", pos.shape, "shape (T, D) with T >= 2")
        if np.any(np.diff(t) <= 0.0):
            raise ParameterError("times", times, "strictly increasing sample times (s)")
        w = positive_int("smooth_window", smooth_window, minimum=0)
        if w:
            if w % 2 == 0 or w < 5 or w > pos.shape[0]:
                raise ParameterError(
                    "smooth_window", smooth_window, f"0 or an odd number in [5, T={pos.shape[0]}]"
                )
            pos = savgol_filter(pos, w, 3, axis=0, mode="interp")
        return cls(pos, np.gradient(pos, t, axis=0, edge_order=2))


def as_demonstrations(demos, smooth_window: int = 0) -> list[Demonstration]:
    """Normalise a list of demonstrations to :class:`Demonstration` objects of one dimension D.

    Each item is a :class:`Demonstration` or a pair ``(positions (T, D), second)`` where
    ``second`` is the times ``(T,)`` (a 1-D array) or the velocities ``(T, D)`` (a 2-D array;
    for D = 1 give them as ``(T, 1)``). A 1-D ``positions`` of shape ``(T,)`` is a path in one
    dimension.
    """
    if isinstance(demos, Demonstration) or not isinstance(demos, Sequence) or len(demos) == 0:
        raise ParameterError("demos", demos, "a non-empty list of demonstrations")
    out = []
    for i, item in enumerate(demos):
        if isinstance(item, Demonstration):
            out.append(item)
            continue
        if not isinstance(item, Sequence) or len(item) != 2:
            raise ParameterError(
                f"demos[{i}]", item, "a Demonstration or a pair (positions, times or velocities)"
            )
        pos = np.asarray(item[0], dtype=float)
        pos = pos[:, None] if pos.ndim == 1 else pos
        second = np.asarray(item[1], dtype=float)
        if second.ndim == 1:
            out.append(Demonstration.from_times(pos, second, smooth_window))
        else:
            out.append(Demonstration(pos, second))
    d = out[0].positions.shape[1]
    for i, demo in enumerate(out):
        if demo.positions.shape[1] != d:
            raise ParameterError(
                f"demos[{i}].positions.shape", demo.positions.shape, f"D = {d} like demos[0]"
            )
    return out


def bounding_box_diagonal(points: np.ndarray) -> float:
    """Length of the diagonal of the axis-aligned bounding box of ``points`` (N, D)."""
    return float(np.linalg.norm(np.ptp(points, axis=0)))


def normal_directions(velocities: np.ndarray) -> np.ndarray:
    """Orthonormal bases of the complements of the rows of ``velocities`` (N, D); (N, D-1, D).

    Built from the Householder reflection that maps the first axis onto each (unit) velocity,
    whose other columns span the normal space. Rows must be non-zero.
    """
    n, d = velocities.shape
    vh = velocities / np.linalg.norm(velocities, axis=1, keepdims=True)
    sign = np.where(vh[:, 0] >= 0.0, 1.0, -1.0)
    w = vh.copy()
    w[:, 0] += sign
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    H = np.eye(d)[None] - 2.0 * w[:, :, None] * w[:, None, :]  # columns: -sign vh, normals
    return H[:, :, 1:].transpose(0, 2, 1)
