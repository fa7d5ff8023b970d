"""Control-loop step costs: walker VAC (+ safety guard), classical admittance, orientation hold.

No peer: scipy.signal / python-control discretise a system but have no per-sample stateful step
of this kind, so only our own figures are reported. ``vac_step_np`` times the same VAC arithmetic
done with numpy 3-vectors, to show why the controllers use plain floats.
"""

from __future__ import annotations

import math

import numpy as np

from harness import Case
from wmm_assist.control import Admittance, AdmittanceParams, OrientationHold, WalkerVac, so3_exp
from wmm_assist.safety import SafetyGuard, SafetyLimits

DT = 0.01


def _wrenches(n: int = 1024) -> list[tuple[float, float, float, float]]:
    rng = np.random.default_rng(0)
    w = np.column_stack(
        [
            rng.normal(20.0, 10.0, n),
            rng.normal(0.0, 5.0, n),
            rng.normal(-30.0, 15.0, n),
            rng.normal(0.0, 1.0, n),
        ]
    )
    return [tuple(row) for row in w.tolist()]


def _vac_step():
    guard = SafetyGuard(WalkerVac(), SafetyLimits.walker())
    ws = _wrenches()
    state = {"k": 0}

    def fn():
        k = state["k"] = (state["k"] + 1) & 1023
        now = k * DT
        return guard.step(DT, ws[k], now, now)

    return fn


def _vac_raw():
    ctrl = WalkerVac()
    ws = _wrenches()
    state = {"k": 0}

    def fn():
        k = state["k"] = (state["k"] + 1) & 1023
        return ctrl.step(DT, ws[k])

    return fn


def _vac_numpy():
    """The same VAC channel update with numpy arrays (reference for the design choice)."""
    ws = np.array(_wrenches())
    pole = np.full(3, math.exp(-DT / 0.5))
    u0 = np.array([150.0, 150.0, 10.0])
    gain = np.array([2.0, 2.0, 0.2])
    fw = np.array([50.0, 50.0, 20.0])
    umin = 0.2 * u0
    state = {"k": 0, "u": np.zeros(3), "c": np.zeros(2)}
    pc = math.exp(-DT * 2.0)

    def fn():
        k = state["k"] = (state["k"] + 1) & 1023
        w = ws[k]
        f = w[[0, 1, 3]]
        ups = np.maximum(u0 - gain * np.minimum(np.abs(f), fw), umin)
        u = state["u"] = pole * state["u"] + (1.0 - pole) * f / ups
        c = state["c"] = pc * state["c"] + (1.0 - pc) * max(0.0, -w[2]) / 200.0
        out = u.copy()
        out[:2] = np.sign(u[:2]) * np.maximum(np.abs(u[:2]) - c, 0.0)
        return out

    return fn


def _admittance_step():
    ctrl = Admittance(AdmittanceParams.demonstration())
    ws = [w[:3] for w in _wrenches()]
    state = {"k": 0}

    def fn():
        k = state["k"] = (state["k"] + 1) & 1023
        return ctrl.step(DT, ws[k])

    return fn


def _orient_step():
    ctrl = OrientationHold(reference=np.eye(3))
    rng = np.random.default_rng(1)
    rots = [so3_exp(rng.normal(0.0, 0.3, 3)) for _ in range(256)]
    omegas = [rng.normal(0.0, 0.1, 3) for _ in range(256)]
    state = {"k": 0}

    def fn():
        k = state["k"] = (state["k"] + 1) & 255
        return ctrl.step(DT, rots[k], omegas[k])

    return fn


def cases() -> list[Case]:
    return [
        Case("vac_step", _vac_step(), repeats=20000),
        Case("vac_step_raw", _vac_raw(), repeats=20000),
        Case("vac_step_np", _vac_numpy(), repeats=5000),
        Case("admittance_step", _admittance_step(), repeats=20000),
        Case("orient_step", _orient_step(), repeats=5000),
    ]
