"""Figs 7, 8, 10 (Sec. 7.2): learning a gait (Algorithm 1) and personalisation (Algorithm 2).

``config`` (:class:`DmpConfig`), ``run`` (learning, personalisation, outputs;
``simulate_model`` for ``wmm-assist sim walker``), ``metrics`` (pure: effort, gait, loop
analysis, force oscillation), ``headlines`` (report rows and notes).
"""

from __future__ import annotations

from .config import CONFIG_CLASS, DmpConfig
from .headlines import HEADLINES
from .metrics import (
    REDUCTIONS,
    after_start_metrics,
    alt_metrics,
    effort_metrics,
    force_oscillation,
    force_swing,
    gait_metrics,
    loop_analysis,
    loop_margins,
    loop_metrics,
    no_sync_metrics,
    sweep_summary,
)
from .run import learn, personalise, phase_sweep, run, simulate_model

__all__ = [
    "CONFIG_CLASS",
    "HEADLINES",
    "REDUCTIONS",
    "DmpConfig",
    "after_start_metrics",
    "alt_metrics",
    "effort_metrics",
    "force_oscillation",
    "force_swing",
    "gait_metrics",
    "learn",
    "loop_analysis",
    "loop_margins",
    "loop_metrics",
    "no_sync_metrics",
    "personalise",
    "phase_sweep",
    "run",
    "simulate_model",
    "sweep_summary",
]
