"""The real-time loop's timing on this machine: deadline jitter of ``run_realtime`` at 100 Hz and
1 kHz, driving a robot whose read and send cost nothing, with a zero-command controller.

This is what the machine and the loop add on their own (the controllers' costs are in
``bench_ticks``). No peer: ros2_control's loop is C++ in another process, not comparable in one run.
Issue 17 aims at a jitter p99 <= 2 ms at 100 Hz; the figures depend on the machine's load.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from harness import Case
from wmm_assist.core.types import Command, RobotState
from wmm_assist.io.recording_files import load_recording
from wmm_assist.runtime import run_realtime


class _Robot:
    def __init__(self):
        self._state = RobotState(
            0.0, np.zeros(10), np.zeros(10), np.zeros(4), np.zeros(7), None, None,
            np.eye(3), np.zeros(3), np.eye(3), np.zeros(6),
        )  # fmt: skip

    @property
    def t(self) -> float:
        return time.perf_counter()

    def read(self) -> RobotState:
        self._state.t = time.perf_counter()
        return self._state

    def send(self, command: Command) -> None:
        pass


class _Zero:
    def step(self, dt, state):
        return Command()


def _jitter(rate_hz: float, seconds: float, spin_s: float = 0.0):
    """Per-tick lateness (ms) behind each deadline, from the loop's own log column."""

    def measure() -> list[float]:
        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "log.parquet"
            run_realtime(
                _Robot(), _Zero(), rate_hz, seconds, path, handle_signals=False, hold_s=0.0,
                max_consecutive_misses=10**6, spin_s=spin_s, message=None,
            )  # fmt: skip
            jitter = load_recording(path)["rt_jitter_s"]
        return list(np.asarray(jitter)[np.isfinite(jitter)] * 1e3)

    return measure


def cases() -> list[Case]:
    return [
        Case("realtime_jitter_100hz_ms", None, unit="ms", measure=_jitter(100.0, 5.0)),
        Case("realtime_jitter_1khz_ms", None, unit="ms", measure=_jitter(1000.0, 3.0, 2e-4)),
    ]
