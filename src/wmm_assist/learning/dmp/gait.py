"""Gait segmentation and Algorithm 1 (learning one walking gait with a DMP).

The paper cut its recordings into gaits by hand (Algorithm 1, step 2). Here the cut is automatic
(:mod:`.gait_period`, docs/equations.md "Gait period and segmentation"): the start transient is
dropped, the gait period comes from the normalised square difference function of the detrended
velocity (the smallest-lag key maximum near the highest, so a multiple of the period is never
taken for it), and the gait boundaries are the minima (or maxima) of the velocity minus its
one-period moving average, one period apart, each refined by a parabola through its three
samples. Manual boundaries are accepted as well.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ...core.errors import LearningError, ParameterError, RecordingError
from ...core.validation import finite_array, in_range, positive, positive_int
from .dmp import DmpParams, default_basis, design_matrix
from .fit import fit_weights, forcing_targets
from .gait_model import GaitModel
from .gait_period import find_boundaries, moving_average, period_clarity, steady_start

POSITION_KEYS = ("x", "base_x", "tool_x")
VELOCITY_KEYS = ("x_dot", "base_vx", "tool_vx")


@dataclass(frozen=True)
class SegmentParams:
    """How gaits are found in a recording.

    Parameters
    ----------
    min_period, max_period : float
        Search range of the gait period (s).
    period_tolerance : float
        A gait is complete when its duration is within this fraction of the detected period.
    boundary : {"min", "max"}
        Cut at velocity minima (default) or maxima.
    smooth : float
        Moving-average window before boundary detection, as a fraction of the period.
    prominence : float
        Minimum prominence of a boundary extremum, as a fraction of the 5-95 % range of the
        velocity's gait oscillation (the velocity minus its one-period moving average) over the
        steady part.
    min_gaits : int
        Fewest complete gaits (over all recordings) to learn from.
    steady_level : float
        The steady part of a walk starts when the velocity first reaches this fraction of its
        median over the recording's second half (0 keeps the whole recording).
    harmonic_ratio : float
        The period is the smallest-lag key maximum of the NSDF reaching this fraction of the
        highest one (McLeod & Wyvill's ``k``).
    """

    min_period: float = 0.5
    max_period: float = 5.0
    period_tolerance: float = 0.3
    boundary: str = "min"
    smooth: float = 0.1
    prominence: float = 0.2
    min_gaits: int = 2
    steady_level: float = 0.9
    harmonic_ratio: float = 0.5

    def __post_init__(self):
        positive("min_period", self.min_period)
        positive("max_period", self.max_period)
        if self.max_period <= self.min_period:
            raise ParameterError("max_period", self.max_period, f"> min_period={self.min_period}")
        in_range("period_tolerance", self.period_tolerance, 0.0, 1.0, low_open=True)
        in_range("smooth", self.smooth, 0.0, 1.0)
        in_range("prominence", self.prominence, 0.0, 1.0)
        positive_int("min_gaits", self.min_gaits, 1)
        in_range("steady_level", self.steady_level, 0.0, 1.0)
        in_range("harmonic_ratio", self.harmonic_ratio, 0.0, 1.0, low_open=True)
        if self.boundary not in ("min", "max"):
            raise ParameterError("boundary", self.boundary, "'min' or 'max'")


@dataclass(frozen=True)
class GaitParams:
    """Parameters of Algorithm 1.

    Parameters
    ----------
    dmp : DmpParams
        The DMP to fit (Table 1 defaults).
    segment : SegmentParams
    combine : {"mean", "all"}
        Fit the average of the resampled gaits (default) or all gaits in one regression.
    attractor : {"moving", "final"}
        ``g_demo`` in eq 20. ``"moving"`` (default): the attractor
        ``m_dot_ave (s + tau / beta_n)`` that eq 17 produces during steady walking, so the cloned
        gait is reproduced by the cooperative DMP. ``"final"``: the gait's final point (Sec. 5.2
        as printed); cloned under the moving attractor it distorts the gait and pushes the
        walker backwards at each gait start (docs/equations.md).
    period : {"walks", "gaits"}
        ``T_demo``. ``"walks"`` (default): the mean over the recordings of each one's period
        (its NSDF period; the mean of its gaits when its boundaries were given), so every walk
        counts once and a gait cut short or long at a ringing velocity minimum does not bias it.
        ``"gaits"``: the mean duration of all complete gaits (0.5.0 and before).
    """

    dmp: DmpParams = field(default_factory=DmpParams)
    segment: SegmentParams = field(default_factory=SegmentParams)
    combine: str = "mean"
    attractor: str = "moving"
    period: str = "walks"

    def __post_init__(self):
        if self.combine not in ("mean", "all"):
            raise ParameterError("combine", self.combine, "'mean' or 'all'")
        if self.period not in ("walks", "gaits"):
            raise ParameterError("period", self.period, "'walks' or 'gaits'")
        if self.attractor not in ("final", "moving"):
            raise ParameterError("attractor", self.attractor, "'final' or 'moving'")


@dataclass(frozen=True)
class GaitSegmentation:
    """Gaits found in one recording.

    Attributes
    ----------
    bounds : array, shape (n_gaits, 2)
        Start and end time of each complete gait (s).
    periods : array, shape (n_gaits,)
        Their durations (s).
    period_acf : float
        Period from the velocity's NSDF (s, :func:`estimate_period`); NaN when boundaries were
        given.
    displacement : array, shape (n_gaits,)
        Distance covered in each gait (m).
    """

    bounds: np.ndarray
    periods: np.ndarray
    period_acf: float
    displacement: np.ndarray


def estimate_period(
    t,
    v,
    min_period: float = 0.5,
    max_period: float = 5.0,
    *,
    steady_level: float = 0.9,
    harmonic_ratio: float = 0.5,
) -> float:
    """Gait period (s) of a walker velocity signal.

    The start transient is dropped (:func:`~.gait_period.steady_start`), a least-squares line is
    removed, and the period is the smallest-lag key maximum of the normalised square difference
    function within ``harmonic_ratio`` of the highest, with a lag in ``[min_period,
    max_period]`` (at most half the steady part), refined by a parabola. ``t`` must be uniformly
    sampled, shape (n,) like ``v`` (m/s).
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    return _period(t, v, steady_start(v, steady_level), min_period, max_period, harmonic_ratio)


