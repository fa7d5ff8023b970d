"""What every safety monitor shares: the fault it reports, the action it asks for, its input.

A *monitor* watches one hazard. It has a frozen, validated parameter dataclass, a ``name``, a
fault ``code``, ``reset()`` and ``check(obs) -> MonitorFault | None``; it never raises on bad
data (a monitor that raises is itself reported as a fault by the
:class:`~wmm_assist.safety.supervisor.Supervisor`). Monitors are composed in a list, as mink
composes its limits.

:class:`Observation` is the one input of a tick: the controller builds it from the robot state
(time, the sample's stamp, the parsed wrench in the skill's frame, the sensor's flag, measured
velocities, the last command). Fields a monitor does not need may stay at their defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Protocol

import numpy as np


class Action(IntEnum):
    """What a fault asks for, in increasing severity.

    ``STOP``: controlled stop along the declared brake profile (sensor and input faults,
    hands-off timeout); ``EMERGENCY``: the same profile with the base's protective-stop flag
    set (fall and misuse patterns). Both latch until an explicit reset.
    """

    STOP = 1
    EMERGENCY = 2


@dataclass(frozen=True)
class MonitorFault:
    """One fault: its ``code`` (stable string), the ``monitor`` that raised it, the control
    time ``t`` (s), the :class:`Action` it asks for and a short human ``detail``."""

    code: str
    monitor: str
    t: float
    action: Action = Action.STOP
    detail: str = ""

    def as_event(self) -> tuple[float, str, str]:
        """``(t, "safety:<code>", "<monitor>: <detail>")`` for a controller's events list."""
        return (self.t, f"safety:{self.code}", f"{self.monitor}: {self.detail}")


@dataclass
class Observation:
    """One tick's input to the monitors (mutable, reused tick after tick).

    Attributes
    ----------
    t : float
        Control time, s.
    stamp : float
        Acquisition time of the newest sample, s (NaN: none).
    raw : object
        The sample as received (anything: a monitor must not trust it).
    wrench : tuple of float or None
        ``raw`` parsed into ``n`` floats, or None when malformed (see :func:`parse_vector`).
    out_of_range : bool
        The sensor's own saturation flag.
    velocity : tuple of float
        Measured velocity in the skill's frame (walker: base-frame ``(v_x, v_y, omega_z)``).
    command : tuple of float
        The last command sent, same frame and units as ``velocity``.
    hands_on : bool
        The hands-on decision of this tick (set by the presence detector before the monitors
        that use it).
    joint_torque : numpy.ndarray or None
        Measured arm joint torques (7,), N m (co-manipulation).
    extra : dict
        Free slot for skill-specific measurements.
    """

    t: float = 0.0
    stamp: float = math.nan
    raw: object = None
    wrench: tuple[float, ...] | None = None
    out_of_range: bool = False
    velocity: tuple[float, ...] = (0.0, 0.0, 0.0)
    command: tuple[float, ...] = (0.0, 0.0, 0.0)
    hands_on: bool = False
    joint_torque: np.ndarray | None = None
    extra: dict = field(default_factory=dict)


class Monitor(Protocol):
    """A monitor (module docstring)."""

    name: str

    def reset(self) -> None: ...

    def check(self, obs: Observation) -> MonitorFault | None: ...


def parse_vector(raw, n: int) -> tuple[float, ...] | None:
    """``raw`` as a tuple of ``n`` Python floats, or None if it is not exactly that.

    Never raises: wrong length, wrong type, nested arrays, strings, None -> None. NaN and inf
    are kept (the finiteness monitor reports them).
    """
    try:
        if isinstance(raw, np.ndarray):
            if raw.ndim != 1 or raw.shape[0] != n or raw.dtype.kind not in "fiu":
                return None
            if raw.dtype == _F64:  # already floats: no converted copy needed
                return tuple(raw.tolist())
            return tuple(raw.astype(float).tolist())
        if isinstance(raw, str | bytes) or raw is None:
            return None
        vals = tuple(raw)
        if len(vals) != n:
            return None
        for v in vals:  # the usual input, Python floats already: returned as they are
            if type(v) is not float:
                break
        else:
            return vals
        out = []
        for v in vals:
            if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
                return None
            out.append(float(v))
        return tuple(out)
    except (TypeError, ValueError, OverflowError):
        return None


def all_finite(values) -> bool:
    """True when every entry of a sequence of floats is finite (never raises)."""
    try:
        return all(map(_isfinite, values))
    except TypeError:
        return False
    except OverflowError:  # an int too large for a float: finite all the same
        try:
            return all(-math.inf < v < math.inf for v in values)
        except TypeError:
            return False


_isfinite = math.isfinite
_F64 = np.dtype(np.float64)
