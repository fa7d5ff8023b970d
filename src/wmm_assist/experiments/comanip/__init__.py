"""Sec 7.3, Figs 15-20: heavy-object co-manipulation learned from demonstration.

``config`` (:class:`ComanipConfig`), ``scenario`` (scene, people, one demonstration, one
reproduction), ``run`` (per mass: demonstrate, split, learn, reproduce, outputs;
``simulate_model`` for ``wmm-assist sim comanip``), ``metrics`` (pure: target errors, force and
velocity MAE, split errors), ``headlines`` (report rows and notes).
"""

from __future__ import annotations

from .config import CONFIG_CLASS, ComanipConfig
from .headlines import HEADLINES
from .metrics import (
    TARGET_AXES,
    carry_profiles,
    reproduction_metrics,
    skill_metrics,
    split_errors,
    step_forces,
    target_errors,
)
from .run import demo_seed, run, simulate_model
from .scenario import demonstrate, reproduce, start_configuration

__all__ = [
    "CONFIG_CLASS",
    "HEADLINES",
    "TARGET_AXES",
    "ComanipConfig",
    "carry_profiles",
    "demo_seed",
    "demonstrate",
    "reproduce",
    "reproduction_metrics",
    "run",
    "simulate_model",
    "skill_metrics",
    "split_errors",
    "start_configuration",
    "step_forces",
    "target_errors",
]
