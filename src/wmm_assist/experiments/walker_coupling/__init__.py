"""Fig 6 (Sec. 7.2): the proposed VAC (vertical coupling G_xz) against the conventional VAC.

``config`` (:class:`CouplingConfig`), ``run`` (scenario, run, outputs), ``metrics`` (pure),
``headlines`` (report rows and notes). See :mod:`.run` for the scenario.
"""

from __future__ import annotations

from .config import CONFIG_CLASS, CouplingConfig
from .headlines import HEADLINES
from .metrics import coupling_metrics, speed_change
from .run import run

__all__ = ["CONFIG_CLASS", "HEADLINES", "CouplingConfig", "coupling_metrics", "run", "speed_change"]
