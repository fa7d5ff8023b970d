"""Learning for the walker: the gait model from recordings (Algorithm 1) and the user's normal
handle forces (the safety layer's profile)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from ...core.errors import RecordingError
from ...io.recording import Recording
from ...io.schema import validate_recording
from ...learning.dmp.gait import GaitParams, learn_gait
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
        Too few gaits found.
    """
    if isinstance(recordings, Recording | str | Path):
        items: Sequence = [recordings]
    else:
        items = list(recordings)
    if not items:
        raise RecordingError("no recordings given to learn the walker gait from")
    recs = []
    for item in items:
        rec = item if isinstance(item, Recording) else Recording.load(item)
        recs.append(validate_recording(rec, kind="walker", purpose="to learn the walker gait"))
    return learn_gait(recs, params)


def load_model(path: str | Path) -> GaitModel:
    """Read a gait model written by :meth:`GaitModel.save` (``wmm-assist sim walker``)."""
    return GaitModel.load(path)


MODEL_CLASS = GaitModel
