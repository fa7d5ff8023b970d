"""What a population study is: a prior sampler, scenarios that turn one person into metric rows,
and the goals the metrics are judged against.

A study kind (``walker``, ``comanip``, ``synthetic``) is a module with a ``build(config) ->
Study`` function, listed in :data:`KINDS`. Worker processes rebuild the study from its kind and
config (both plain data), so nothing but the person's index crosses a process boundary.
"""

from __future__ import annotations

import importlib
import math
import operator
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ParameterError, WmmAssistError

#: Study kind -> module providing ``build(config: dict) -> Study``.
KINDS: dict[str, str] = {
    "walker": "wmm_assist.study.walker",
    "comanip": "wmm_assist.study.comanip",
    "synthetic": "wmm_assist.study.synthetic",
}

#: Row keys the engine owns; a scenario's metrics may not use them.
RESERVED = ("person", "scenario", "status", "error")

_OPS: dict[str, Callable[[float, float], bool]] = {">=": operator.ge, "<=": operator.le}


class StudyError(WmmAssistError):
    """A study cannot run: an unknown kind, an output directory of another study, ..."""

    exit_code = 10


@dataclass(frozen=True)
class Goal:
    """A goal on one metric: ``stat(metric) op value`` over the population.

    ``stat`` is a key of the summary (``median``, ``p10``, ``p90``, ``p95``, ``p99``, ``min``,
    ``max``, ``mean``); ``op`` is ``">="`` (higher is better) or ``"<="`` (lower is better).
    """

    metric: str
    stat: str
    op: str
    value: float
    unit: str = ""

    def __post_init__(self):
        if self.op not in _OPS:
            raise ParameterError("Goal.op", self.op, "'>=' or '<='")
        if self.stat not in STATS:
            raise ParameterError("Goal.stat", self.stat, f"one of {', '.join(STATS)}")
        if not math.isfinite(self.value):
            raise ParameterError("Goal.value", self.value, "a finite number")

    @property
    def higher_is_better(self) -> bool:
        return self.op == ">="

    def met(self, actual: float) -> bool:
        """Whether a statistic ``actual`` meets the goal (False for NaN)."""
        return bool(math.isfinite(actual) and _OPS[self.op](actual, self.value))

    def label(self) -> str:
        return f"{self.stat} {self.op} {self.value:g}{(' ' + self.unit) if self.unit else ''}"


#: Statistics a goal may name (the summary has all of them).
STATS = ("median", "mean", "p10", "p90", "p95", "p99", "min", "max")


@dataclass(frozen=True)
class PersonContext:
    """What a scenario function gets besides the person's parameters.

    Attributes
    ----------
    person : int
        The person's index in the population (0-based).
    study_seed : int
        The study's seed.
    seed : int
        The person's own simulation seed (uint32), a function of (study_seed, person) only.
    record_dir : pathlib.Path or None
        When set, the scenarios save their recordings (time series) here.
    """

    person: int
    study_seed: int
    seed: int
    record_dir: Path | None = None

    def rng(self, stream: int) -> np.random.Generator:
        """An independent generator for sub-stream ``stream`` of this person."""
        return np.random.default_rng(
            np.random.SeedSequence([self.study_seed, self.person, 7, stream])
        )


@dataclass(frozen=True)
class Study:
    """A population study.

    Attributes
    ----------
    kind : str
        Its name (``walker``, ...).
    scenarios : sequence of str
        The scenario names, in the order ``run`` yields them; one results row each per person.
    sample : callable (seed: int, person: int) -> dict
        Person ``person`` of the population ``seed``: parameters (str -> float, int, bool or
        str) drawn from the prior; must depend on (seed, person) only (see :mod:`.seeds`).
    run : callable (params, ctx: PersonContext) -> iterable of dict
        Runs the scenarios for one person, yielding one ``{"scenario": name, metric: value, ...}``
        per scenario in ``scenarios`` order. Metric values are numbers (NaN when not defined).
        A row with an ``"error"`` text is a scenario that could not run (status ``error``); an
        exception ends the person (its scenario ``error``, the later ones ``skipped``).
    goals : sequence of Goal
        Goal lines for the report and the ``goals`` entry of the summary.
    figure : callable (record_dir: Path, params: dict) -> matplotlib Figure, optional
        A figure of one person from the recordings ``run`` saved in ``record_dir``.
    units : mapping metric -> unit, optional
    notes : str
        A paragraph for the report (where the prior comes from, what is simulated).
    """

    kind: str
    scenarios: Sequence[str]
    sample: Callable[[int, int], dict[str, Any]]
    run: Callable[[dict[str, Any], PersonContext], Iterable[dict[str, Any]]]
    goals: Sequence[Goal] = ()
    figure: Callable[[Path, dict[str, Any]], Any] | None = None
    units: Mapping[str, str] = field(default_factory=dict)
    notes: str = ""

    def __post_init__(self):
        if not self.scenarios or len(set(self.scenarios)) != len(self.scenarios):
            raise ParameterError("Study.scenarios", list(self.scenarios), "distinct names, >= 1")


_CACHE: dict[tuple[str, str], Study] = {}


def get_study(kind: str, config: Mapping[str, Any] | None = None) -> Study:
    """Build (once per process) the study ``kind`` with ``config``."""
    import json

    if kind not in KINDS:
        raise StudyError(f"unknown study kind {kind!r}; known: {', '.join(KINDS)}")
    key = (kind, json.dumps(dict(config or {}), sort_keys=True, default=str))
    if key not in _CACHE:
        module = importlib.import_module(KINDS[kind])
        _CACHE[key] = module.build(dict(config or {}))
    return _CACHE[key]
