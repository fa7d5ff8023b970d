"""How long a joint stayed stalled at its torque limit in a recording (s): the measure behind
the torque-saturation stop times of docs/safety.md, on the logged columns.

A sample is stalled on joint ``i`` when ``|tau_i| >= fraction * limit_i`` and the joint's rate
(estimated from the logged positions, ``np.gradient(joint_i, t)``; the controller's monitor
uses the measured rate) misses the command ``cmd_joint_i`` by more than ``lag`` rad/s, as
:class:`~wmm_assist.safety.comanip.TorqueSaturation` counts it.
"""

from __future__ import annotations

import numpy as np

from ...safety.comanip import TorqueSaturationParams


def longest_stall_s(rec, params: TorqueSaturationParams | None = None) -> float:
    """The longest run of stalled samples on any one joint, s (0 when none; the run's length
    is counted in samples times the recording's median period)."""
    p = params or TorqueSaturationParams()
    t = np.asarray(rec["t"], dtype=float)
    if t.size < 2:
        return 0.0
    dt = float(np.median(np.diff(t)))
    best = 0
    for i, limit in enumerate(p.limits):
        tau = np.abs(np.asarray(rec[f"tau_{i + 1}"], dtype=float))
        rate = np.gradient(np.asarray(rec[f"joint_{i + 1}"], dtype=float), t)
        lag = np.abs(rate - np.asarray(rec[f"cmd_joint_{i + 1}"], dtype=float))
        stalled = (tau >= p.fraction * limit) & (lag > p.lag)
        best = max(best, _longest_run(stalled))
    return best * dt


def _longest_run(mask: np.ndarray) -> int:
    """The longest run of True in a boolean array."""
    if not mask.any():
        return 0
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return int((ends - starts).max())
