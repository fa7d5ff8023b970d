"""Fig 11 (Sec. 7.2): emergency handling of the cooperative DMP (Algorithm 2, Steps 7-10).

``config`` (:class:`EmergencyConfig`), ``run`` (stumble, recovery, release, outputs),
``metrics`` (pure: reaction time, distance after the trigger, drift after release, the
latched stop and the soft resume),
``headlines`` (report rows and notes).
"""

from __future__ import annotations

from .config import CONFIG_CLASS, EmergencyConfig
from .headlines import HEADLINES
from .metrics import (
    brake_stop_bound,
    drift_sweep_summary,
    emergency_metrics,
    resume_metrics,
    variant_metrics,
)
from .run import release_sweep, run

__all__ = [
    "CONFIG_CLASS",
    "HEADLINES",
    "EmergencyConfig",
    "brake_stop_bound",
    "drift_sweep_summary",
    "emergency_metrics",
    "release_sweep",
    "resume_metrics",
    "run",
    "variant_metrics",
]
