"""The co-manipulation task as the people know it: lift, carry, lower (Secs 3 and 7.3).

A :class:`TaskPlan` is a piecewise minimum-jerk *displacement* reference from the start point,
world frame (z up), with phase labels::

    rest | lift (+z) | rest | carry (xy, small lateral bulge) | rest | lower (-z) | rest ...

Nominal values are those of Sec 7.3: lift 0.16 m, carry (0.9, -1.35) m, lower 0.16 m.
:meth:`TaskPlan.sample` varies one demonstration (durations +-10 %, displacements +-3 % per
component, pauses drawn in a range, a lateral bulge of the carry path). The labels are the
ground truth for testing an automatic split of the recordings into steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import finite_array, in_range, nonnegative, positive
from .minjerk import min_jerk_unit
from .plausible import plausible

PHASES = ("rest", "lift", "carry", "lower")
"""Phase labels, in the order of their integer codes (0..3)."""


@dataclass(frozen=True)
class ComanipTaskParams:
    """The nominal task and how much one demonstration varies from it (SI units).

    Attributes
    ----------
    lift_height, lower_height : float
        Vertical displacement of the lift (up) and of the lower (down) steps, m (> 0).
    carry_xy : tuple of 2 floats
        Horizontal displacement of the carry step, m (non-zero).
    lift_duration, carry_duration, lower_duration : float
        Nominal step durations, s.
    start_rest, end_rest : float
        Rest before the lift and after the lower, s (the reference holds afterwards too).
    pause_range : tuple of 2 floats
        Pause between steps, s: ``sample`` draws it uniformly; the nominal plan uses the mean.
    duration_jitter, displacement_jitter : float
        Relative half-width of the uniform variation of durations and displacements.
    bulge_max : float
        Largest lateral deviation (m) at the middle of the carry, drawn uniformly in +-bulge_max.
    """

    lift_height: float = 0.16
    carry_xy: tuple[float, float] = (0.9, -1.35)
    lower_height: float = 0.16
    lift_duration: float = 3.0
    carry_duration: float = 8.0
    lower_duration: float = 3.0
    start_rest: float = 1.0
    end_rest: float = 2.0
    pause_range: tuple[float, float] = (0.5, 1.0)
    duration_jitter: float = 0.10
    displacement_jitter: float = 0.03
    bulge_max: float = 0.03

    def __post_init__(self):
        positive("lift_height", self.lift_height)
        positive("lower_height", self.lower_height)
        xy = finite_array("carry_xy", self.carry_xy, (2,))
        if not np.linalg.norm(xy) > 1e-6:
            raise ParameterError("carry_xy", self.carry_xy, "a non-zero displacement")
        for name in ("lift_duration", "carry_duration", "lower_duration"):
            positive(name, getattr(self, name))
        nonnegative("start_rest", self.start_rest)
        nonnegative("end_rest", self.end_rest)
        pr = finite_array("pause_range", self.pause_range, (2,))
        nonnegative("pause_range[0]", pr[0])
        in_range("pause_range[1]", pr[1], pr[0], np.inf)
        in_range("duration_jitter", self.duration_jitter, 0.0, 0.5)
        in_range("displacement_jitter", self.displacement_jitter, 0.0, 0.5)
        nonnegative("bulge_max", self.bulge_max)
        # what people can do (ranges and sources: .plausible)
        plausible("lift_height", self.lift_height)
        plausible("lower_height", self.lower_height, "lift_height")
        plausible("carry_xy", float(np.linalg.norm(xy)), "carry_distance")
        for name in ("lift_duration", "carry_duration", "lower_duration"):
            plausible(name, getattr(self, name), "movement_duration")
        for name in ("start_rest", "end_rest"):
            plausible(name, getattr(self, name), "pause")
        plausible("pause_range[1]", pr[1], "pause")
        in_range("bulge_max", self.bulge_max, 0.0, 0.5)


@dataclass(frozen=True)
class Segment:
    """One piece of the plan: ``label`` from ``t_start`` to ``t_end`` (s).

    The displacement goes from ``start`` to ``end`` (shape (3,), m) along a minimum-jerk path,
    plus ``bulge * 4 sigma (1 - sigma)`` (``bulge`` shape (3,), m; zero at both ends).
    """

    label: str
    t_start: float
    t_end: float
    start: np.ndarray
    end: np.ndarray
    bulge: np.ndarray


class TaskPlan:
    """A realised lift/carry/lower displacement reference with phase labels.

    Build with :meth:`nominal` or :meth:`sample`. All times are from the plan's own zero.
    """

    def __init__(self, segments: list[Segment]):
        self.segments: tuple[Segment, ...] = tuple(segments)
        self._t_starts = np.array([s.t_start for s in self.segments])

    # --- construction --------------------------------------------------------------------

    @classmethod
    def nominal(cls, params: ComanipTaskParams | None = None) -> TaskPlan:
        """The plan without variation (pauses at the middle of ``pause_range``)."""
        p = params if params is not None else ComanipTaskParams()
        pause = 0.5 * (p.pause_range[0] + p.pause_range[1])
        return cls._build(
            p,
            durations=(p.lift_duration, p.carry_duration, p.lower_duration),
            pauses=(pause, pause),
            lift=p.lift_height,
            carry=np.asarray(p.carry_xy, dtype=float),
            lower=p.lower_height,
            bulge=0.0,
        )

    @classmethod
    def sample(cls, params: ComanipTaskParams | None, rng: np.random.Generator) -> TaskPlan:
        """One demonstration's plan, varied by ``rng`` within the ``params`` ranges."""
        p = params if params is not None else ComanipTaskParams()
        if not isinstance(rng, np.random.Generator):
            raise ParameterError("rng", rng, "a numpy Generator")
        dj, xj = p.duration_jitter, p.displacement_jitter
        durations = tuple(
            d * (1.0 + dj * rng.uniform(-1, 1))
            for d in (p.lift_duration, p.carry_duration, p.lower_duration)
        )
        pauses = tuple(rng.uniform(p.pause_range[0], p.pause_range[1]) for _ in range(2))
        scale = 1.0 + xj * rng.uniform(-1, 1, 4)
        return cls._build(
            p,
            durations=durations,
            pauses=pauses,
            lift=p.lift_height * scale[0],
            carry=np.asarray(p.carry_xy, dtype=float) * scale[1:3],
            lower=p.lower_height * scale[3],
            bulge=p.bulge_max * rng.uniform(-1, 1),
        )

    @classmethod
    def _build(cls, p, durations, pauses, lift, carry, lower, bulge) -> TaskPlan:
        zero = np.zeros(3)
        d = np.asarray(carry, dtype=float)
        side = np.array([-d[1], d[0], 0.0]) / np.linalg.norm(d)
        up = np.array([0.0, 0.0, lift])
        after_carry = up + np.array([d[0], d[1], 0.0])
        down = after_carry - np.array([0.0, 0.0, lower])
        pieces = [
            ("rest", p.start_rest, zero, zero, zero),
            ("lift", durations[0], zero, up, zero),
            ("rest", pauses[0], up, up, zero),
            ("carry", durations[1], up, after_carry, bulge * side),
            ("rest", pauses[1], after_carry, after_carry, zero),
            ("lower", durations[2], after_carry, down, zero),
            ("rest", p.end_rest, down, down, zero),
        ]
        segs, t = [], 0.0
        for label, dur, a, b, bl in pieces:
            segs.append(Segment(label, t, t + dur, a.copy(), b.copy(), bl.copy()))
            t += dur
        return cls(segs)

    # --- queries -------------------------------------------------------------------------

    @property
    def duration(self) -> float:
        """Time at which the final rest ends, s (the reference holds after it)."""
        return self.segments[-1].t_end

    def step_bounds(self, label: str) -> tuple[float, float]:
        """``(t_start, t_end)`` of the step ``label`` ("lift", "carry" or "lower"), s."""
        for s in self.segments:
            if s.label == label and label != "rest":
                return s.t_start, s.t_end
        raise ParameterError("label", label, "one of 'lift', 'carry', 'lower'")

    def step_displacement(self, label: str) -> np.ndarray:
        """Displacement over the step ``label``, shape (3,), m."""
        for s in self.segments:
            if s.label == label and label != "rest":
                return s.end - s.start
        raise ParameterError("label", label, "one of 'lift', 'carry', 'lower'")

    def _segment(self, t: float) -> Segment:
        i = int(np.searchsorted(self._t_starts, t, side="right")) - 1
        i = min(max(i, 0), len(self.segments) - 1)
        return self.segments[i]

    def phase(self, t: float) -> str:
        """Phase label at time ``t`` (s): "rest", "lift", "carry" or "lower"."""
        seg = self._segment(float(t))
        if seg.label != "rest" and not t < seg.t_end:
            return "rest"
        return seg.label

    def phases(self, times) -> np.ndarray:
        """Phase labels at each of ``times`` (shape (n,)), as an array of str."""
        tt = finite_array("times", times, (None,))
        return np.array([self.phase(t) for t in tt], dtype=object)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Displacement (m), velocity (m/s), acceleration (m/s^2) at time ``t``, each (3,)."""
        t = float(t)
        seg = self._segment(t)
        dur = seg.t_end - seg.t_start
        if dur <= 0.0 or seg.label == "rest":
            return seg.end.copy(), np.zeros(3), np.zeros(3)
        s = (t - seg.t_start) / dur
        sig, dsig, ddsig = (float(v) for v in min_jerk_unit(s))
        delta = seg.end - seg.start
        # bulge shape beta(sigma) = 4 sigma (1 - sigma)
        beta = 4.0 * sig * (1.0 - sig)
        dbeta = 4.0 * (1.0 - 2.0 * sig)
        sd = dsig / dur
        sdd = ddsig / (dur * dur)
        pos = seg.start + delta * sig + seg.bulge * beta
        vel = (delta + seg.bulge * dbeta) * sd
        acc = (delta + seg.bulge * dbeta) * sdd - seg.bulge * 8.0 * sd * sd
        return pos, vel, acc

    def support_fraction(self, t: float, ramp: float) -> float:
        """Fraction of the weight share a carrier holds at ``t`` when supporting "per task".

        0 before the lift (the object rests on its support), rising smoothly (minimum-jerk
        over ``ramp`` s) from the start of the lift to 1, held through the carry, and falling
        smoothly to 0 over ``ramp`` s after the end of the lower (the object is set down).
        """
        t = float(t)
        t_lift, _ = self.step_bounds("lift")
        _, t_down = self.step_bounds("lower")
        if ramp <= 0.0:
            return 1.0 if t_lift <= t < t_down else 0.0
        up = float(min_jerk_unit((t - t_lift) / ramp)[0])
        down = float(min_jerk_unit((t - t_down) / ramp)[0])
        return up * (1.0 - down)


MOTION_FRACTION = 0.05
"""Movement onset/offset criterion: the step's speed crosses this fraction of its peak."""

