"""The control loop that drives any robot behind :class:`wmm_assist.core.types.Robot`.

The small public API (other backends, e.g. ROS 2, build on it):

- :class:`Tick` (:mod:`.tick`): one control tick, ``tick.step(state) -> Command`` runs
  ``controller.step(dt, state)``, checks the command (a :class:`~wmm_assist.core.types.Command`
  with finite rates of shapes (4,) and (7,)) and sends it, or a zero command with an event
  ``runtime:<code>`` on a bad command or a controller exception; ``tick.run_once()`` reads the
  state first. The simulator (:class:`wmm_assist.backends.sim.Simulation`) and
  :func:`run_realtime` both run it.
- :func:`run_realtime` (:mod:`.realtime`): the fixed-rate loop for hardware,
  ``run_realtime(robot, controller, rate_hz=100, duration=None, log=None, ...)`` ->
  :class:`RealtimeSummary` (ticks, misses, jitter p50/p99/max in s, reason, exit_code); drift
  free, deadline misses logged, N consecutive misses stop the robot, SIGINT/SIGTERM send and hold
  a zero command, close the log and print one line. ``clock``/``sleep`` are injectable.
- :class:`CommandWatchdog`, :class:`WatchdogConfig` (:mod:`.watchdog`): for the robot side;
  ``feed(t)`` on every command, ``expired(t)`` while executing, ``stop_command()`` once expired
  (default timeout 50 ms, emergency stop). :class:`~wmm_assist.backends.sim.SimRobot` obeys one.
- :class:`StreamingLog`, :func:`read_stream` (:mod:`.log`): a log that survives a crash (Arrow
  IPC stream flushed at least every second, a Parquet Recording on close).
- :data:`ROBOT_COLUMNS`, :func:`robot_values` (:mod:`.columns`): the robot's log columns.

This package imports only ``core`` and ``io`` (never the simulator or a backend).
"""

from .columns import ROBOT_COLUMNS, robot_values
from .log import StreamingLog, read_stream, stream_path
from .realtime import RealtimeSummary, run_realtime
from .tick import FAULT_CODES, Tick, check_command, stop_command
from .watchdog import DEFAULT_WATCHDOG, CommandWatchdog, WatchdogConfig

__all__ = [
    "DEFAULT_WATCHDOG",
    "FAULT_CODES",
    "ROBOT_COLUMNS",
    "CommandWatchdog",
    "RealtimeSummary",
    "StreamingLog",
    "Tick",
    "WatchdogConfig",
    "check_command",
    "read_stream",
    "robot_values",
    "run_realtime",
    "stop_command",
    "stream_path",
]
