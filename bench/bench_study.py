"""Population-study benchmarks (issue 14).

- ``study_walker_people_per_min`` (unit "p/m"): people per minute of a walker study on the local
  backend with every core, end to end (worker start-up and the lab's build included) over
  ``WMM_BENCH_STUDY_PEOPLE`` people (default 8). Goal: >= 100 (1000 people in 10 minutes).
- ``study_ray_scaling`` (unit "p/m"): people per minute on a local Ray cluster of 2 CPUs; the
  peer is the same on 1 CPU, so ``ratio`` is the scaling 2 workers vs 1 (goal >= 1.8). Each
  cluster is started, warmed up (each worker builds its lab once) and only then timed.

Seeds: 3000 (neither the evaluation seed nor a tuning seed; speed does not depend on it much).
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from harness import Case
from wmm_assist.study import run_study

SEED = 3000
PEOPLE = int(os.environ.get("WMM_BENCH_STUDY_PEOPLE", "8"))


def _rate(backend: str, n: int, workers: int | None) -> float:
    with tempfile.TemporaryDirectory(prefix="wmm_bench_study_") as tmp:
        t0 = time.perf_counter()
        run_study("walker", n, SEED, Path(tmp) / "s", backend=backend, workers=workers,
                  progress=False, report=False, flush_seconds=1e9)  # fmt: skip
        return 60.0 * n / (time.perf_counter() - t0)


def _local() -> list[float]:
    return [_rate("local", PEOPLE, None)]


def _ray_rate(cpus: int) -> list[float]:
    import ray

    from wmm_assist.study.backends import ray_init_local

    ray_init_local(num_cpus=cpus)
    try:
        with tempfile.TemporaryDirectory(prefix="wmm_bench_warm_") as tmp:
            # warm-up: one person per worker, so every worker process has built its lab
            run_study("walker", cpus, SEED + 1, Path(tmp) / "w", backend="ray", progress=False,
                      report=False)  # fmt: skip
        return [_rate("ray", PEOPLE, None)]
    finally:
        ray.shutdown()


def cases() -> list[Case]:
    out = [Case("study_walker_people_per_min", fn=lambda: None, unit="p/m", measure=_local)]
    try:
        import ray  # noqa: F401
    except ModuleNotFoundError:
        return out
    out.append(
        Case(
            "study_ray_scaling",
            fn=lambda: None,
            unit="p/m",
            measure=lambda: _ray_rate(2),
            peer="ray, 1 worker (ratio = scaling)",
            peer_measure=lambda: _ray_rate(1),
        )
    )
    return out
