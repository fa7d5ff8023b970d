"""One control tick, the same on the simulator and on hardware: step the controller on the newest
state, check the command, send it.

A command is sent only when it is a :class:`~wmm_assist.core.types.Command` whose
``wheel_rates`` has shape (4,) and ``arm_rates`` shape (7,), all finite. Otherwise, and when the
controller raises, the robot gets a zero command (a controlled stop, with ``emergency`` as
configured) and the tick records a fault event; the loop never crashes on a controller's
mistake. Fault codes (:data:`FAULT_CODES`):

- ``controller_exception``: ``controller.step`` raised (the exception's type and text in the
  event's detail);
- ``bad_command_type``: the controller returned something that is not a ``Command``;
- ``bad_command_shape``: rates of the wrong shape or not numbers;
- ``nonfinite_command``: NaN or inf in the rates;
- ``read_error`` / ``send_error``: the robot's ``read()`` / ``send()`` raised (in
  :meth:`Tick.run_once`; ``send_error`` also in :meth:`Tick.step`).

Events are ``(t, "runtime:<code>", detail)`` with ``t`` the robot time (s); one event when a
fault starts (or its code changes) and ``(t, "runtime:command_ok", "after N faulty ticks")`` when
good commands come back, so a controller that fails on every tick at 1 kHz does not flood the
log; :attr:`Tick.fault_counts` counts every faulty tick by code.

Cost: the check of a good command is a few attribute reads and two short sums (about 1-2 us).
"""

from __future__ import annotations

import math

import numpy as np

from ..core.types import Command, Controller, Robot, RobotState
from ..core.validation import positive

FAULT_EXCEPTION = "controller_exception"
FAULT_TYPE = "bad_command_type"
FAULT_SHAPE = "bad_command_shape"
FAULT_NONFINITE = "nonfinite_command"
FAULT_READ = "read_error"
FAULT_SEND = "send_error"
FAULT_CODES = (FAULT_EXCEPTION, FAULT_TYPE, FAULT_SHAPE, FAULT_NONFINITE, FAULT_READ, FAULT_SEND)

_F64 = np.dtype(np.float64)


def stop_command(emergency: bool = True) -> Command:
    """A zero command (new arrays): wheels and arm at rest, ``emergency`` as given."""
    return Command(np.zeros(4), np.zeros(7), emergency)


def check_command(cmd: object) -> tuple[str | None, str]:
    """``(None, "")`` for a sendable command, else ``(fault code, detail)``."""
    if not isinstance(cmd, Command):
        return FAULT_TYPE, f"step() returned {type(cmd).__name__}, expected Command"
    for name, value, n in (("wheel_rates", cmd.wheel_rates, 4), ("arm_rates", cmd.arm_rates, 7)):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            return FAULT_SHAPE, f"command.{name} is not an array of numbers: {value!r:.60}"
        if arr.shape != (n,):
            return FAULT_SHAPE, f"command.{name} has shape {arr.shape}, expected ({n},)"
        if not np.isfinite(arr).all():
            return FAULT_NONFINITE, f"command.{name} holds NaN or inf: {arr.tolist()}"
    return None, ""


