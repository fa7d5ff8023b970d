"""A cheap study for checking the engine: each person is a mass-spring-damper (the arm of a
user holding a handle, reduced to one axis), with a step in the hand's set point.

Prior: mass ``m`` ~ U(1, 5) kg, stiffness ``k`` ~ U(150, 800) N/m, damping ``c`` ~ U(15, 60)
Ns/m. Scenario ``step``: a unit step simulated with semi-implicit Euler (``dt`` = 1 ms, ``t_end``
s); metrics ``overshoot_rel``, ``settling_time_s`` (2 % band), ``final_error``. Scenario
``analytic``: ``damping_ratio`` and ``natural_frequency_hz`` from the parameters, and the
overshoot predicted for an underdamped second-order system, ``exp(-pi z / sqrt(1 - z^2))``.

Config keys (all optional): ``t_end`` (s, default 1.5), ``fail_people`` (person indices whose
``analytic`` scenario raises, to test failure handling), ``sleep_s`` (a pause per person, to
test interruption), ``die_people`` (person indices whose process exits hard, once per
``die_marker`` directory), ``inf_people`` (person indices whose ``final_error`` is infinite, as a
step that never ends, to test how statistics and reports carry infinities).
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ParameterError
from .seeds import prior_rng
from .spec import Goal, PersonContext, Study

SCENARIOS = ("step", "analytic")
_KEYS = {"t_end", "fail_people", "sleep_s", "die_people", "die_marker", "inf_people"}


def build(config: dict[str, Any]) -> Study:
    unknown = set(config) - _KEYS
    if unknown:
        raise ParameterError("synthetic config", sorted(unknown), f"keys among {sorted(_KEYS)}")
    t_end = float(config.get("t_end", 1.5))
    if not 0.05 <= t_end <= 60.0:
        raise ParameterError("t_end", t_end, "0.05 to 60 s")
    fail = {int(p) for p in config.get("fail_people", ())}
    die = {int(p) for p in config.get("die_people", ())}
    infinite = {int(p) for p in config.get("inf_people", ())}
    sleep_s = float(config.get("sleep_s", 0.0))
    marker = config.get("die_marker")

    def run(params: dict[str, Any], ctx: PersonContext):
        if sleep_s:
            time.sleep(sleep_s)
        if ctx.person in die and marker:
            flag = Path(marker) / f"died_{ctx.person}"
            if not flag.exists():
                flag.parent.mkdir(parents=True, exist_ok=True)
                flag.write_text("1")
                os._exit(3)
        t, x = step_response(
            params["mass_kg"], params["stiffness_N_m"], params["damping_Ns_m"], t_end
        )
        if ctx.record_dir is not None:
            from ..io.recording import Recording

            ctx.record_dir.mkdir(parents=True, exist_ok=True)
            Recording({"t": t, "x": x}, {"source": "synthetic study"}).save(
                ctx.record_dir / "step.parquet", overwrite=True
            )
        row = step_metrics(t, x)
        if ctx.person in infinite:
            row["final_error"] = math.inf
        yield {"scenario": "step", **row}
        if ctx.person in fail:
            raise RuntimeError(f"synthetic failure of person {ctx.person}")
        z, wn = _zeta_wn(params)
        yield {
            "scenario": "analytic",
            "damping_ratio": z,
            "natural_frequency_hz": wn / (2 * math.pi),
            "overshoot_predicted": math.exp(-math.pi * z / math.sqrt(1 - z * z)) if z < 1 else 0.0,
        }

    return Study(
        kind="synthetic",
        scenarios=SCENARIOS,
        sample=sample,
        run=run,
        goals=(
            Goal("overshoot_rel", "max", "<=", 0.5),
            Goal("settling_time_s", "p90", "<=", 1.0, "s"),
        ),
        figure=figure,
        units={"settling_time_s": "s", "natural_frequency_hz": "Hz"},
        notes="A synthetic mass-spring-damper population that checks the engine, not a result.",
    )


def sample(seed: int, person: int) -> dict[str, float]:
    rng = prior_rng(seed, person)
    return {
        "mass_kg": float(rng.uniform(1.0, 5.0)),
        "stiffness_N_m": float(rng.uniform(150.0, 800.0)),
        "damping_Ns_m": float(rng.uniform(15.0, 60.0)),
    }


def _zeta_wn(p: dict[str, Any]) -> tuple[float, float]:
    wn = math.sqrt(p["stiffness_N_m"] / p["mass_kg"])
    return p["damping_Ns_m"] / (2.0 * math.sqrt(p["stiffness_N_m"] * p["mass_kg"])), wn


def step_response(m: float, k: float, c: float, t_end: float, dt: float = 1e-3):
    """Unit step of ``m x'' + c x' + k x = k``: times (s) and positions (m), shape (n,)."""
    n = int(round(t_end / dt)) + 1
    x = np.empty(n)
    pos = vel = 0.0
    for i in range(n):
        x[i] = pos
        vel += dt * (k * (1.0 - pos) - c * vel) / m
        pos += dt * vel
    return np.arange(n) * dt, x


def step_metrics(t: np.ndarray, x: np.ndarray) -> dict[str, float]:
    outside = np.flatnonzero(np.abs(x - 1.0) > 0.02)
    settle = float(t[outside[-1] + 1]) if outside.size and outside[-1] + 1 < t.size else math.nan
    return {
        "overshoot_rel": float(max(0.0, np.max(x) - 1.0)),
        "settling_time_s": settle if outside.size else 0.0,
        "final_error": float(abs(x[-1] - 1.0)),
    }


def figure(record_dir: Path, params: dict[str, Any]):
    from matplotlib.figure import Figure

    from ..io.recording import Recording

    rec = Recording.load(record_dir / "step.parquet")
    fig = Figure(figsize=(6, 2.5))
    ax = fig.add_subplot()
    ax.plot(rec["t"], rec["x"], label="hand position")
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label="set point")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("position (m)")
    ax.legend(loc="lower right")
    fig.tight_layout()
    return fig
