"""DMP benchmarks: fitting one gait (eqs 20-22) and one cooperative-DMP control tick.

Peers (same run): movement_primitives ``DMP.imitate`` and ``DMP.step``.
"""

from __future__ import annotations

import numpy as np

from harness import Case
from wmm_assist.learning.dmp.cooperative import CooperativeDmp
from wmm_assist.learning.dmp.dmp import Dmp, DmpParams
from wmm_assist.learning.dmp.gait import GaitParams, learn_gait

T_DEMO = 2.25
DT = 0.01
P = 225
N = 12


def _gait(t: np.ndarray) -> np.ndarray:
    w = 2.0 * np.pi / T_DEMO
    return 0.174 * t + 0.08 / w * (1.0 - np.cos(w * t)) + 0.015 / w * (1.0 - np.cos(2 * w * t))


def cases() -> list[Case]:
    t = np.linspace(0.0, T_DEMO, P)
    y = _gait(t)
    dmp = Dmp(DmpParams(n_basis=N))

    def fit():
        return dmp.fit(t, y)

    out = [Case("dmp_fit", fit, peer=None, repeats=2000)]
    tt = np.arange(0.0, 20.0, DT)
    model = learn_gait({"t": tt, "x": _gait(tt)}, GaitParams())
    ctrl = CooperativeDmp(model)
    ctrl.reset(0.0)
    state = {"k": 0}

    def tick():
        k = state["k"] = state["k"] + 1
        if k % 2000 == 0:
            ctrl.reset(0.0)
        return ctrl.step(DT, 0.02, 6.0, -10.0)

    coop = Case("coop_dmp_step", tick, repeats=5000)
    try:
        from movement_primitives.dmp import DMP
    except ImportError:  # peer missing: time ours alone
        return out + [coop]
    mp = DMP(n_dims=1, execution_time=T_DEMO, dt=DT, n_weights_per_dim=N)
    y2 = y[:, None]

    def mp_fit():
        mp.imitate(t, y2)

    out[0].peer, out[0].peer_fn = "movement_primitives imitate", mp_fit
    mp.imitate(t, y2)
    mp_run = DMP(n_dims=1, execution_time=T_DEMO, dt=DT, n_weights_per_dim=N)
    mp_run.imitate(t, y2)
    mp_run.configure(start_y=y2[0], goal_y=y2[-1])
    last = {"y": y2[0].copy(), "yd": np.zeros(1), "k": 0}

    def mp_step():
        last["k"] += 1
        if last["k"] % 200 == 0:
            mp_run.reset()
        last["y"], last["yd"] = mp_run.step(last["y"], last["yd"])

    coop.peer, coop.peer_fn = "movement_primitives step", mp_step
    return out + [coop]
