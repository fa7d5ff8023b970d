"""Co-manipulation step metrics (issue 16's goal table), pure functions; the experiment and the
population study both use them.

Steps and their displacements (m, from the step's start): ``lift`` +dz, ``carry`` (dx, dy),
``lower`` |dz| (downward). A step's error is a distance to its target relative to the step's
length (the norm of its target displacement), not per axis: an axis on which start and end are
level cannot make it blow up or vanish.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

STEPS = ("lift", "carry", "lower")


def step_vectors(lift: float, carry_x: float, carry_y: float, lower: float) -> dict:
    """The three steps' displacement vectors from four numbers (lift dz, carry dx, dy, lower)."""
    return {
        "lift": np.array([float(lift)]),
        "carry": np.array([float(carry_x), float(carry_y)]),
        "lower": np.array([float(lower)]),
    }


def step_error_rel(reached: Sequence[float], target: Sequence[float]) -> float:
    """|reached - target| / |target| (inf when the step was never reached: NaN entries)."""
    r = np.asarray(reached, dtype=float)
    g = np.asarray(target, dtype=float)
    length = float(np.linalg.norm(g))
    if length == 0.0:
        raise ValueError("step_error_rel: a step of zero length has no relative error")
    if not np.all(np.isfinite(r)):
        return math.inf
    return float(np.linalg.norm(r - g) / length)


def target_errors(reached: Mapping[str, Sequence[float]], targets: Mapping[str, Sequence[float]],
                  goals: Mapping[str, Sequence[float]] | None = None) -> dict[str, float]:  # fmt: skip
    """Per step ``target_error_<step>_rel`` and the worst, ``target_error_max_rel``.

    ``targets``: each step's target displacement (its length normalises the error);
    ``goals``: where the step should have ended, when that differs from the target (the
    table under a lower that cannot go deeper); default the targets.
    """
    goals = goals or targets
    out = {
        f"target_error_{s}_rel": step_error_rel(reached[s], goals[s]) * _ratio(goals[s], targets[s])
        for s in STEPS
    }
    out["target_error_max_rel"] = max(out.values())
    return out


def _ratio(goal, target) -> float:
    return float(
        np.linalg.norm(np.asarray(goal, float)) / np.linalg.norm(np.asarray(target, float))
    )


def reached_by_skill(step_end: Mapping[str, str]) -> float:
    """Fraction of the steps that ended by reaching their target (``"reached"``), not by
    timeout, contact with the table or abandonment; a step missing from ``step_end`` did not."""
    return sum(step_end.get(s) == "reached" for s in STEPS) / len(STEPS)