def _period(t, v, i0: int, min_period, max_period, harmonic_ratio, load=None) -> float:
    """The velocity's period; with ``load`` (the vertical force, N, like ``v``), the period of
    the clearer of the two (docs/equations.md, "Gait period and segmentation")."""
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not np.std(v) > 1e-6 * max(abs(float(v.mean())), 1e-3) or v.size - i0 < 3:
        raise LearningError("the velocity is constant: no gait to detect")
    args = (dt, min_period, max_period, harmonic_ratio)
    period, clarity = _period_clarity(v[i0:], *args)
    if load is not None and np.std(load[i0:]) > 0.0:
        try:
            p_load, c_load = _period_clarity(load[i0:], *args)
        except LearningError:  # no periodic load: the velocity's period
            return period
        if c_load > clarity:
            return p_load
    return period


def _period_clarity(y, dt, min_period, max_period, harmonic_ratio) -> tuple[float, float]:
    # a first estimate with a least-squares line removed (or, when that finds no period, e.g.
    # a long stop inside the walk, the moving average over the longest period), then again with
    # the one-period moving average removed (a drift or a stop does not dominate the NSDF)
    ts = np.arange(y.size) * dt
    try:
        y = y - np.polyval(np.polyfit(ts, y, 1), ts)
        p0 = period_clarity(y, dt, min_period, max_period, harmonic_ratio)
    except LearningError:
        y = y - moving_average(y, max(1, int(round(max_period / dt))))
        p0 = period_clarity(y, dt, min_period, max_period, harmonic_ratio)
    y1 = y - moving_average(y, max(1, int(round(p0[0] / dt))))
    try:
        return period_clarity(y1, dt, min_period, max_period, harmonic_ratio)
    except LearningError:
        return p0


