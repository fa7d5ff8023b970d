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


def _ceiling_rates() -> tuple[list[float], list[float]]:
    """People per minute on every core: physics alone, and the whole loop (same runs)."""
    from wmm_assist.study.backends import default_workers

    cores = default_workers()
    return tuple([60.0 * cores / s for s in runs] for runs in _physics_seconds())


def _ray_rounds() -> tuple[list[float], list[float]]:
    """People per minute with 2 CPUs and with 1, alternating: this VM's speed drifts over
    minutes, so each configuration is sampled between samples of the other."""
    two, one = [], []
    for _ in range(RAY_ROUNDS):
        two += _ray_rate(2)
        one += _ray_rate(1)
    return two, one


def _paired_case(name: str, peer: str, measure_both) -> Case:
    """A people-per-minute case whose value and peer come from one call of ``measure_both``
    (``-> (ours, peer)``), made once, when the harness first asks."""
    done: list[tuple[list[float], list[float]]] = []

    def side(i: int) -> list[float]:
        if not done:
            done.append(measure_both())
        return done[0][i]

    return Case(name, fn=lambda: None, unit="p/m", measure=lambda: side(0), peer=peer,
                peer_measure=lambda: side(1))  # fmt: skip


def cases() -> list[Case]:
    out = [Case("study_walker_people_per_min", fn=lambda: None, unit="p/m", measure=_local)]
    out.append(
        _paired_case(
            "study_physics_ceiling", "the whole loop, same runs (ratio = headroom)", _ceiling_rates
        )
    )
    try:
        import ray  # noqa: F401
    except ModuleNotFoundError:
        return out
    out.append(_paired_case("study_ray_scaling", "ray, 1 worker (ratio = scaling)", _ray_rounds))
    return out
