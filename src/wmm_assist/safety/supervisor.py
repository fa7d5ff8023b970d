"""The supervisor: a list of monitors, the latched stop and the motion limits, composed.

Per tick the skill calls :meth:`Supervisor.observe` with the tick's
:class:`~wmm_assist.safety.base.Observation` (every monitor checks it; a monitor that raises is
reported as ``monitor_error``, so nothing escapes), computes its desired command only if
:attr:`Supervisor.running`, and passes it to :meth:`Supervisor.command`, which returns the
command to send: the brake profile while stopped, else the limited command (a non-finite
desired command trips ``bad_output``; ``None`` is no demand, i.e. zero at the rate limits). Every fault goes to :attr:`Supervisor.events` as
``(t, "safety:<code>", "<monitor>: <detail>")`` and to :attr:`Supervisor.faults`; the log
columns are :meth:`Supervisor.signals`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from ..core.errors import ParameterError
from .base import Action, Monitor, MonitorFault, Observation
from .motion import MotionLimiter
from .stop import LatchedStop, StopState

#: Stable numeric codes of the faults for the log (``safety_fault`` column; 0: none).
FAULT_CODES: dict[str, int] = {
    code: i
    for i, code in enumerate(
        (
            "none",
            "malformed",
            "non_finite",
            "out_of_range",
            "stale",
            "frozen",
            "bias_drift",
            "hands_off",
            "heavy_lean",
            "push_excess",
            "pull_back",
            "side_push",
            "load_loss",
            "bad_state",
            "overspeed",
            "overaccel",
            "bad_output",
            "monitor_error",
            "tool_force",
            "force_step",
            "grip_loss",
            "torque_saturation",
            "no_sample",
            "dmp_emergency",
            "capacity",
        )
    )
}


class SafeCommand(NamedTuple):
    """The supervised command: ``velocity`` (3,), the latch ``state``, whether the base's
    protective stop is asked for (``emergency``) and the fault code that latched (or "")."""

    velocity: tuple[float, ...]
    state: StopState
    emergency: bool
    fault: str


class Supervisor:
    """Monitors + latch + limiter (module docstring).

    Parameters
    ----------
    monitors : sequence of Monitor
    limiter : MotionLimiter, optional
    latch : LatchedStop, optional
    """

    def __init__(
        self,
        monitors: Sequence[Monitor],
        limiter: MotionLimiter | None = None,
        latch: LatchedStop | None = None,
    ):
        for m in monitors:
            if not (callable(getattr(m, "check", None)) and callable(getattr(m, "reset", None))):
                raise ParameterError("monitors", m, "objects with name, reset() and check()")
        self.monitors = list(monitors)
        self.limiter = limiter or MotionLimiter()
        self.latch = latch or LatchedStop()
        self.reset()

    def reset(self) -> None:
        """Power-on: every monitor reset, nothing latched, zero command, events cleared."""
        for m in self.monitors:
            m.reset()
        self.latch.reset_all()
        self.limiter.reset()
        self.events: list[tuple[float, str, str]] = []
        self.faults: list[MonitorFault] = []
        self.fault: MonitorFault | None = None
        self._seen: set[str] = set()
        self.resets = 0

    @property
    def running(self) -> bool:
        """True when a desired command will be used (running or in the soft start)."""
        return not self.latch.stopped

    @property
    def state(self) -> StopState:
        return self.latch.state

    def observe(self, obs: Observation) -> MonitorFault | None:
        """Run every monitor on ``obs``; trip on the most severe fault. Returns it (or None)."""
        worst: MonitorFault | None = None
        for m in self.monitors:
            try:
                f = m.check(obs)
            except Exception as exc:  # a monitor must never take the loop down
                f = MonitorFault(
                    "monitor_error", getattr(m, "name", type(m).__name__), obs.t, Action.STOP,
                    f"{type(exc).__name__}: {exc}",
                )  # fmt: skip
            if f is not None and (worst is None or f.action > worst.action):
                worst = f
        if worst is not None:
            self.trip(worst)
        return worst

    def trip(self, fault: MonitorFault) -> None:
        """Latch on ``fault`` (also callable by a skill for its own faults)."""
        first = self.latch.trip(self.limiter.prev, fault.action is Action.EMERGENCY)
        if first:
            self.fault = fault
            self._seen = set()
        if fault.code not in self._seen:
            self._seen.add(fault.code)
            self.faults.append(fault)
            self.events.append(fault.as_event())

    def command(self, dt: float, desired, t: float, wheel_map=None) -> SafeCommand:
        """The command to send this tick (``desired`` is ignored while stopped)."""
        latch = self.latch
        if not latch.stopped:
            if desired is None:  # no demand this tick (e.g. reset after the skill ran): zero
                desired = (0.0, 0.0, 0.0)
            v = self.limiter.step(dt, desired, t, wheel_map)
            if v is None:
                self.trip(MonitorFault("bad_output", "supervisor", t, Action.STOP, "non-finite"))
            else:
                if latch.state is StopState.RESUMING and t >= self.limiter.soft_until:
                    latch.resumed()
                    self.events.append((t, "safety:resumed", "soft start over"))
                return SafeCommand(v, latch.state, False, "")
        v = latch.command(dt)
        self.limiter.reset(v)
        code = self.fault.code if self.fault is not None else ""
        return SafeCommand(v, latch.state, latch.emergency, code)

    def request_reset(self, t: float, source: str = "api") -> bool:
        """Explicit reset of a latched stop (refused unless at standstill and latched); the
        next commands start from zero with the soft start."""
        if not self.latch.reset():
            return False
        for m in self.monitors:
            m.reset()
        self.limiter.reset()
        self.limiter.soft_start(t)
        self.fault = None
        self.resets += 1
        self.events.append((t, "safety:reset", source))
        return True

    def signals(self) -> dict[str, float]:
        """``safety_state`` (:class:`StopState`), ``safety_fault`` (:data:`FAULT_CODES`),
        ``safety_emergency`` (0/1)."""
        code = self.fault.code if self.fault is not None and self.latch.stopped else "none"
        return {
            "safety_state": float(self.latch.state),
            "safety_fault": float(FAULT_CODES.get(code, len(FAULT_CODES))),
            "safety_emergency": 1.0 if self.latch.emergency and self.latch.stopped else 0.0,
        }


def first_fault_time(events, code: str | None = None) -> float:
    """Time of the first ``safety:`` fault event (of ``code`` if given), NaN if none."""
    for t, name, _ in events:
        if not name.startswith("safety:") or name in ("safety:reset", "safety:resumed"):
            continue
        if code is None or name == f"safety:{code}":
            return float(t)
    return math.nan
