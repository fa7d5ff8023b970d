"""What every simulated person shares: the robot point it touches, its output, saturation, seeds.

A simulated person is a small object with ``reset(seed)`` and
``step(t, dt, robot_state) -> PersonOutput``. ``robot_state`` describes the one point the person
holds (walker handle-bar centre, robot tool attachment, or the object's far end) in the world
frame; the output is the force the person applies *to the robot/object* at that point, world
frame, z up, N, and a small log of the person's own signals.

Step convention: ``step(t, dt, state)`` returns the force for the interval ``[t, t + dt)``,
computed from the person's state at ``t`` and the measured ``state`` at ``t``; the person's own
body then advances to ``t + dt``. The simulator applies that force while it integrates over
``dt``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import finite_array, positive

_F64 = np.dtype(np.float64)


class PointState(NamedTuple):
    """Position and velocity of the point a person holds.

    Attributes
    ----------
    position : array, shape (3,)
        World position, m.
    velocity : array, shape (3,)
        World linear velocity, m/s.
    """

    position: np.ndarray
    velocity: np.ndarray


class PersonOutput(NamedTuple):
    """What a person's ``step`` returns (unpacks as ``force, log = person.step(...)``).

    Attributes
    ----------
    force : array, shape (3,)
        Force the person applies to the robot/object, world frame, N (z up).
    log : dict
        The person's own signals for this step (intended speed, own position, events, ...).
    """

    force: np.ndarray
    log: dict[str, Any]


def as_point_state(state: Any) -> PointState:
    """Read a robot point state given as a PointState, a ``(position, velocity)`` pair or a mapping.

    A mapping needs the keys ``"position"`` and ``"velocity"``. Both must be finite, shape (3,).
    """
    if type(state) is PointState:  # the simulator's own input: skip the generic unpacking
        pos, vel = state
        if (
            type(pos) is np.ndarray
            and type(vel) is np.ndarray
            and pos.dtype is _F64
            and vel.dtype is _F64
            and pos.shape == (3,)
            and vel.shape == (3,)
            and math.isfinite(pos.dot(pos) + vel.dot(vel))  # finite: every entry is finite
        ):
            return state
        return PointState(
            finite_array("robot_state.position", state.position, (3,)),
            finite_array("robot_state.velocity", state.velocity, (3,)),
        )
    if isinstance(state, Mapping):
        try:
            pos, vel = state["position"], state["velocity"]
        except KeyError as exc:
            raise ParameterError(
                "robot_state", state, "a mapping with keys 'position' and 'velocity'"
            ) from exc
    else:
        try:
            pos, vel = state
        except (TypeError, ValueError) as exc:
            raise ParameterError(
                "robot_state", state, "(position (3,), velocity (3,)) or a PointState"
            ) from exc
    return PointState(
        finite_array("robot_state.position", pos, (3,)),
        finite_array("robot_state.velocity", vel, (3,)),
    )


def check_time(t: float, dt: float) -> tuple[float, float]:
    """Validate a step's time ``t`` (finite, s) and step ``dt`` (> 0, s)."""
    if type(t) is float and type(dt) is float and -math.inf < t < math.inf and 0.0 < dt < math.inf:
        return t, dt  # the simulator's floats: the checks below, without the calls
    if isinstance(t, bool):
        raise ParameterError("t", t, "a finite time in s")
    try:
        tf = float(t)
    except (TypeError, ValueError) as exc:
        raise ParameterError("t", t, "a finite time in s") from exc
    if not math.isfinite(tf):
        raise ParameterError("t", t, "a finite time in s")
    return tf, positive("dt", dt)


def saturate_norm(vec: np.ndarray, limit: float) -> tuple[np.ndarray, bool]:
    """Scale ``vec`` down so that its Euclidean norm is at most ``limit``.

    Returns the (possibly scaled) copy and whether it was scaled. The direction is kept.
    """
    out = np.array(vec, dtype=float)
    flat = out.ravel()
    norm = math.sqrt(flat.dot(flat))  # what np.linalg.norm computes, without its overhead
    if norm > limit:
        out *= limit / norm
        return out, True
    return out, False


def seed_streams(seed: int | np.random.Generator, n: int) -> list[np.random.Generator]:
    """``n`` independent generators from one seed.

    An int seed gives the same streams every time (stream ``i`` is the same for every person
    built with that seed, which is how a demonstrator and a co-carrier share one task plan). A
    Generator is used as it is for every stream (the caller owns its state).
    """
    if isinstance(seed, np.random.Generator):
        return [seed] * n
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ParameterError("seed", seed, "an integer >= 0 or a numpy Generator")
    return [np.random.default_rng(s) for s in np.random.SeedSequence(int(seed)).spawn(n)]


def unit_vector(name: str, value, dim: int) -> np.ndarray:
    """Return ``value`` (shape (dim,), non-zero) normalised to unit length."""
    arr = finite_array(name, value, (dim,))
    norm = float(np.linalg.norm(arr))
    if not norm > 1e-9:
        raise ParameterError(name, value, "a non-zero direction vector")
    return arr / norm
