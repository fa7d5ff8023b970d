"""What every experiment of Section 7 provides, so the CLI and the report can treat them alike.

An experiment is a package ``experiments/<name>/``: ``config.py`` (its frozen config dataclass,
defaults = the paper's set-up, validated), ``metrics.py`` (pure functions: recordings and arrays
in, numbers out; no simulation, no file IO), ``headlines.py`` (the report's rows and the notes,
which only read the metrics) and ``run.py`` with
``run(config, out_dir, *, quick=False, progress=None) -> ExperimentResult``, which composes the
scenario, runs it, calls the metrics and writes the time series, figures and ``metrics.json``
into ``out_dir`` via :func:`write_outputs`. The registry in :mod:`.registry` maps the names
used by ``wmm-assist run NAME``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..io.recording import Recording

Progress = Callable[[float, str], None]


@dataclass(frozen=True)
class Headline:
    """One row of the reproduction table: the paper's figure, ours, the goal, met or short."""

    key: str  # metrics key
    label: str  # what it is
    paper: float | None  # the paper's value (None when the paper gives none)
    unit: str
    goal: str  # human-readable goal, e.g. ">= 0.575"
    check: Callable[[float], bool] | None = None  # None: informational
    # a paper-literal variant: ``check`` is its verdict against the paper's figure, shown in
    # its own row, but not a goal of the reproduction (the default design is)
    variant: bool = False

    def met(self, value: float) -> bool | None:
        if self.check is None or value is None or not math.isfinite(value):
            return None if self.check is None else False
        return bool(self.check(value))


@dataclass
class ExperimentResult:
    """What a run produced. ``metrics`` maps keys to SI numbers (or nested dicts, per mass)."""

    name: str
    metrics: dict[str, Any]
    series: dict[str, Recording] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    config: dict[str, Any] = field(default_factory=dict)


def write_outputs(result: ExperimentResult, out_dir: Path, series_format: str = "parquet") -> None:
    """Write ``metrics.json`` (the metrics alone), ``run.json`` (experiment, config it ran with,
    notes, figures, series files) and each time series."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for name, rec in result.series.items():
        rec.save(out_dir / f"{name}.{series_format}", overwrite=True)
    (out_dir / "metrics.json").write_text(
        json.dumps(result.metrics, indent=2, default=_json_default)
    )
    doc = {
        "experiment": result.name,
        "config": result.config,
        "notes": result.notes,
        "figures": [str(p.relative_to(out_dir)) if p.is_relative_to(out_dir) else str(p)
                    for p in result.figures],
        "series": [f"{n}.{series_format}" for n in result.series],
    }  # fmt: skip
    (out_dir / "run.json").write_text(json.dumps(doc, indent=2, default=_json_default))


def _json_default(obj):
    try:
        return float(obj)
    except (TypeError, ValueError):
        return str(obj)