def segment_gaits(
    t, x, x_dot=None, params: SegmentParams | None = None, boundaries=None, load=None
) -> GaitSegmentation:
    """Cut one walker recording into gaits.

    Parameters
    ----------
    t : array, shape (n,)
        Strictly increasing times (s); resampled to a uniform grid when jittered.
    x : array, shape (n,)
        Walker position along its walking direction (m).
    x_dot : array, shape (n,), optional
        Walker velocity (m/s); default finite differences of ``x``.
    params : SegmentParams
    boundaries : array, shape (k,), optional
        Manual gait boundaries (s); consecutive pairs are taken as gaits, no tolerance check.
    load : array, shape (n,), optional
        The person's vertical force on the handle (N, e.g. ``fz``): when its periodicity is
        clearer than the velocity's, the period comes from it (the boundaries stay on the
        velocity).
    """
    params = params or SegmentParams()
    t, x, v, load = _uniform(t, x, x_dot, load)
    if boundaries is not None:
        b = finite_array("boundaries", boundaries, (None,))
        if b.size < 2 or not np.all(np.diff(b) > 0) or b[0] < t[0] or b[-1] > t[-1]:
            raise ParameterError(
                "boundaries", b, f"at least 2 increasing times within [{t[0]}, {t[-1]}] s"
            )
        bounds = np.column_stack([b[:-1], b[1:]])
        period = math.nan
    else:
        i0 = steady_start(v, params.steady_level)
        p = params
        period = _period(t, v, i0, p.min_period, p.max_period, p.harmonic_ratio, load)
        bounds = find_boundaries(
            t,
            v,
            period,
            i0,
            boundary=p.boundary,
            smooth=p.smooth,
            prominence=p.prominence,
            tolerance=p.period_tolerance,
        )
    disp = np.interp(bounds[:, 1], t, x) - np.interp(bounds[:, 0], t, x)
    return GaitSegmentation(bounds, bounds[:, 1] - bounds[:, 0], period, disp)


def learn_gait(recordings, params: GaitParams | None = None, boundaries=None) -> GaitModel:
    """Algorithm 1 end to end: segment, average, resample, fit (eqs 20-22).

    Parameters
    ----------
    recordings : a recording or a sequence of them
        Each is a mapping-like object (e.g. :class:`~wmm_assist.io.recording.Recording` or a
        dict) with a time column ``"t"`` (s), a position column (the first of
        ``"x"``, ``"base_x"``, ``"tool_x"``; m) and optionally a velocity column (the first of
        ``"x_dot"``, ``"base_vx"``, ``"tool_vx"``; m/s), walking along +x.
    params : GaitParams
    boundaries : sequence of (array or None), optional
        Manual gait boundaries per recording (s); None entries are segmented automatically.

    Returns
    -------
    GaitModel
        Weights, basis, ``T_demo`` (the gait period, ``params.period``), ``m_dot_ave`` (total distance over total
        duration of the complete gaits) and the periods found.

    Raises
    ------
    LearningError
        Fewer than ``params.segment.min_gaits`` complete gaits over all recordings (a recording
        in which no period is found contributes none; the message says why), or a
        rank-deficient fit.
    """
    params = params or GaitParams()
    recs = [recordings] if _is_recording(recordings) else list(recordings)
    if not recs:
        raise LearningError("no recordings given")
    if boundaries is None:
        boundaries = [None] * len(recs)
    if len(boundaries) != len(recs):
        raise ParameterError(
            "boundaries", len(boundaries), f"one entry per recording ({len(recs)})"
        )
    pieces = []  # (t, x, bounds) per recording
    why = []  # recordings without a gait, and why
    for i, (rec, b) in enumerate(zip(recs, boundaries, strict=True)):
        t, x, v, load = _columns(rec, i)
        try:
            seg = segment_gaits(t, x, v, params.segment, b, load)
        except LearningError as exc:  # one walk without a gait: learn from the others
            why.append(f"recording {i}: {exc}")
            continue
        pieces.append((t, x, seg))
    periods = np.concatenate([s.periods for _, _, s in pieces] + [np.empty(0)])
    if periods.size < params.segment.min_gaits:
        raise LearningError(
            f"found {periods.size} complete gait(s), need at least {params.segment.min_gaits}"
            + (f" ({'; '.join(why)})" if why else "")
        )
    disp = np.concatenate([s.displacement for _, _, s in pieces])
    t_demo = _t_demo([s for _, _, s in pieces], periods, params.period)
    m_dot_ave = float(disp.sum() / periods.sum())
    dp = params.dmp
    n_samples = int(round(t_demo / dp.delta_t))
    if n_samples < max(dp.n_basis, 3):
        raise LearningError(
            f"the gait has {n_samples} samples (T_demo={t_demo:.3f} s, delta_t={dp.delta_t} s),"
            f" fewer than the {dp.n_basis} basis functions"
        )
    u = np.linspace(0.0, 1.0, n_samples)
    gaits = []
    for t, x, seg in pieces:
        for t0, t1 in seg.bounds:
            gaits.append(np.interp(t0 + u * (t1 - t0), t, x) - np.interp(t0, t, x))
    gaits = np.asarray(gaits)
    m_demo = gaits.mean(axis=0)
    s = u * t_demo
    r = s / dp.tau
    duration = float(r[-1])
    centres, widths = default_basis(dp, duration)
    phi = design_matrix(r, dp, duration, centres, widths)
    targets = m_demo[None, :] if params.combine == "mean" else gaits
    fs = []
    for g in targets:
        goal = None
        if params.attractor == "moving":
            goal = m_dot_ave * (s + dp.tau / dp.beta_n)
        fs.append(forcing_targets(s, g, dp, goal)[0])
    f = np.concatenate(fs)
    phi_all = np.tile(phi, (len(fs), 1))
    w = fit_weights(phi_all, f, dp)
    residual = float(np.sqrt(np.mean((phi_all @ w.T - f) ** 2)))
    return GaitModel(
        params=dp,
        weights=w[0],
        centres=centres,
        widths=widths,
        t_demo=t_demo,
        m_dot_ave=m_dot_ave,
        periods=periods,
        m_demo=m_demo,
        attractor=params.attractor,
        residual=residual,
    )


