"""One person's task: draw the parameters, run the scenarios, catch any failure into rows.

:func:`run_person` is what both backends execute (a process of the local pool or a Ray task).
Its arguments are plain data, and its result depends only on them: the same person gives the
same rows wherever it runs.
"""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import seeds
from .spec import RESERVED, PersonContext, Study, get_study


@dataclass
class PersonResult:
    """The outcome of one person: parameters, one row per scenario, compute time (s)."""

    person: int
    params: dict[str, Any]
    rows: list[dict[str, Any]]
    seconds: float

    @property
    def failed(self) -> bool:
        return any(r["status"] != "ok" for r in self.rows)


def run_person(
    kind: str,
    config: dict[str, Any],
    seed: int,
    person: int,
    record_dir: str | None = None,
) -> PersonResult:
    """Run person ``person`` of study ``kind`` (seed ``seed``); never raises for a failure of
    the person's own scenarios: the failing scenario gets ``status="error"`` and the error text,
    the scenarios after it ``status="skipped"``."""
    t0 = time.perf_counter()
    study = get_study(kind, config)
    params: dict[str, Any] = {}
    rows: list[dict[str, Any]] = []
    try:
        params = clean_params(study.sample(int(seed), int(person)))
        ctx = PersonContext(
            person=int(person),
            study_seed=int(seed),
            seed=seeds.sim_seed(seed, person),
            record_dir=Path(record_dir) if record_dir else None,
        )
        for raw in study.run(dict(params), ctx):
            rows.append(_row(study, person, raw, len(rows)))
    except Exception as exc:  # the person's failure is a result, not the study's end
        rows.extend(failure_rows(study, person, error_text(exc), done=len(rows)))
    return PersonResult(int(person), params, rows, time.perf_counter() - t0)


def failure_rows(study: Study, person: int, error: str, done: int = 0) -> list[dict[str, Any]]:
    """Rows for the scenarios from index ``done`` on after a failure: the first ``error``,
    the rest ``skipped``."""
    out = []
    for i, name in enumerate(study.scenarios[done:]):
        out.append(
            {
                "person": int(person),
                "scenario": name,
                "status": "error" if i == 0 else "skipped",
                "error": error if i == 0 else f"skipped after the error in {study.scenarios[done]}",
            }
        )
    return out


def error_text(exc: BaseException) -> str:
    """``Type: message (at file:line in function)`` of the innermost frame."""
    text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
    tb = traceback.extract_tb(exc.__traceback__)
    if tb:
        f = tb[-1]
        text += f" (at {Path(f.filename).name}:{f.lineno} in {f.name})"
    return text


def _row(study: Study, person: int, raw: dict[str, Any], index: int) -> dict[str, Any]:
    if index >= len(study.scenarios):
        raise RuntimeError(f"study {study.kind!r} yielded more rows than its scenarios")
    expected = study.scenarios[index]
    if raw.get("scenario") != expected:
        raise RuntimeError(
            f"study {study.kind!r} yielded scenario {raw.get('scenario')!r}, expected {expected!r}"
        )
    row: dict[str, Any] = {"person": int(person), "scenario": expected, "status": "ok", "error": ""}
    if raw.get("error"):  # a scenario that could not run, reported by the study itself
        row["status"], row["error"] = "error", str(raw["error"])
    for key, value in raw.items():
        if key in ("scenario", "error"):
            continue
        if key in RESERVED:
            raise RuntimeError(f"metric name {key!r} is reserved")
        row[key] = _number(key, value)
    return row


def _number(key: str, value: Any) -> float:
    if isinstance(value, bool):
        return float(value)
    try:
        out = float(value)
    except (TypeError, ValueError) as exc:
        raise RuntimeError(f"metric {key!r} is not a number: {value!r}") from exc
    return out if math.isfinite(out) else (math.nan if math.isnan(out) else out)


def clean_params(params: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in params.items():
        if key == "person":
            raise RuntimeError("parameter name 'person' is reserved")
        if isinstance(value, bool | str):
            out[key] = value
        elif hasattr(value, "item"):  # numpy scalar
            out[key] = value.item()
        elif isinstance(value, int | float):
            out[key] = value
        else:
            raise RuntimeError(f"parameter {key!r} must be a number, bool or str, got {value!r}")
    return out
