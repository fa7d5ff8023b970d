"""What a gait model was learned from, and whether it looks like steady walking.

:func:`diagnose_gait` re-segments each learning recording the way Algorithm 1 did and reports,
per recording, the gaits found, their period (mean and coefficient of variation), their speed,
the time spent standing still, and the velocity's dominant period (autocorrelation). Warnings
name what does not look like steady walking:

- fewer than ``min_gaits`` complete gaits in a recording;
- gait periods that vary by more than ``max_period_cv`` (steady walking of older adults varies
  by a few per cent stride to stride: Hausdorff 2005, J NeuroEng Rehabil 2:19, reports stride-time
  CVs of about 2-4 % in healthy older adults, higher in fallers);
- a learned period that disagrees with the velocity's dominant period by more than
  ``max_period_mismatch`` (e.g. a doubled period: two pushes taken as one gait);
- a walk whose two halves have dominant periods more than ``max_period_mismatch`` apart (a
  walk at two paces, which one period cannot describe);
- complete gaits that cover less than ``min_coverage`` of the recording (stretches that are
  not walking, or gaits of another period that the segmentation skipped);
- more than ``max_still_fraction`` of the recording standing still (stops, an emergency, letting
  go: not a learning walk);
- a fit residual above ``max_relative_residual`` of the forcing term's own RMS.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...core.validation import positive, positive_int
from ...learning.dmp.gait import GaitParams, estimate_period, segment_gaits
from ...learning.dmp.gait_model import GaitModel

_POSITION = ("x", "base_x", "tool_x")
_VELOCITY = ("x_dot", "base_vx", "tool_vx")


@dataclass(frozen=True)
class DiagnosisParams:
    """Thresholds of :func:`diagnose_gait` (see the module docstring)."""

    min_gaits: int = 2
    max_period_cv: float = 0.15
    max_period_mismatch: float = 0.25
    min_coverage: float = 0.6
    still_speed: float = 0.02  # m/s
    max_still_fraction: float = 0.2
    max_relative_residual: float = 0.5

    def __post_init__(self):
        positive_int("min_gaits", self.min_gaits)
        for name in (
            "max_period_cv",
            "max_period_mismatch",
            "min_coverage",
            "still_speed",
            "max_still_fraction",
            "max_relative_residual",
        ):
            positive(name, getattr(self, name))


@dataclass(frozen=True)
class RecordingDiagnosis:
    """One learning recording as Algorithm 1 saw it (times in s, speeds in m/s)."""

    label: str
    duration: float
    n_gaits: int
    period_mean: float
    period_cv: float
    speed_mean: float
    period_acf: float
    still_fraction: float
    coverage: float
    warnings: tuple[str, ...] = field(default=())


@dataclass(frozen=True)
class GaitDiagnosis:
    """All recordings, the model's own figures and every warning."""

    recordings: tuple[RecordingDiagnosis, ...]
    t_demo: float
    m_dot_ave: float
    residual: float
    relative_residual: float
    warnings: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.warnings


def _column(rec: Mapping, names: Sequence[str]) -> np.ndarray | None:
    for n in names:
        if n in getattr(rec, "names", rec):
            return np.asarray(rec[n], dtype=float)
    return None


def _label(rec, i: int) -> str:
    meta = getattr(rec, "metadata", None) or {}
    source = meta.get("source") or meta.get("path")
    return Path(str(source)).name if source else f"recording {i + 1}"


def _relative_residual(model: GaitModel) -> float:
    """The fit's RMS residual over the RMS of the fitted forcing term (scale-free)."""
    f = model.forcing(np.linspace(0.0, model.duration, max(model.m_demo.size, 2)))
    scale = float(np.sqrt(np.mean(f**2)))
    return model.residual / scale if scale > 0 else math.inf


def _half_periods(t: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """The velocity's dominant period (s) in each half of a walk (NaN where none is found)."""
    tu = np.linspace(t[0], t[-1], t.size)
    vu = np.interp(tu, t, v)
    mid = t.size // 2
    return estimate_period(tu[:mid], vu[:mid]), estimate_period(tu[mid:], vu[mid:])


def diagnose_gait(
    recordings: Sequence[Mapping],
    model: GaitModel,
    gait_params: GaitParams | None = None,
    params: DiagnosisParams | None = None,
) -> GaitDiagnosis:
    """Diagnose the learning walks behind ``model`` (see the module docstring)."""
    gp = gait_params or GaitParams()
    p = params or DiagnosisParams()
    rows = []
    for i, rec in enumerate(recordings):
        t = np.asarray(rec["t"], dtype=float)
        x = _column(rec, _POSITION)
        v = _column(rec, _VELOCITY)
        if v is None:
            v = np.gradient(x, t)
        seg = segment_gaits(t, x, v, gp.segment)
        periods = np.asarray(seg.periods, dtype=float)
        n = int(periods.size)
        pm = float(periods.mean()) if n else math.nan
        cv = float(periods.std() / pm) if n > 1 else math.nan
        speed = float(np.sum(seg.displacement) / np.sum(periods)) if n else math.nan
        duration = float(t[-1] - t[0])
        dt = np.diff(t)
        still = float(np.sum(dt[np.abs(v[1:]) < p.still_speed]) / duration) if duration else 0.0
        acf = seg.period_acf
        if not math.isfinite(acf):
            tu = np.linspace(t[0], t[-1], t.size)
            acf = estimate_period(tu, np.interp(tu, t, v))
        warn = []
        label = _label(rec, i)
        if n < p.min_gaits:
            warn.append(f"{label}: {n} complete gait(s) found, fewer than {p.min_gaits}")
        if n > 1 and cv > p.max_period_cv:
            warn.append(
                f"{label}: gait periods vary by {cv:.0%} (steady walking: a few %; "
                f"limit {p.max_period_cv:.0%})"
            )
        if math.isfinite(acf) and acf > 0 and n:
            mismatch = abs(pm - acf) / acf
            if mismatch > p.max_period_mismatch:
                warn.append(
                    f"{label}: the gaits' period {pm:.2f} s disagrees with the velocity's "
                    f"dominant period {acf:.2f} s by {mismatch:.0%}"
                )
        halves = _half_periods(t, v)
        if all(math.isfinite(h) and h > 0 for h in halves):
            change = abs(halves[1] - halves[0]) / min(halves)
            if change > p.max_period_mismatch:
                warn.append(
                    f"{label}: the walk changes its period, {halves[0]:.2f} s in its first "
                    f"half and {halves[1]:.2f} s in its second ({change:.0%}): not one steady gait"
                )
        coverage = float(np.sum(periods) / duration) if duration else 0.0
        if n and coverage < p.min_coverage:
            warn.append(
                f"{label}: the {n} gait(s) found cover {coverage:.0%} of the recording "
                f"(limit {p.min_coverage:.0%}): part of it is not walking at this period"
            )
        if still > p.max_still_fraction:
            warn.append(
                f"{label}: standing still {still:.0%} of the time (stops, a stumble or letting "
                "go: not a steady learning walk)"
            )
        rows.append(
            RecordingDiagnosis(label, duration, n, pm, cv, speed, acf, still, coverage, tuple(warn))
        )
    rel = _relative_residual(model)
    warnings = [w for r in rows for w in r.warnings]
    if rel > p.max_relative_residual:
        warnings.append(
            f"the DMP fit's residual is {rel:.0%} of the forcing term (limit "
            f"{p.max_relative_residual:.0%}): the gaits averaged do not share one shape"
        )
    return GaitDiagnosis(
        tuple(rows), model.t_demo, model.m_dot_ave, model.residual, rel, tuple(warnings)
    )