class Tick:
    """The per-tick logic: ``step(state)`` runs ``controller.step(dt, state)``, checks the command
    and sends it (or a zero command) to ``robot``; ``run_once()`` reads the state first.

    Parameters
    ----------
    robot : Robot
        Anything with ``t``, ``read()`` and ``send(command)``.
    controller : Controller
        Anything with ``step(dt, state) -> Command``.
    dt : float
        The control period (s, > 0) given to every ``controller.step`` (the nominal period, not
        the measured one, so that a controller sees the same ``dt`` in simulation and on
        hardware).
    emergency_on_fault : bool
        The ``emergency`` flag of the zero command sent on a fault (default True: the base's
        protective stop).

    Attributes
    ----------
    events : list of (t, name, detail)
    fault_counts : dict of str to int
        Faulty ticks by code.
    fault : str or None
        The code of the current fault episode, None while commands are good.
    last_command : Command
        The command sent on the latest tick.
    """

    def __init__(
        self, robot: Robot, controller: Controller, dt: float, *, emergency_on_fault: bool = True
    ):
        self.robot = robot
        self.controller = controller
        self.dt = positive("dt", dt)
        self.emergency_on_fault = bool(emergency_on_fault)
        self._step = controller.step
        self._send = robot.send
        self.reset()

    def reset(self) -> None:
        """Forget the events and counts (the controller and robot are not touched)."""
        self.events: list[tuple[float, str, str]] = []
        self.fault_counts: dict[str, int] = {}
        self.fault: str | None = None
        self._n_faulty = 0
        self.last_command: Command = stop_command(False)

    def step(self, state: RobotState) -> Command:
        """Step the controller on ``state``, send its command (or a zero command on a fault) and
        return what was sent."""
        try:
            cmd = self._step(self.dt, state)
        except Exception as exc:  # a controller's bug must not crash the loop
            return self._fault(state.t, FAULT_EXCEPTION, f"{type(exc).__name__}: {exc}")
        # fast path: float64 arrays of the right shapes whose sum is finite (a finite sum means
        # every entry is finite; only an overflow of huge values goes to the exact check); the
        # sum in Python floats: cheaper than numpy for 11 numbers, and no overflow warning
        if type(cmd) is Command:
            w, a = cmd.wheel_rates, cmd.arm_rates
            ok = (
                type(w) is np.ndarray
                and type(a) is np.ndarray
                and w.shape == (4,)
                and a.shape == (7,)
                and w.dtype is _F64
                and a.dtype is _F64
                and math.isfinite(sum(w.tolist()) + sum(a.tolist()))
            )
        else:
            ok = False
        if not ok:
            code, detail = check_command(cmd)
            if code is not None:
                return self._fault(state.t, code, detail)
        try:
            self._send(cmd)
        except Exception as exc:
            # try the zero command in its place (it may be the command the robot refused)
            return self._fault(state.t, FAULT_SEND, f"{type(exc).__name__}: {exc}")
        if self.fault is not None:
            self._recovered(state.t)
        self.last_command = cmd
        return cmd

    def run_once(self) -> tuple[RobotState | None, Command]:
        """Read the robot's state and :meth:`step` on it; a failed ``read()`` sends a zero
        command and returns ``(None, that command)``."""
        try:
            state = self.robot.read()
        except Exception as exc:
            return None, self._fault(self._time(), FAULT_READ, f"{type(exc).__name__}: {exc}")
        return state, self.step(state)

    # -- faults --------------------------------------------------------------------------------
    def _fault(self, t: float, code: str, detail: str) -> Command:
        self.fault_counts[code] = self.fault_counts.get(code, 0) + 1
        if code != self.fault:
            self.events.append((_finite_time(t), f"runtime:{code}", detail))
            self.fault = code
        self._n_faulty += 1
        cmd = stop_command(self.emergency_on_fault)
        try:
            self._send(cmd)
        except Exception as exc:  # nothing more to do here: the robot's watchdog stops it
            if code != FAULT_SEND:
                self.fault_counts[FAULT_SEND] = self.fault_counts.get(FAULT_SEND, 0) + 1
                self.events.append(
                    (_finite_time(t), f"runtime:{FAULT_SEND}", f"{type(exc).__name__}: {exc}")
                )
        self.last_command = cmd
        return cmd

    def _recovered(self, t: float) -> None:
        self.events.append(
            (_finite_time(t), "runtime:command_ok", f"after {self._n_faulty} faulty ticks")
        )
        self.fault = None
        self._n_faulty = 0

    def _time(self) -> float:
        try:
            return float(self.robot.t)
        except Exception:
            return 0.0


def _finite_time(t) -> float:
    try:
        t = float(t)
    except (TypeError, ValueError):
        return 0.0
    return t if math.isfinite(t) else 0.0
