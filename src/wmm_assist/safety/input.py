"""Input-validity monitors for a force/torque sample: shape, finiteness, range, age, liveness.

Each is small and independent (one hazard, one fault code):

- :class:`SampleValidity` -- ``malformed`` (not ``n`` numbers) or ``non_finite`` (NaN/inf);
- :class:`SensorRange` -- ``out_of_range``: the sensor's own flag, or ``|w_i| >= margin *
  range_i`` (strict: a sample clipped exactly at the range is a fault);
- :class:`Staleness` -- ``stale``: ``t - stamp`` outside ``[-clock_tolerance, max_age]``, or a
  stamp that goes backwards;
- :class:`FrozenSignal` -- ``frozen``: a live F/T sensor is never bit-constant; no component
  changing by more than ``tolerance`` over ``window`` s (while stamps stay fresh) is a fault;
- :class:`BiasDrift` -- ``bias_drift``: with the hands off and the signal quiet, the wrench must
  read its tare (horizontal forces near 0, no upward pull on the handle).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from ..core.errors import ParameterError
from ..core.validation import in_range, nonnegative, positive, positive_tuple
from .base import Action, MonitorFault, Observation, all_finite


class SampleValidity:
    """``malformed`` / ``non_finite``: the sample is not ``n`` finite numbers."""

    name = "sample_validity"
    code = "malformed"

    def reset(self) -> None:
        pass

    def check(self, obs: Observation) -> MonitorFault | None:
        w = obs.wrench
        if w is None:
            return MonitorFault("malformed", self.name, obs.t, Action.STOP, "not a wrench")
        if not all_finite(w):
            return MonitorFault("non_finite", self.name, obs.t, Action.STOP, "NaN or inf")
        return None


@dataclass(frozen=True)
class SensorRangeParams:
    """``range`` (per component, > 0, N or N m) and ``margin`` in (0, 1]: a reading with
    ``|w_i| >= margin * range_i`` (strict inside) or the sensor's flag set is a fault.

    Default margin 0.95: the Axia80's calibration accuracy is given over its full range, and
    a reading within 5 % of it may already be clipped by the amplifier (ATI's manuals advise
    not to work at the edge of the calibrated range)."""

    range: tuple[float, ...]
    margin: float = 0.95

    def __post_init__(self):
        object.__setattr__(self, "range", positive_tuple("range", self.range))
        in_range("margin", self.margin, 0.0, 1.0, low_open=True)


class SensorRange:
    """``out_of_range`` (see :class:`SensorRangeParams`)."""

    name = "sensor_range"
    code = "out_of_range"

    def __init__(self, params: SensorRangeParams):
        if not isinstance(params, SensorRangeParams):
            raise ParameterError("params", params, "a SensorRangeParams")
        self.params = params
        self._lim = tuple(params.margin * r for r in params.range)

    def reset(self) -> None:
        pass

    def check(self, obs: Observation) -> MonitorFault | None:
        if obs.out_of_range:
            return MonitorFault(self.code, self.name, obs.t, Action.STOP, "sensor flag")
        w = obs.wrench
        if w is None or len(w) != len(self._lim):
            return None
        for i, lim in enumerate(self._lim):
            v = w[i]
            if -lim < v < lim:
                continue
            if math.isfinite(v):
                return MonitorFault(
                    self.code, self.name, obs.t, Action.STOP, f"component {i} = {v:.1f}"
                )
        return None


@dataclass(frozen=True)
class StalenessParams:
    """``max_age`` (> 0 s, default 50 ms = 5 periods at 100 Hz) and ``clock_tolerance``
    (>= 0 s, how far a stamp may lie in the future)."""

    max_age: float = 0.05
    clock_tolerance: float = 1e-3

    def __post_init__(self):
        positive("max_age", self.max_age)
        nonnegative("clock_tolerance", self.clock_tolerance)


class Staleness:
    """``stale``: sample older than ``max_age``, from the future, or with a stamp going back."""

    name = "staleness"
    code = "stale"

    def __init__(self, params: StalenessParams | None = None):
        self.params = params or StalenessParams()
        if not isinstance(self.params, StalenessParams):
            raise ParameterError("params", params, "a StalenessParams")
        self.reset()

    def reset(self) -> None:
        self._last = -math.inf

    def check(self, obs: Observation) -> MonitorFault | None:
        p = self.params
        s = obs.stamp
        age = obs.t - s
        if not (-p.clock_tolerance <= age <= p.max_age):  # NaN stamp fails too
            detail = "no stamp" if math.isnan(age) else f"age {age * 1e3:.1f} ms"
            return MonitorFault(self.code, self.name, obs.t, Action.STOP, detail)
        if s < self._last:
            return MonitorFault(self.code, self.name, obs.t, Action.STOP, "stamp went back")
        self._last = s
        return None


@dataclass(frozen=True)
class FrozenSignalParams:
    """``window`` (> 0 s, default 50 ms) and ``tolerance`` (>= 0, N or N m): every component
    of every fresh sample within ``tolerance`` of the window's first one is a frozen signal.

    Default tolerance 1e-3 N: the Axia80's force noise is about 0.2 N (0.05 N m) rms, so six
    live samples in a row agreeing to 1 mN on all components has a probability far below
    1e-12; a driver that repeats its last value (fresh stamps, same numbers) agrees exactly."""

    window: float = 0.05
    tolerance: float = 1e-3

    def __post_init__(self):
        positive("window", self.window)
        nonnegative("tolerance", self.tolerance)


class FrozenSignal:
    """``frozen`` (see :class:`FrozenSignalParams`); only samples with a new stamp count. The
    raw sensor sample (``obs.extra["sample"]``, sensor frame) is checked when given, else
    ``obs.wrench``: a frame change that depends on the moving robot would otherwise hide a
    frozen sensor."""

    name = "frozen_signal"
    code = "frozen"

    def __init__(self, params: FrozenSignalParams | None = None):
        self.params = params or FrozenSignalParams()
        if not isinstance(self.params, FrozenSignalParams):
            raise ParameterError("params", params, "a FrozenSignalParams")
        self.reset()

    def reset(self) -> None:
        self._ref: tuple[float, ...] | None = None
        self._since = math.nan
        self._stamp = math.nan

    def check(self, obs: Observation) -> MonitorFault | None:
        w = obs.extra.get("sample")
        if w is None:
            w = obs.wrench
        if w is None or not all_finite(w):
            self._ref = None
            return None
        if obs.stamp == self._stamp:  # the same sample again: staleness decides
            return None
        self._stamp = obs.stamp
        tol = self.params.tolerance
        ref = self._ref
        changed = ref is None or len(ref) != len(w)
        if not changed:
            for a, b in zip(w, ref, strict=True):  # a loop: cheaper than any() over a genexpr
                if abs(a - b) > tol:
                    changed = True
                    break
        if changed:
            self._ref = w
            self._since = obs.t
            return None
        if obs.t - self._since >= self.params.window - 1e-9:
            return MonitorFault(
                self.code,
                self.name,
                obs.t,
                Action.STOP,
                f"unchanged for {(obs.t - self._since) * 1e3:.0f} ms",
            )
        return None


@dataclass(frozen=True)
class BiasDriftParams:
    """Bias check while the hands are off.

    ``window`` (s): the mean is taken over a quiet window this long; ``quiet`` (N): largest
    standard deviation of each force in it (a still sensor, nobody touching); ``horizontal_max``
    (N): largest ``|mean f_x|``, ``|mean f_y|`` (a hung bag pulls down, not sideways);
    ``upward_max`` (N): largest upward mean ``f_z`` (nothing lifts a walker's handle);
    ``downward_max`` (N): largest downward mean load explained by something resting on the
    handle (a bag, a hand at rest). The horizontal and upward checks apply only while the mean
    load is below ``unloaded`` (N): with a load on the handle a person may stand there pushing
    steadily, which a tare error cannot be told from. Defaults 0.5 s, 1.0 N, 3.0 N, 3.0 N,
    25 N, 3.0 N (OURS: 3 N is 15 times the Axia80 noise and below the 5 N push that starts the
    walker)."""

    window: float = 0.5
    quiet: float = 1.0
    horizontal_max: float = 3.0
    upward_max: float = 3.0
    downward_max: float = 25.0
    unloaded: float = 3.0

    def __post_init__(self):
        for name in ("window", "quiet", "horizontal_max", "upward_max", "downward_max",
                     "unloaded"):  # fmt: skip
            positive(name, getattr(self, name))


class BiasDrift:
    """``bias_drift``: a quiet, hands-off wrench (walker order f_x, f_y, f_z, ...) off its tare."""

    name = "bias_drift"
    code = "bias_drift"

    def __init__(self, params: BiasDriftParams | None = None, dt: float = 0.01):
        self.params = params or BiasDriftParams()
        if not isinstance(self.params, BiasDriftParams):
            raise ParameterError("params", params, "a BiasDriftParams")
        self._n = max(2, round(self.params.window / positive("dt", dt)))
        self.reset()

    def reset(self) -> None:
        self._buf: deque[tuple[float, float, float]] = deque(maxlen=self._n)
        self._sum = [0.0, 0.0, 0.0]
        self._sq = [0.0, 0.0, 0.0]

    def check(self, obs: Observation) -> MonitorFault | None:
        w = obs.wrench
        if (
            obs.hands_on
            or w is None
            or len(w) < 3
            or not all_finite(w[:3])
            or any(abs(v) > 1e4 for v in w[:3])
        ):
            if self._buf:
                self.reset()
            return None
        f = (w[0], w[1], w[2])
        buf = self._buf
        if len(buf) == buf.maxlen:
            old = buf[0]
            for i in range(3):
                self._sum[i] -= old[i]
                self._sq[i] -= old[i] * old[i]
        buf.append(f)
        for i in range(3):
            self._sum[i] += f[i]
            self._sq[i] += f[i] * f[i]
        n = len(buf)
        if n < buf.maxlen:
            return None
        p = self.params
        mean = [s / n for s in self._sum]
        var = [max(0.0, q / n - m * m) for q, m in zip(self._sq, mean, strict=True)]
        if max(var) > p.quiet * p.quiet:
            return None
        unloaded = -mean[2] < p.unloaded
        if unloaded and (abs(mean[0]) > p.horizontal_max or abs(mean[1]) > p.horizontal_max):
            detail = f"hands off, f_xy mean ({mean[0]:.1f}, {mean[1]:.1f}) N"
        elif unloaded and mean[2] > p.upward_max:
            detail = f"hands off, f_z mean {mean[2]:+.1f} N (upward)"
        elif mean[2] < -p.downward_max:
            detail = f"hands off, f_z mean {mean[2]:+.1f} N (load no person explains)"
        else:
            return None
        return MonitorFault(self.code, self.name, obs.t, Action.STOP, detail)