def _t_demo(segmentations, periods, how: str) -> float:
    """``T_demo`` (s): the mean of the walks' own periods, or of all complete gaits."""
    if how == "gaits":
        return float(periods.mean())
    # a recording cut by hand has no NSDF period, but at least one gait
    walks = [
        s.period_acf if math.isfinite(s.period_acf) else float(s.periods.mean())
        for s in segmentations
    ]
    return float(np.mean(walks))


def _uniform(t, x, x_dot, load=None):
    t = finite_array("t", t, (None,))
    x = finite_array("x", x, (t.size,))
    if t.size < 8 or not np.all(np.diff(t) > 0):
        raise RecordingError("a walker recording needs >= 8 samples with strictly increasing t")
    v = np.gradient(x, t) if x_dot is None else finite_array("x_dot", x_dot, (t.size,))
    if load is not None:
        load = finite_array("load", load, (t.size,))
    dts = np.diff(t)
    dt = float(np.median(dts))
    if np.ptp(dts) > 1e-6 * dt:
        tu = t[0] + dt * np.arange(int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)
        x, v = np.interp(tu, t, x), np.interp(tu, t, v)
        load = None if load is None else np.interp(tu, t, load)
        t = tu
    return t, x, v, load


def _is_recording(obj) -> bool:
    return hasattr(obj, "__getitem__") and hasattr(obj, "__contains__") and "t" in obj


def _columns(rec, i: int):
    if not _is_recording(rec):
        raise RecordingError(f"recording {i} has no time column 't'")
    pos = next((k for k in POSITION_KEYS if k in rec), None)
    if pos is None:
        raise RecordingError(f"recording {i} has none of the position columns {POSITION_KEYS}")
    vel = next((k for k in VELOCITY_KEYS if k in rec), None)
    load = np.asarray(rec["fz"], dtype=float) if "fz" in rec else None
    return (
        np.asarray(rec["t"], dtype=float),
        np.asarray(rec[pos], dtype=float),
        None if vel is None else np.asarray(rec[vel], dtype=float),
        load if load is not None and np.all(np.isfinite(load)) else None,
    )


__all__: Sequence[str] = (
    "GaitParams",
    "GaitSegmentation",
    "SegmentParams",
    "estimate_period",
    "learn_gait",
    "segment_gaits",
)
