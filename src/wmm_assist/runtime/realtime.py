"""The fixed-rate control loop for real hardware (and any :class:`~wmm_assist.core.types.Robot`).

:func:`run_realtime` runs :class:`~wmm_assist.runtime.tick.Tick` at ``rate_hz`` on a
``time.perf_counter`` schedule without drift: tick ``k`` is due at ``start + k * period``, never
at "previous wake-up + period".

Timing terms (all in s): a tick's **jitter** is how late it started against its due time; its
**deadline** is the next tick's due time, and a tick that ends after it is a **missed
deadline** (an event ``runtime:deadline_miss``). When the loop falls so far behind that whole
periods passed, those ticks are skipped (never run in a burst) and each counts as a miss.
``max_consecutive_misses`` misses in a row stop the robot (reason ``deadline_misses``).

Ending: after ``duration``, when ``stop_when(state)`` is true, on repeated misses, or on
SIGINT/SIGTERM (handlers installed while the loop runs in the main thread, the previous ones
restored after). ``duration``/``stop_when`` end with one zero command (normal deceleration);
every other end sends a zero command with ``emergency=True`` and holds it (re-sent every period,
so a robot-side watchdog stays fed) for ``hold_s``; an exception escaping the loop (not the
controller's: the tick catches those) sends the emergency zero command and is re-raised. Then
the log is closed and one line is printed. A second signal cuts the hold short.

Lock step (``next_state``, a robot in simulated time such as ROS 2's ``use_sim_time``): no
schedule; tick ``k`` starts when ``next_state()`` reports a new state (it waits, bounded, on the
wall clock), so the loop answers every state once, whatever the wall time it takes. A tick's
"jitter" is then the wall time it waited for its state (the round trip through the simulator),
its deadline is not judged; a ``next_state()`` that runs out (False) runs no tick and counts as
a missed deadline (event ``runtime:no_state``), so ``max_consecutive_misses`` of them in a row
stop the robot as above. ``duration`` counts ticks (``duration * rate_hz`` of them).

Log rows (with ``log=PATH``): :data:`~wmm_assist.runtime.columns.ROBOT_COLUMNS` from the state
read at the tick and the command sent from it, the controller's ``signals()`` as ``ctrl_<key>``,
and ``rt_jitter_s``, ``rt_exec_s`` (the tick's own run time) and ``rt_missed`` (0/1).
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from array import array
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.types import Controller, Robot, RobotState
from ..core.validation import in_range, nonnegative, positive, positive_int
from .columns import ROBOT_COLUMNS, robot_values
from .log import StreamingLog
from .tick import Tick, stop_command

RT_COLUMNS = ("rt_jitter_s", "rt_exec_s", "rt_missed")
EXIT_CODES = {"duration": 0, "stop_when": 0, "deadline_misses": 3, "SIGINT": 130, "SIGTERM": 143}


@dataclass
class RealtimeSummary:
    """What a run did. Jitter and run-time figures in s over the ticks that ran."""

    ticks: int
    misses: int
    skipped: int
    max_consecutive_misses: int
    jitter_p50: float
    jitter_p99: float
    jitter_max: float
    exec_p50: float
    exec_p99: float
    exec_max: float
    reason: str
    exit_code: int
    message: str
    faults: dict[str, int] = field(default_factory=dict)
    events: list[tuple[float, str, str]] = field(default_factory=list)
    log_path: Path | None = None

    def as_dict(self) -> dict[str, Any]:
        out = {k: v for k, v in self.__dict__.items() if k not in ("events", "log_path")}
        out["log_path"] = str(self.log_path) if self.log_path else None
        return out


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def run_realtime(
    robot: Robot,
    controller: Controller,
    rate_hz: float = 100.0,
    duration: float | None = None,
    log: str | Path | None = None,
    *,
    max_consecutive_misses: int = 10,
    hold_s: float = 0.5,
    stop_when: Callable[[RobotState], bool] | None = None,
    metadata: Mapping[str, Any] | None = None,
    flush_interval_s: float = 1.0,
    overwrite_log: bool = False,
    handle_signals: bool = True,
    reset_controller: bool = True,
    spin_s: float = 0.0,
    next_state: Callable[[], bool] | None = None,
    clock: Callable[[], float] = time.perf_counter,
    sleep: Callable[[float], None] = time.sleep,
    message: Callable[[str], None] | None = _stderr,
) -> RealtimeSummary:
    """Drive ``robot`` with ``controller`` at ``rate_hz`` (in [1, 5000] Hz) for ``duration`` s
    (None: until stopped), logging to ``log`` (a ``.parquet`` path, streamed while running).

    ``max_consecutive_misses`` (>= 1) missed deadlines in a row stop the robot; ``hold_s`` (s,
    >= 0) is how long the final zero command is held; ``spin_s`` (s, >= 0) ends each sleep that
    much early and busy-waits the rest (for 1 kHz on a kernel with coarse sleeps; it costs a
    core). ``next_state``: lock step (see the module docstring). ``clock`` and ``sleep`` are injectable (tests use a simulated clock). Returns a
    :class:`RealtimeSummary`; ``summary.exit_code`` is 0, 3 (misses), 130 (SIGINT), 143 (SIGTERM).
    """
    rate_hz = in_range("rate_hz", rate_hz, 1.0, 5000.0)
    period = 1.0 / rate_hz
    n_max = None if duration is None else max(1, round(positive("duration", duration) * rate_hz))
    n_miss_stop = positive_int("max_consecutive_misses", max_consecutive_misses)
    hold_s = nonnegative("hold_s", hold_s)
    spin_s = nonnegative("spin_s", spin_s)
    if reset_controller and hasattr(controller, "reset"):
        controller.reset()
    tick = Tick(robot, controller, period)
    signals = getattr(controller, "signals", None)
    loop_events: list[tuple[float, str, str]] = []
    stream: StreamingLog | None = None
    ctrl_keys: list[str] = []  # the controller's signal keys before the first tick
    jitter, execs = array("d"), array("d")
    requested: list[str] = []  # signal names, set by the handlers
    seen = {"tick": 0, "ctrl": 0, "loop": 0}
    misses = skipped = consecutive = worst = 0
    reason = "duration"
    k = 0
    if log is not None:  # opened before the first tick, so that opening it is not timed
        try:
            ctrl_keys = list(signals()) if signals is not None else []
        except Exception:  # no signals before the first step: log the robot's columns
            ctrl_keys = []
        stream = StreamingLog(
            log,
            [*ROBOT_COLUMNS, *(f"ctrl_{key}" for key in ctrl_keys), *RT_COLUMNS],
            metadata={"source": "runtime", "rate_hz": rate_hz, **dict(metadata or {})},
            flush_interval_s=flush_interval_s,
            clock=clock,
            overwrite=overwrite_log,
        )
    restore = _install_handlers(requested) if handle_signals else {}
    t0 = clock()

    def drain() -> None:  # new events of the tick, the controller and the loop into the log
        for key, evs in (
            ("tick", tick.events),
            ("ctrl", getattr(controller, "events", ())),
            ("loop", loop_events),
        ):
            n = len(evs)
            if n < seen[key]:  # the list was replaced (a controller reset)
                seen[key] = 0
            if n > seen[key]:
                if stream is not None:
                    stream.add_events(evs[seen[key] :])
                seen[key] = n

    def row(state, cmd, ctrl, jit, ex, missed) -> list[float]:
        values = robot_values(state, cmd)
        if ctrl_keys:
            if list(ctrl) == ctrl_keys:
                values += map(float, ctrl.values())
            else:  # keys changed: the first keys' columns, NaN where missing
                values += [float(ctrl.get(n, np.nan)) for n in ctrl_keys]
        values += (jit, ex, missed)
        return values

    try:
        while n_max is None or k < n_max:
            if requested:
                reason = requested[0]
                break
            if next_state is None:
                due = t0 + k * period
                _wait(due, clock, sleep, spin_s)
            else:  # lock step: the tick starts when its state is there
                due = clock()
                if not next_state():
                    misses += 1
                    consecutive += 1
                    worst = max(worst, consecutive)
                    loop_events.append(
                        (_t(None, robot), "runtime:no_state", f"no new state for tick {k}")
                    )
                    if consecutive >= n_miss_stop:
                        reason = "deadline_misses"
                        loop_events.append(
                            (_t(None, robot), "runtime:stop", f"{consecutive} ticks without state")
                        )
                        break
                    continue
            start = clock()
            state, cmd = tick.run_once()
            ctrl = _signals(signals) if state is not None else {}
            end = clock()
            late = start - due
            missed = next_state is None and end > due + period
            jitter.append(late)
            execs.append(end - start)
            if missed:
                misses += 1
                consecutive += 1
                loop_events.append(
                    (
                        _t(state, robot),
                        "runtime:deadline_miss",
                        f"tick {k} ended {end - due - period:.6f} s late",
                    )
                )
            else:
                consecutive = 0
            if state is not None:
                if stream is not None:
                    drain()
                    stream.append(row(state, cmd, ctrl, late, end - start, float(missed)))
            k += 1
            # behind by whole periods: skip those ticks (each a miss), never run a burst
            now = clock()
            if next_state is None and now > t0 + (k + 1) * period:
                j = int((now - t0) / period)
                n_skip = j - k
                if n_skip > 0:
                    skipped += n_skip
                    misses += n_skip
                    consecutive += n_skip
                    loop_events.append(
                        (_t(state, robot), "runtime:deadline_skipped", f"{n_skip} ticks skipped")
                    )
                    k = j
            worst = max(worst, consecutive)
            if consecutive >= n_miss_stop:
                reason = "deadline_misses"
                loop_events.append(
                    (
                        _t(state, robot),
                        "runtime:stop",
                        f"{consecutive} consecutive missed deadlines",
                    )
                )
                break
            if stop_when is not None and state is not None and stop_when(state):
                reason = "stop_when"
                break
        if reason in ("duration", "stop_when"):
            _safe_zero(robot, emergency=False)  # a normal end: a controlled stop
        else:
            _hold_zero(robot, t0, k, period, hold_s, clock, sleep, spin_s, requested)
    except BaseException:
        _safe_zero(robot)
        raise
    finally:
        for sig, handler in restore.items():
            signal.signal(sig, handler)
        events = sorted(
            [*tick.events, *getattr(controller, "events", ()), *loop_events], key=lambda e: e[0]
        )
        log_path = None
        if stream is not None:
            drain()
            stream.close(metadata={"runtime": {"reason": reason, "ticks": len(jitter)}})
            log_path = stream.path
    jit = np.frombuffer(jitter, dtype=float) if len(jitter) else np.zeros(1)
    ex = np.frombuffer(execs, dtype=float) if len(execs) else np.zeros(1)
    line = (
        f"runtime: {reason} after {len(jitter)} ticks at {rate_hz:g} Hz "
        f"({misses} missed deadlines, jitter p99 {np.percentile(jit, 99) * 1e3:.3f} ms)"
    )
    if reason not in ("duration", "stop_when"):
        line += f"; zero command held {hold_s:g} s"
    if log_path is not None:
        line += f"; log {log_path}"
    if message is not None:
        message(line)
    return RealtimeSummary(
        ticks=len(jitter),
        misses=misses,
        skipped=skipped,
        max_consecutive_misses=worst,
        jitter_p50=float(np.percentile(jit, 50)),
        jitter_p99=float(np.percentile(jit, 99)),
        jitter_max=float(jit.max()),
        exec_p50=float(np.percentile(ex, 50)),
        exec_p99=float(np.percentile(ex, 99)),
        exec_max=float(ex.max()),
        reason=reason,
        exit_code=EXIT_CODES[reason],
        message=line,
        faults=dict(tick.fault_counts),
        events=events,
        log_path=log_path,
    )


def _signals(signals) -> dict:
    if signals is None:
        return {}
    try:
        return signals()
    except Exception:  # a log column is not worth stopping the robot for
        return {}


def _wait(due: float, clock, sleep, spin_s: float) -> None:
    """Sleep until ``due`` on ``clock`` (the last ``spin_s`` busy-waited)."""
    remaining = due - clock()
    if remaining > spin_s:
        sleep(remaining - spin_s)
    if spin_s > 0.0:
        while clock() < due:
            pass


def _hold_zero(robot, t0, k, period, hold_s, clock, sleep, spin_s, requested) -> None:
    """Send a zero command every period for ``hold_s`` (a new signal cuts it short)."""
    n_signals = len(requested)
    end = clock() + hold_s
    while True:
        _safe_zero(robot)
        if clock() >= end or len(requested) > n_signals:
            return
        k = max(k + 1, int((clock() - t0) / period) + 1)
        _wait(t0 + k * period, clock, sleep, spin_s)


def _safe_zero(robot, emergency: bool = True) -> None:
    try:
        robot.send(stop_command(emergency))
    except Exception:
        pass  # the robot-side watchdog is the last line


def _t(state, robot) -> float:
    if state is not None:
        return float(state.t)
    try:
        return float(robot.t)
    except Exception:
        return 0.0


def _install_handlers(requested: list[str]) -> dict:
    """SIGINT/SIGTERM -> append the signal's name to ``requested``; returns the old handlers."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    old = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        old[sig] = signal.getsignal(sig)
        signal.signal(sig, lambda signum, frame: requested.append(signal.Signals(signum).name))
    return old
