"""Timing harness shared by the benchmark modules in bench/.

A benchmark module defines ``cases() -> list[Case]``. Each case times ``fn`` and, where a peer
library does the same job, ``peer_fn`` in the same run; the ratio is ours / peer.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass
class Case:
    name: str
    fn: Callable[[], object]
    unit: str = "us"
    peer: str | None = None
    peer_fn: Callable[[], object] | None = None
    repeats: int = 2000
    # a case measuring something other than time returns the value itself (e.g. real-time factor)
    measure: Callable[[], list[float]] | None = None
    # ... and its peer likewise
    peer_measure: Callable[[], list[float]] | None = None


def time_us(fn: Callable[[], object], repeats: int, warmup: int = 20) -> np.ndarray:
    """Per-call wall times in microseconds, ``repeats`` samples after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    clock = time.perf_counter
    for i in range(repeats):
        t0 = clock()
        fn()
        out[i] = (clock() - t0) * 1e6
    return out


def run_case(case: Case) -> dict:
    if case.measure is not None:
        samples = np.asarray(case.measure(), dtype=float)
    else:
        samples = time_us(case.fn, case.repeats)
    row = {
        "name": case.name,
        "unit": case.unit,
        "median": float(np.median(samples)),
        "p99": float(np.percentile(samples, 99)),
    }
    if case.peer_measure is not None:
        peer = np.asarray(case.peer_measure(), dtype=float)
        row["peer"] = case.peer
        row["peer_median"] = float(np.median(peer))
        row["ratio"] = row["median"] / row["peer_median"]
    elif case.peer_fn is not None:
        peer = time_us(case.peer_fn, max(case.repeats // 4, 50))
        row["peer"] = case.peer
        row["peer_median"] = float(np.median(peer))
        row["ratio"] = row["median"] / row["peer_median"]
    return row
