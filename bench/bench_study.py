"""Population-study benchmarks (issue 14).

- ``study_walker_people_per_min`` (unit "p/m"): people per minute of a walker study on the local
  backend with every core, end to end (worker start-up and the lab's build included) over
  ``WMM_BENCH_STUDY_PEOPLE`` people (default 8). Goal: >= 100 (1000 people in 10 minutes).
- ``study_ray_scaling`` (unit "p/m"): people per minute on a local Ray cluster of 2 CPUs; the
  peer is the same on 1 CPU, so ``ratio`` is the scaling 2 workers vs 1 (goal >= 1.8), the
  ratio of the medians of ``WMM_BENCH_RAY_ROUNDS`` (default 3) alternating rounds (2 CPUs, then
  1, repeated: this VM's speed drifts by 10-20 % over minutes, and one sample of each measured
  that drift as much as the scaling). Each cluster is started, warmed up (two people per
  worker) and only then timed.
- ``study_physics_ceiling`` (unit "p/m"): the people per minute this machine's cores could reach
  if the people, the controllers, the recording and the metrics cost nothing: every core stepping
  only MuJoCo, for as long as ``mj_step`` takes in a real person's run (every scenario, timed
  inside ``run_person``). The peer is the whole per-person loop of the same runs on the same
  cores, so ``ratio`` is how far the Python around the physics sits below that ceiling. A goal
  above the ceiling cannot be met at this physics timestep whatever the Python costs.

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
RAY_ROUNDS = int(os.environ.get("WMM_BENCH_RAY_ROUNDS", "3"))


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
            # warm-up: two people per worker, so every worker process has built its lab and
            # settled (with one each, the first timed people ran about 2 s slower)
            run_study("walker", 2 * cpus, SEED + 1, Path(tmp) / "w", backend="ray",
                      progress=False, report=False)  # fmt: skip
        return [_rate("ray", PEOPLE, None)]
    finally:
        ray.shutdown()


_CEILING_PEOPLE = 4


def _physics_seconds() -> tuple[list[float], list[float]]:
    """Per person (``_CEILING_PEOPLE`` of them, in this process): the seconds spent in
    ``mujoco.mj_step`` and the seconds of the whole ``run_person``."""
    import mujoco

    from wmm_assist.study.worker import run_person

    run_person("walker", {}, SEED + 1, 0)  # the lab is built before anything is timed
    step, spent = mujoco.mj_step, [0.0]

    def timed_step(*args, **kwargs):
        t0 = time.perf_counter()
        step(*args, **kwargs)
        spent[0] += time.perf_counter() - t0

    physics, whole = [], []
    mujoco.mj_step = timed_step
    try:
        for p in range(_CEILING_PEOPLE):
            spent[0] = 0.0
            whole.append(run_person("walker", {}, SEED, p).seconds)
            physics.append(spent[0])
    finally:
        mujoco.mj_step = step
    return physics, whole


def _ceiling_cases() -> list[Case]:
    from wmm_assist.study.backends import default_workers

    cores = default_workers()
    cache: dict[str, tuple[list[float], list[float]]] = {}

    def per_min(which: int) -> list[float]:
        if "runs" not in cache:
            cache["runs"] = _physics_seconds()
        return [60.0 * cores / s for s in cache["runs"][which]]

    return [
        _per_min_case(
            "study_physics_ceiling", lambda: per_min(0),
            "the whole loop, same runs (ratio = headroom)", lambda: per_min(1),
        )
    ]  # fmt: skip


def _per_min_case(name: str, measure, peer: str, peer_measure) -> Case:
    """A people-per-minute case measured against a peer in the same run."""
    return Case(name, fn=lambda: None, unit="p/m", measure=measure, peer=peer,
                peer_measure=peer_measure)  # fmt: skip


def cases() -> list[Case]:
    out = [Case("study_walker_people_per_min", fn=lambda: None, unit="p/m", measure=_local)]
    out += _ceiling_cases()
    try:
        import ray  # noqa: F401
    except ModuleNotFoundError:
        return out
    rounds: dict[int, list[float]] = {}

    def ray_rates(cpus: int) -> list[float]:
        if not rounds:  # 2 CPUs, 1 CPU, 2, 1, ...: this VM's speed drifts over minutes
            for _ in range(RAY_ROUNDS):
                for c in (2, 1):
                    rounds.setdefault(c, []).extend(_ray_rate(c))
        return rounds[cpus]

    out.append(
        _per_min_case(
            "study_ray_scaling", lambda: ray_rates(2),
            "ray, 1 worker (ratio = scaling)", lambda: ray_rates(1),
        )
    )  # fmt: skip
    return out
