"""A study's files: the manifest, one Parquet part per finished person, and the compacted
``people.parquet`` / ``results.parquet``.

Every write is atomic (a temporary file renamed over the target), so a study killed at any
moment leaves only complete parts; ``parts/`` is the record of what is done, and the compacted
files are rebuilt from it. Rows are sorted by person, then by the study's scenario order, and
columns are ordered by first appearance in that order: the files depend only on which people are
done, not on the order in which they finished.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from .spec import RESERVED, StudyError
from .worker import PersonResult

MANIFEST = "study.json"
PARTS = "parts"
PEOPLE = "people.parquet"
RESULTS = "results.parquet"
_META = b"wmm_study"
_MATCH_KEYS = ("kind", "seed", "config")


def part_path(out_dir: Path, person: int) -> Path:
    return Path(out_dir) / PARTS / f"person_{int(person):07d}.parquet"


def atomic_write(path: Path, write) -> None:
    """Call ``write(tmp_path)`` then rename the temporary file onto ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o644)  # mkstemp's 0600 would make the study's files private
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: Path, data: dict) -> None:
    atomic_write(path, lambda p: p.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n"))


# -- manifest --------------------------------------------------------------------------------
def open_study_dir(
    out_dir: Path, manifest: dict[str, Any], resume: bool
) -> dict[int, PersonResult]:
    """Create ``out_dir`` or, on resume, check it belongs to the same study and load its parts.

    Raises :class:`StudyError` for an existing study without ``resume`` or a mismatching one.
    """
    out_dir = Path(out_dir)
    path = out_dir / MANIFEST
    if path.exists():
        old = json.loads(path.read_text())
        if not resume:
            raise StudyError(
                f"{out_dir} holds a study already ({old.get('kind')}, seed {old.get('seed')}); "
                "pass --resume to continue it or choose another --out"
            )
        for key in _MATCH_KEYS:
            if old.get(key) != manifest.get(key):
                raise StudyError(
                    f"cannot resume {out_dir}: its {key} is {old.get(key)!r}, "
                    f"this run's is {manifest.get(key)!r}"
                )
        manifest["seconds_before"] = float(old.get("seconds_total", 0.0))
    elif out_dir.exists() and any(out_dir.iterdir()) and not resume:
        raise StudyError(f"{out_dir} exists and is not empty; choose another --out")
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / PARTS).mkdir(exist_ok=True)
    for stale in (out_dir / PARTS).glob(".*.tmp"):
        stale.unlink()
    write_json(path, manifest)
    return load_parts(out_dir) if resume else {}


# -- parts -----------------------------------------------------------------------------------
def write_part(out_dir: Path, result: PersonResult) -> None:
    """Save one person's rows and parameters (atomically)."""
    table = rows_table(result.rows)
    meta = {"person": result.person, "params": result.params, "seconds": result.seconds}
    table = table.replace_schema_metadata({_META: json.dumps(meta).encode()})
    atomic_write(part_path(out_dir, result.person), lambda p: pq.write_table(table, p))


def load_parts(out_dir: Path) -> dict[int, PersonResult]:
    """Every complete part in ``out_dir/parts`` (an unreadable one is dropped: rerun it)."""
    out: dict[int, PersonResult] = {}
    for path in sorted((Path(out_dir) / PARTS).glob("person_*.parquet")):
        try:
            table = pq.read_table(path)
            meta = json.loads(table.schema.metadata[_META])
        except Exception:
            path.unlink()
            continue
        rows = [_clean_row(r) for r in table.to_pylist()]
        out[int(meta["person"])] = PersonResult(
            int(meta["person"]), meta["params"], rows, float(meta["seconds"])
        )
    return out


def _clean_row(row: dict[str, Any]) -> dict[str, Any]:
    return {k: (math.nan if v is None and k not in RESERVED else v) for k, v in row.items()}


# -- tables ----------------------------------------------------------------------------------
def rows_table(rows: Sequence[dict[str, Any]]) -> pa.Table:
    """Rows -> a table: ``person`` int64, ``scenario``/``status``/``error`` strings, every other
    key float64 (NaN where a row lacks it), in order of first appearance."""
    names = _ordered_keys(rows, RESERVED)
    cols: dict[str, pa.Array] = {
        "person": pa.array([int(r["person"]) for r in rows], pa.int64()),
        "scenario": pa.array([str(r["scenario"]) for r in rows], pa.string()),
        "status": pa.array([str(r["status"]) for r in rows], pa.string()),
        "error": pa.array([str(r.get("error", "")) for r in rows], pa.string()),
    }
    for name in names:
        cols[name] = pa.array([float(r.get(name, math.nan)) for r in rows], pa.float64())
    return pa.table(cols)


def people_table(results: Iterable[PersonResult]) -> pa.Table:
    """One row per person: ``person`` then the parameters (numbers float64/int64, bool, str)."""
    results = list(results)
    names = _ordered_keys([r.params for r in results], ())
    cols: dict[str, pa.Array] = {"person": pa.array([r.person for r in results], pa.int64())}
    for name in names:
        values = [r.params.get(name) for r in results]
        cols[name] = _param_array(name, values)
    return pa.table(cols)


def _param_array(name: str, values: list[Any]) -> pa.Array:
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return pa.array(values, pa.bool_())
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.array(values, pa.int64())
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        return pa.array([math.nan if v is None else float(v) for v in values], pa.float64())
    return pa.array([None if v is None else str(v) for v in values], pa.string())


def _ordered_keys(dicts: Iterable[dict[str, Any]], skip: Sequence[str]) -> list[str]:
    seen: dict[str, None] = {}
    for d in dicts:
        for k in d:
            if k not in skip and k not in seen:
                seen[k] = None
    return list(seen)


def compact(out_dir: Path, done: dict[int, PersonResult], scenarios: Sequence[str]) -> None:
    """Write ``people.parquet`` and ``results.parquet`` from the finished people (atomically)."""
    order = {name: i for i, name in enumerate(scenarios)}
    people = [done[p] for p in sorted(done)]
    rows = [
        row
        for r in people
        for row in sorted(r.rows, key=lambda row: order.get(row["scenario"], len(order)))
    ]
    results = rows_table(rows)
    pt = people_table(people)
    atomic_write(Path(out_dir) / RESULTS, lambda p: pq.write_table(results, p))
    atomic_write(Path(out_dir) / PEOPLE, lambda p: pq.write_table(pt, p))
