"""Learning for the walker: the gait model from recordings (Algorithm 1) and the user's normal
handle forces (the safety layer's profile)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from ...core.errors import LearningError, RecordingError
from ...io.recording import Recording
from ...io.schema import validate_recording
from ...learning.dmp.gait import POSITION_KEYS, VELOCITY_KEYS, GaitParams, learn_gait
from ...learning.dmp.gait_model import GaitModel
from ...safety.falls import UserProfile


def _gait_peak_speed(model: GaitModel) -> float:
    """The learned gait's peak forward speed (m/s): the largest speed of one demonstrated gait
    (``m_demo`` over ``T_demo``), at least ``m_dot_ave``."""
    md = np.asarray(model.m_demo, dtype=float)
    v = float(model.m_dot_ave)
    if md.size >= 3 and model.t_demo > 0.0:
        vd = np.gradient(md, np.linspace(0.0, model.t_demo, md.size))
        if np.all(np.isfinite(vd)):
            v = max(v, float(np.max(vd)))
    return v if math.isfinite(v) and v > 0.0 else math.inf


def learn_user_profile(recordings) -> UserProfile:
    """The user's normal handle forces (:class:`~wmm_assist.safety.falls.UserProfile`) from
    learning-walk recordings (Recordings or paths with ``fx``, ``fz`` and optionally ``fy``
    columns, base frame, N); samples with ``-fz >= 5 N`` or ``|fx| >= 5 N`` count as hands on."""
    if isinstance(recordings, Recording | str | Path):
        items: Sequence = [recordings]
    else:
        items = list(recordings)
    if not items:
        raise RecordingError("no recordings given to learn the user's profile from")
    fx, fy, fz = [], [], []
    for item in items:
        rec = item if isinstance(item, Recording) else Recording.load(item)
        rec = validate_recording(rec, kind="walker", purpose="to learn the user's profile")
        x = np.asarray(rec["fx"], dtype=float)
        z = np.asarray(rec["fz"], dtype=float)
        y = np.asarray(rec["fy"], dtype=float) if "fy" in rec else np.zeros_like(x)
        fx.append(x)
        fy.append(y)
        fz.append(z)
    fx_a, fy_a, fz_a = (np.concatenate(v) for v in (fx, fy, fz))
    on = (-fz_a >= 5.0) | (np.abs(fx_a) >= 5.0)
    return UserProfile.from_walks(fx_a, fy_a, fz_a, on)


def learn_from_recordings(
    recordings: Recording | str | Path | Iterable[Recording | str | Path],
    params: GaitParams | None = None,
) -> GaitModel:
    """Algorithm 1 from learning-phase recordings (Recordings or CSV/Parquet paths).

    Each recording is validated as a walker recording (``t``, ``base_x`` or ``tool_x``, ``fx``,
    ``fz`` present and finite, ``t`` increasing) and passed to
    :func:`~wmm_assist.learning.dmp.gait.learn_gait`.

    Raises
    ------
    RecordingError
        No recordings, or one that fails validation.
    LearningError
        Too few gaits found (the message names any recording in which the safety layer stopped
        the walker: only the walking before such a stop is used).
    """
    if isinstance(recordings, Recording | str | Path):
        items: Sequence = [recordings]
    else:
        items = list(recordings)
    if not items:
        raise RecordingError("no recordings given to learn the walker gait from")
    recs, stops = [], []
    for i, item in enumerate(items):
        rec = item if isinstance(item, Recording) else Recording.load(item)
        rec = validate_recording(rec, kind="walker", purpose="to learn the walker gait")
        cut = _running_part(rec)
        if cut is None:
            recs.append(rec)
            continue
        t_stop, columns = cut
        stops.append(f"recording {i} at t = {t_stop:.2f} s")
        if columns["t"].size >= 8:
            recs.append(columns)
    try:
        if not recs:
            raise LearningError("found 0 complete gait(s): no recording with a walking walker")
        return learn_gait(recs, params)
    except LearningError as exc:
        if not stops:
            raise
        raise LearningError(
            f"{exc}; the safety layer stopped the walker during the learning walks"
            f" ({', '.join(stops)}): only the walking before a stop is learned from"
        ) from exc


def _running_part(rec) -> tuple[float, dict[str, np.ndarray]] | None:
    """``(t_stop, columns before it)`` when the controller's safety layer stopped the walker
    during ``rec`` (``ctrl_safety_emergency`` > 0.5 or ``ctrl_guard_mode`` >= 1 after the
    first tick), else None. A stopped walker does not walk the user's gait: its velocity is the
    brake's, not a gait, so only the walking before the stop is a demonstration."""
    t = np.asarray(rec["t"], dtype=float)
    flag = np.zeros(t.size, dtype=bool)
    if "ctrl_safety_emergency" in rec:
        flag |= np.nan_to_num(np.asarray(rec["ctrl_safety_emergency"], dtype=float)) > 0.5
    if "ctrl_guard_mode" in rec:
        flag[1:] |= np.nan_to_num(np.asarray(rec["ctrl_guard_mode"], dtype=float))[1:] >= 1
    hit = np.flatnonzero(flag)
    if hit.size == 0:
        return None
    k = int(hit[0])
    keep = {"t": t[:k]}
    for key in (*POSITION_KEYS, *VELOCITY_KEYS, "fz"):
        if key in rec:
            keep[key] = np.asarray(rec[key], dtype=float)[:k]
    return float(t[k]), keep


def load_model(path: str | Path) -> GaitModel:
    """Read a gait model written by :meth:`GaitModel.save` (``wmm-assist sim walker``)."""
    return GaitModel.load(path)


MODEL_CLASS = GaitModel
