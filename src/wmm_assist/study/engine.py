"""``run_study``: draw N people, run their scenarios on a backend, and write the study's files.

Output directory::

    study.json        what was run (kind, seed, config, N), to check a --resume against
    parts/            one Parquet file per finished person (written as each finishes)
    people.parquet    one row per person: the parameters drawn from the prior
    results.parquet   one row per person and scenario: status, error text, every metric
    summary.json      per-metric statistics, the goals checked, n_people, seconds, backend
    report.md/.html   distributions with goal lines, the worst people, the summary table
    worst/            the worst people's recordings (Parquet) and figures (PNG)

``people.parquet`` and ``results.parquet`` are rewritten from the parts every ``flush_seconds``
and at the end, so they grow while the study runs; a killed study loses at most the people in
flight, and ``resume=True`` runs only the people without a part. Same kind, seed and config ->
same files, on any backend, interrupted or not (only the timings in summary.json differ).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq

from ..core.errors import ParameterError
from . import seeds, store
from .backends import BACKENDS, default_workers, run_people
from .progress import StudyProgress
from .spec import KINDS, StudyError, get_study
from .summary import json_safe, summarize
from .worker import PersonResult

FORMAT = "wmm-assist-study"
VERSION = 1


def run_study(
    kind: str,
    n_people: int,
    seed: int = seeds.DEFAULT_SEED,
    out_dir: str | Path = "study",
    backend: str = "local",
    address: str | None = None,
    resume: bool = False,
    workers: int | None = None,
    progress: bool | Callable[[int, int, int], None] = True,
    *,
    config: dict[str, Any] | None = None,
    flush_seconds: float = 5.0,
    report: bool = True,
    n_worst: int = 5,
    max_retries: int = 2,
) -> dict[str, Any]:
    """Run study ``kind`` on people ``0 .. n_people-1`` of seed ``seed``; returns the summary.

    Parameters
    ----------
    kind : {"walker", "comanip", "synthetic"}
    n_people : int >= 1
    seed : int >= 0
        The population's seed; seeds in :data:`~.seeds.TUNING_SEEDS` are for tuning only.
    out_dir : path
        A new (or empty) directory; an existing study's directory with ``resume=True``.
    backend : {"local", "ray"}
    address : str, optional
        A Ray cluster to join (``ray`` backend); without it a local cluster is started.
    workers : int, optional
        Processes (local) or CPUs of the local Ray cluster; default: the usable cores.
        ``0`` runs the people in this process (local backend).
    progress : bool or callable(done, total, failed)
        A rich progress bar (True), a callback, or nothing (False).
    config : dict, optional
        The study's settings (prior ranges, scenario durations...), see the study's module.
    """
    if kind not in KINDS:
        raise ParameterError("kind", kind, f"one of {', '.join(KINDS)}")
    if backend not in BACKENDS:
        raise ParameterError("backend", backend, f"one of {', '.join(BACKENDS)}")
    if isinstance(n_people, bool) or not isinstance(n_people, int) or n_people < 1:
        raise ParameterError("n_people", n_people, "an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError("seed", seed, "an integer >= 0")
    if isinstance(n_worst, bool) or not isinstance(n_worst, int) or n_worst < 0:
        raise ParameterError("n_worst", n_worst, "an integer >= 0")
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 0
    ):
        raise ParameterError("workers", workers, "an integer >= 0 (0: in this process)")
    if address is not None and backend != "ray":
        raise ParameterError("address", address, "only with backend='ray'")
    config = json.loads(json.dumps(dict(config or {})))
    t0 = time.perf_counter()
    study = get_study(kind, config)
    out_dir = Path(out_dir)
    manifest = {
        "format": FORMAT,
        "version": VERSION,
        "kind": kind,
        "seed": seed,
        "config": config,
        "n_people": n_people,
        "population": seeds.population(seed),
        "backend": backend,
    }
    done = {
        p: r for p, r in store.open_study_dir(out_dir, manifest, resume).items() if p < n_people
    }
    todo = [p for p in range(n_people) if p not in done]
    n_before = len(done)
    last_flush = time.perf_counter()
    label = f"{kind} study, seed {seed}"
    with StudyProgress(progress, label, n_people) as bar:
        bar.start_at(len(done), _n_failed(done))
        for result in run_people(
            backend,
            kind,
            config,
            seed,
            todo,
            workers=workers,
            address=address,
            max_retries=max_retries,
        ):
            result = _normalised(result)
            store.write_part(out_dir, result)
            done[result.person] = result
            bar.update(len(done), _n_failed(done))
            if time.perf_counter() - last_flush >= flush_seconds:
                store.compact(out_dir, done, study.scenarios)
                last_flush = time.perf_counter()
    store.compact(out_dir, done, study.scenarios)
    wall = time.perf_counter() - t0
    manifest["seconds_total"] = float(manifest.pop("seconds_before", 0.0)) + wall
    store.write_json(out_dir / store.MANIFEST, manifest)
    results = pq.read_table(out_dir / store.RESULTS)
    person_s = sorted(r.seconds for r in done.values())
    summary = summarize(
        results,
        study.goals,
        {
            "kind": kind,
            "seed": seed,
            "population": seeds.population(seed),
            "seconds": manifest["seconds_total"],
            "seconds_this_run": wall,
            "people_this_run": len(done) - n_before,
            "people_per_min": 60.0 * (len(done) - n_before) / wall if wall > 0 else None,
            "person_seconds_median": person_s[len(person_s) // 2] if person_s else None,
            "backend": backend,
            "workers": workers if workers is not None else default_workers(),
            "config": config,
        },
    )
    store.write_json(out_dir / "summary.json", json_safe(summary))
    if report:
        from .report import write_report

        write_report(out_dir, study, config, seed, summary, n_worst=n_worst)
    return summary


def _n_failed(done: dict[int, PersonResult]) -> int:
    return sum(r.failed for r in done.values())


def _normalised(result: PersonResult) -> PersonResult:
    """The result as it reads back from its part file (so resumed and fresh runs agree)."""
    rows = store.rows_table(result.rows).to_pylist()
    params = json.loads(json.dumps(result.params))
    return PersonResult(result.person, params, rows, result.seconds)


def load_study(out_dir: str | Path) -> dict[str, Any]:
    """The manifest of the study in ``out_dir`` (raises :class:`StudyError` if there is none)."""
    path = Path(out_dir) / store.MANIFEST
    if not path.is_file():
        raise StudyError(f"{out_dir} holds no study ({store.MANIFEST} missing)")
    return json.loads(path.read_text())
