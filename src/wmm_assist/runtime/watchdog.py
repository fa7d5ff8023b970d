"""The command watchdog of the robot side: no new command within ``timeout_s`` -> controlled stop.

A robot backend owns one :class:`CommandWatchdog`, calls :meth:`~CommandWatchdog.feed` with its
own clock on every command it receives and :meth:`~CommandWatchdog.expired` (or
:meth:`~CommandWatchdog.deadline`) while it executes. Once expired, the backend replaces the held
command by :meth:`~CommandWatchdog.stop_command` (zero wheel and arm rates, ``emergency`` as
configured, so the base uses its protective stop) and keeps it until a new command arrives; the
trip and the resumption are recorded as events ``(t, "watchdog:timeout", detail)`` and
``(t, "watchdog:resumed", detail)`` and :attr:`~CommandWatchdog.tripped` flags the stop.

The clock is the backend's: simulated time in :class:`wmm_assist.backends.sim.SimRobot` (which
stops within ``timeout_s`` plus one physics step), a monotonic clock on hardware.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..core.types import Command
from ..core.validation import in_range
from .tick import stop_command

_EPS = 1e-9  # s: summed simulated time steps are not exact


@dataclass(frozen=True)
class WatchdogConfig:
    """``timeout_s``: the longest gap between commands (s, in (0, 10]; default 50 ms, five
    periods of a 100 Hz controller); ``emergency``: the stop command's emergency flag."""

    timeout_s: float = 0.05
    emergency: bool = True

    def __post_init__(self):
        in_range("timeout_s", self.timeout_s, 0.0, 10.0, low_open=True)


#: The default configuration (50 ms, emergency stop).
DEFAULT_WATCHDOG = WatchdogConfig()


class CommandWatchdog:
    """Tracks the time of the newest command against a timeout.

    Attributes
    ----------
    config : WatchdogConfig
    timeout_s : float
        The timeout in use (from ``config``; a runner may widen it, see
        :class:`wmm_assist.backends.sim.Simulation`).
    last_command_t : float
        Time (s) of the newest command, or of :meth:`reset`.
    tripped : bool
        True from the trip until the next command.
    trips : int
        Number of trips since :meth:`reset`.
    events : list of (t, name, detail)
    """

    def __init__(self, config: WatchdogConfig = DEFAULT_WATCHDOG):
        self.config = config
        self.timeout_s = config.timeout_s
        self.reset(0.0)

    def reset(self, t: float) -> None:
        """Start over at time ``t`` (s) as if a command had just arrived."""
        self.last_command_t = float(t)
        self.tripped = False
        self.trips = 0
        self.events: list[tuple[float, str, str]] = []

    def feed(self, t: float) -> None:
        """A new command arrived at time ``t`` (s)."""
        self.last_command_t = t
        if self.tripped:
            self.tripped = False
            self.events.append((float(t), "watchdog:resumed", "a new command arrived"))

    def deadline(self) -> float:
        """The time (s) after which, without a new command, the robot must stop."""
        return self.last_command_t + self.timeout_s

    def expired(self, t: float) -> bool:
        """True when no command came for more than ``timeout_s`` at time ``t``; the first call
        that finds it so trips the watchdog (event, ``trips`` + 1)."""
        if self.tripped:
            return True
        if t - self.last_command_t > self.timeout_s + _EPS:
            self.trip(t)
            return True
        return False

    def trip(self, t: float) -> None:
        """Flag the stop at time ``t`` (s) and record it."""
        self.tripped = True
        self.trips += 1
        gap = t - self.last_command_t
        self.events.append(
            (float(t), "watchdog:timeout", f"no command for {gap:.4f} s > {self.timeout_s} s")
        )

    def stop_command(self) -> Command:
        """The command a tripped robot holds: zero rates, ``emergency`` from the config."""
        return stop_command(self.config.emergency)
