"""Where the people run: local processes (the default) or Ray.

Both yield :class:`~.worker.PersonResult` objects as people finish, with a bounded number of
people in flight, and both run the same :func:`~.worker.run_person`, so the rows are the same.

- ``local``: a :class:`concurrent.futures.ProcessPoolExecutor` (spawned processes); ``workers=0``
  runs in this process (for debugging). A worker process that dies (a crash in native code) is
  replaced and its people are run again, up to ``max_retries`` times, then recorded as failed.
- ``ray``: remote tasks with Ray's own ``max_retries`` and back-pressure through ``ray.wait``;
  ``address`` joins an existing cluster, otherwise a local one is started on the loopback
  interface only (no dashboard, no usage reporting).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing as mp
import os
from collections.abc import Iterator, Sequence
from typing import Any

from .spec import StudyError, get_study
from .worker import PersonResult, clean_params, failure_rows, run_person

#: Thread counts pinned in the workers: one person per core, and BLAS reductions in a fixed order.
WORKER_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "RAY_USAGE_STATS_ENABLED": "0",
}

BACKENDS = ("local", "ray")


def default_workers() -> int:
    return max(
        1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    )


def run_people(
    backend: str,
    kind: str,
    config: dict[str, Any],
    seed: int,
    people: Sequence[int],
    *,
    workers: int | None = None,
    address: str | None = None,
    max_retries: int = 2,
) -> Iterator[PersonResult]:
    """Run ``people`` on ``backend``; yields each result as it arrives (any order)."""
    if backend == "local":
        yield from _local(kind, config, seed, people, workers, max_retries)
    elif backend == "ray":
        yield from _ray(kind, config, seed, people, workers, address, max_retries)
    else:
        raise StudyError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")


@contextlib.contextmanager
def _pinned_env():
    old = {k: os.environ.get(k) for k in WORKER_ENV}
    os.environ.update(WORKER_ENV)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


# -- local processes -------------------------------------------------------------------------
def _local(kind, config, seed, people, workers, max_retries) -> Iterator[PersonResult]:
    workers = default_workers() if workers is None else int(workers)
    if workers <= 0:
        for p in people:
            yield run_person(kind, config, seed, p)
        return
    with _pinned_env():  # the workers are spawned (and read the thread counts) while it runs
        yield from _pool(kind, config, seed, people, workers, max_retries)


def _pool(kind, config, seed, people, workers, max_retries) -> Iterator[PersonResult]:
    todo = sorted(people, reverse=True)  # pop() from the end = ascending person order
    attempts: dict[int, int] = {}
    limit = 2 * workers
    while todo:
        pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"))
        inflight: dict[cf.Future, int] = {}
        lost: list[int] = []
        broken = False
        try:
            while (todo or inflight) and not broken:
                while todo and len(inflight) < limit:
                    try:
                        fut = pool.submit(run_person, kind, config, seed, todo[-1])
                    except cf.process.BrokenProcessPool:
                        broken = True
                        break
                    inflight[fut] = todo.pop()
                done, _ = cf.wait(inflight, return_when=cf.FIRST_COMPLETED)
                for fut in done:
                    p = inflight.pop(fut)
                    try:
                        result = fut.result()
                    except cf.process.BrokenProcessPool:
                        broken = True
                        lost.append(p)
                        continue
                    yield result
        finally:
            pool.shutdown(wait=not broken, cancel_futures=True)
        # a worker died: the people in flight are run again in a new pool, a bounded number of times
        for p in lost + list(inflight.values()):
            attempts[p] = attempts.get(p, 0) + 1
            if attempts[p] > max_retries:
                yield _died(kind, config, seed, p, "a local worker process died")
            else:
                todo.append(p)
        todo.sort(reverse=True)


def _died(kind, config, seed, person, why: str) -> PersonResult:
    study = get_study(kind, config)
    try:
        params = clean_params(study.sample(int(seed), int(person)))
    except Exception:
        params = {}
    return PersonResult(person, params, failure_rows(study, person, f"WorkerDied: {why}"), 0.0)


# -- Ray -------------------------------------------------------------------------------------
def ray_init_local(num_cpus: int):
    """Start a local Ray cluster on the loopback interface (no dashboard, no usage stats)."""
    ray = _import_ray()
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    return ray.init(
        num_cpus=int(num_cpus),
        include_dashboard=False,
        _node_ip_address="127.0.0.1",
        log_to_driver=False,
        runtime_env={"env_vars": dict(WORKER_ENV)},
    )


def _import_ray():
    try:
        import ray
    except ModuleNotFoundError as exc:
        raise StudyError(
            "the ray backend needs Ray: pip install 'wmm-assist[ray]' (or pip install ray)"
        ) from exc
    return ray


def _ray(kind, config, seed, people, workers, address, max_retries) -> Iterator[PersonResult]:
    ray = _import_ray()
    started = False
    if not ray.is_initialized():
        if address:
            os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
            ray.init(
                address=address, log_to_driver=False, runtime_env={"env_vars": dict(WORKER_ENV)}
            )
        else:
            ray_init_local(default_workers() if workers is None else max(1, int(workers)))
        started = True
    try:
        task = ray.remote(num_cpus=1, max_retries=int(max_retries))(run_person)
        cpus = int(ray.cluster_resources().get("CPU", 1))
        limit = 2 * max(1, cpus if workers is None else min(cpus, int(workers)))
        todo = list(people)[::-1]
        inflight: dict[Any, int] = {}
        while todo or inflight:
            while todo and len(inflight) < limit:
                p = todo.pop()
                inflight[task.remote(kind, config, seed, p)] = p
            ready, _ = ray.wait(list(inflight), num_returns=1)
            for ref in ready:
                p = inflight.pop(ref)
                try:
                    yield ray.get(ref)
                except ray.exceptions.RayError as exc:  # the task failed after Ray's retries
                    yield _died(kind, config, seed, p, f"Ray task failed ({type(exc).__name__})")
    finally:
        if started:
            ray.shutdown()
