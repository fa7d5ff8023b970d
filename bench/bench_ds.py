"""Stable LPV dynamical system (issue 16): one velocity query and the fit.

- ``ds_velocity``: ``LpvDs.velocity(x)`` for one 3-D position, K = 10, against our own GMR
  ``query`` (position -> velocity) with the same K on the same data: the unconstrained model the
  DS replaces.
- ``ds_fit``: ``fit`` on four noisy 3 s demonstrations of a helix segment at 100 Hz (about 1200
  samples, 3-D), default ``DSParams`` (K = 10), no peer.
- ``ds_rollout``: a full 10 ms RK4 rollout from a demonstration's start to 1 % of the size.
"""

from __future__ import annotations

import numpy as np

from harness import Case
from wmm_assist.learning.ds import DSParams, as_demonstrations, fit
from wmm_assist.learning.mixture.gmm import GMMParams, fit_gmm
from wmm_assist.learning.mixture.gmr import GMR


def helix_demonstrations(n: int = 4, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` minimum-jerk-timed 3/4 helix turns (r = 0.3 m, rise 0.4 m) with noise (m, s)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        T = 3.0 * rng.uniform(0.9, 1.1)
        t = np.arange(0.0, T + 1e-9, 0.01)
        s = t / T
        s = 10 * s**3 - 15 * s**4 + 6 * s**5
        th = 1.5 * np.pi * s
        x = np.column_stack([0.3 * np.cos(th), 0.3 * np.sin(th), 0.4 * s])
        x = x + np.outer(1.0 - s, rng.normal(0.0, 0.02, 3)) + rng.normal(0.0, 6e-4, x.shape)
        out.append((x, t))
    return out


def cases() -> list[Case]:
    demos = helix_demonstrations()
    params = DSParams()
    model = fit(demos, params)
    D = as_demonstrations(demos)
    X = np.vstack([d.positions for d in D])
    V = np.vstack([d.velocities for d in D])
    gmr = GMR(fit_gmm(np.hstack([X, V]), GMMParams(n_components=params.n_components)), [0, 1, 2])
    x = X[300] + 0.003
    x0 = demos[0][0][0]
    path, reached = model.rollout(x0, dt=0.01, max_time=30.0)
    print(
        f"ds: {X.shape[0]} samples, K={model.n_components}, rollout {len(path) - 1} steps "
        f"(reached {reached}), fit info {model.info}",
        flush=True,
    )
    return [
        Case(
            "ds_velocity",
            lambda: model.velocity(x),
            unit="us",
            peer="our GMR query (same K)",
            peer_fn=lambda: gmr.query(x),
            repeats=5000,
        ),
        Case("ds_fit", lambda: fit(demos, params), unit="us", repeats=5),
        Case("ds_rollout", lambda: model.rollout(x0, dt=0.01, max_time=30.0), repeats=10),
    ]
