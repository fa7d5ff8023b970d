"""Sec. 7.3 (Figs 12-13): null-space optimisation of the force capability, then payload holds.

``config`` (:class:`CapabilityConfig`), ``run`` (optimisation, holds, outputs), ``metrics``
(pure: hold analysis, the experiment's metrics), ``headlines`` (report rows and notes).
"""

from __future__ import annotations

from .config import CONFIG_CLASS, NAME, CapabilityConfig
from .headlines import HEADLINES
from .metrics import SATURATION_TOL, analyse_hold, capability_metrics
from .run import ZeroRateHold, chain_points, run

__all__ = [
    "CONFIG_CLASS",
    "HEADLINES",
    "NAME",
    "SATURATION_TOL",
    "CapabilityConfig",
    "ZeroRateHold",
    "analyse_hold",
    "capability_metrics",
    "chain_points",
    "run",
]
