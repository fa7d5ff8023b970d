"""Is a person holding the walker? Hands-on detection and the hands-off timeout.

The walker has one 6-axis sensor under the handle bar (``robot/spec.py``: ``WalkerHandle`` is
one bar with two grips on one ``ForceTorqueSensor``), so "both handles" cannot be measured.
The reading used here (docs/safety.md) is a *pattern of load and push consistent with a
person*:

- **contact**: a support load ``-f_z >= load_on`` or a push ``|f_x| >= push_on``; and
- **liveness**: a person's hands are never still. Over the last ``live_window`` s the standard
  deviation of ``f_x`` or of ``f_z`` exceeds ``live_std`` (gait, sway and tremor give several
  newtons while walking; the Axia80's noise alone is about 0.2 N).

A 250 g bag (``f_z = -2.5 N``) is below ``load_on``; a heavier bag, or a tare error, is
contact without liveness; neither is "hands on". Once on, hands stay on while the contact
holds at the lower ``load_off`` / ``push_off`` and liveness was seen within ``still_time``
(a person standing still at the walker for longer reads as hands off; the walker does not
move without hands on, so this only delays a restart until the first push).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from ..core.errors import ParameterError
from ..core.validation import positive
from .base import Action, MonitorFault, Observation, all_finite


@dataclass(frozen=True)
class HandsOnParams:
    """Thresholds of :class:`HandsOnDetector` (N, s; module docstring).

    Defaults (OURS): ``load_on`` 5 N (twice a 250 g bag, above a 2 N tare tolerance),
    ``push_on`` 5 N (the paper's ``f_x_in``), ``load_off`` / ``push_off`` 3 N, ``live_window``
    0.5 s, ``live_std`` 0.5 N (2.5 times the sensor noise), ``still_time`` 2 s.
    ``require_live=False`` drops the liveness condition (contact alone; only for synthetic,
    noise-free test inputs: a hung bag heavier than ``load_on`` then counts as hands on).
    """

    load_on: float = 5.0
    push_on: float = 5.0
    load_off: float = 3.0
    push_off: float = 3.0
    live_window: float = 0.5
    live_std: float = 0.5
    still_time: float = 2.0
    require_live: bool = True

    def __post_init__(self):
        for name in ("load_on", "push_on", "load_off", "push_off"):
            positive(name, getattr(self, name))
        for name in ("live_window", "live_std", "still_time"):
            positive(name, getattr(self, name))
        if not isinstance(self.require_live, bool):
            raise ParameterError("require_live", self.require_live, "True or False")
        if self.load_off > self.load_on:
            raise ParameterError("load_off", self.load_off, f"<= load_on = {self.load_on}")
        if self.push_off > self.push_on:
            raise ParameterError("push_off", self.push_off, f"<= push_on = {self.push_on}")


class HandsOnDetector:
    """``update(obs) -> bool`` per tick (walker wrench order ``f_x, f_y, f_z, tau_z``)."""

    name = "hands_on"

    def __init__(self, params: HandsOnParams | None = None, dt: float = 0.01):
        self.params = params or HandsOnParams()
        if not isinstance(self.params, HandsOnParams):
            raise ParameterError("params", params, "a HandsOnParams")
        self._n = max(3, round(self.params.live_window / positive("dt", dt)))
        self.reset()

    def reset(self) -> None:
        self.on = False
        self.live = False
        self._buf: deque[tuple[float, float]] = deque(maxlen=self._n)
        self._s = [0.0, 0.0, 0.0, 0.0]  # sum fx, sum fx^2, sum fz, sum fz^2
        self._last_live = -math.inf

    def update(self, obs: Observation) -> bool:
        """The decision for this tick (also stored in ``obs.hands_on``)."""
        w = obs.wrench
        if w is None or len(w) < 3 or not all_finite(w[:3]) or _huge(w[0], w[2]):
            self.reset()
            obs.hands_on = False
            return False
        fx, fz = w[0], w[2]
        buf, s = self._buf, self._s
        if len(buf) == buf.maxlen:
            ox, oz = buf[0]
            s[0] -= ox
            s[1] -= ox * ox
            s[2] -= oz
            s[3] -= oz * oz
        buf.append((fx, fz))
        s[0] += fx
        s[1] += fx * fx
        s[2] += fz
        s[3] += fz * fz
        n = len(buf)
        p = self.params
        var_x = s[1] / n - (s[0] / n) ** 2
        var_z = s[3] / n - (s[2] / n) ** 2
        thr = p.live_std * p.live_std
        self.live = (n >= 3 and (var_x > thr or var_z > thr)) or not p.require_live
        if self.live:
            self._last_live = obs.t
        if self.on:
            contact = -fz >= p.load_off or abs(fx) >= p.push_off
            self.on = contact and obs.t - self._last_live <= p.still_time
        else:
            contact = -fz >= p.load_on or abs(fx) >= p.push_on
            self.on = contact and self.live
        obs.hands_on = self.on
        return self.on


@dataclass(frozen=True)
class HandsOffTimeoutParams:
    """``timeout`` (s, default 0.5: a quarter of an older adult's gait cycle) and ``v_still``
    (m/s, default 0.02): moving faster than ``v_still`` (commanded or measured, any planar
    axis, rad/s counted as m/s) with the hands off for ``timeout`` is a fault."""

    timeout: float = 0.5
    v_still: float = 0.02

    def __post_init__(self):
        positive("timeout", self.timeout)
        positive("v_still", self.v_still)


class HandsOffTimeout:
    """``hands_off``: the walker moves with nobody holding it (uses ``obs.hands_on``)."""

    name = "hands_off_timeout"
    code = "hands_off"

    def __init__(self, params: HandsOffTimeoutParams | None = None):
        self.params = params or HandsOffTimeoutParams()
        if not isinstance(self.params, HandsOffTimeoutParams):
            raise ParameterError("params", params, "a HandsOffTimeoutParams")
        self.reset()

    def reset(self) -> None:
        self._since = math.nan

    def check(self, obs: Observation) -> MonitorFault | None:
        p = self.params
        if obs.hands_on or not _moving(obs.command, obs.velocity, p.v_still):
            self._since = math.nan
            return None
        if math.isnan(self._since):
            self._since = obs.t
        if obs.t - self._since >= p.timeout - 1e-9:
            return MonitorFault(
                self.code, self.name, obs.t, Action.STOP, f"moving, hands off {p.timeout} s"
            )
        return None


def _moving(command, velocity, v_still: float) -> bool:
    """Any entry of ``command`` or ``velocity`` beyond ``v_still`` in magnitude (plain loops:
    cheaper per tick than any() over generators)."""
    for v in command:
        if abs(v) > v_still:
            return True
    for v in velocity:
        if abs(v) > v_still:
            return True
    return False


def _huge(*vals: float) -> bool:
    """Beyond any sensor's range (> 1e4 N): not a reading to average (and no overflow)."""
    for v in vals:
        if abs(v) > 1e4:
            return True
    return False