MOTION_SMOOTH = 0.2
"""Width (s) of the centred moving average on the tool velocity before the criterion."""


def _centred_mean(x: np.ndarray, n: int) -> np.ndarray:
    if n <= 1:
        return x
    pad = n // 2
    xp = np.pad(x, (pad, n - 1 - pad), mode="edge")
    return np.convolve(xp, np.ones(n) / n, mode="valid")


def _crossing(t: np.ndarray, s: np.ndarray, thr: float, i: int, step: int) -> float:
    """Time where ``s`` first falls to ``thr`` walking from sample ``i`` by ``step`` (+-1),
    linearly interpolated; the end sample's time if it never does."""
    j = i
    while 0 <= j + step < s.size and s[j + step] > thr:
        j += step
    k = j + step
    if not 0 <= k < s.size:
        return float(t[j])
    w = (s[j] - thr) / (s[j] - s[k]) if s[j] != s[k] else 0.0
    return float(t[j] + w * (t[k] - t[j]))


def tool_motion_bounds(plan: TaskPlan, t, tool_velocity) -> dict[str, tuple[float, float]]:
    """Ground truth of the step segmentation: when the robot's TOOL moves in each step, s.

    For each step, the true tool velocity (``tool_velocity`` (n, 3), world, m/s, from the
    simulator's state; ``t`` (n,) s) is projected on the step's direction from the plan (+z
    for the lift, -z for the lower, the horizontal chord of the carry) and smoothed by a
    centred moving average of :data:`MOTION_SMOOTH` s (the jitter of the hands' and sensor's
    noise is not the step's motion); its peak is taken between the step's plan start and the
    next step's plan start (the motion lags the plan); the onset and offset are where this
    speed falls to :data:`MOTION_FRACTION` of the peak before and after it (the usual 5 %-of-
    peak-velocity movement criterion). Steps may overlap (a lower that begins before the
    carry has settled). See docs/equations.md, "Step segmentation (issue 16)".
    """
    tt = finite_array("t", t, (None,))
    v = finite_array("tool_velocity", tool_velocity, (tt.size, 3))
    if tt.size < 3:
        raise ParameterError("t", f"{tt.size} samples", "at least 3")
    n = max(1, int(round(MOTION_SMOOTH / float(np.median(np.diff(tt))))))
    steps = ("lift", "carry", "lower")
    starts = [plan.step_bounds(s)[0] for s in steps] + [np.inf]
    out = {}
    for k, step in enumerate(steps):
        d = plan.step_displacement(step)
        u = np.array([0.0, 0.0, np.sign(d[2])]) if step != "carry" else np.array([*d[:2], 0.0])
        u = u / np.linalg.norm(u)
        s = _centred_mean(v @ u, n)
        win = np.flatnonzero((tt >= starts[k]) & (tt < starts[k + 1]))
        if win.size == 0:
            raise ParameterError("t", f"[{tt[0]}, {tt[-1]}] s", f"covering the {step} step")
        i = int(win[np.argmax(s[win])])
        thr = MOTION_FRACTION * float(s[i])
        out[step] = (_crossing(tt, s, thr, i, -1), _crossing(tt, s, thr, i, +1))
    return out
