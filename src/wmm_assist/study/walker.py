"""The walker population study: each person learns the walker from their own demonstration
walks, then walks with the VAC, with the cooperative DMP, changes speed, pauses and restarts,
turns, stumbles (the walker stops, the person recovers and walks on) and lets go.

People: :class:`~wmm_assist.sim.people.walking_person.WalkingPerson` drawn from the packaged
population prior (:func:`~wmm_assist.sim.people.prior.load_prior`, sources in docs/people.md),
or from the prior file given as config key ``prior``. Controllers: the walker experiments'
defaults (:class:`~wmm_assist.experiments.walker_dmp.config.DmpConfig`), i.e. exactly what the
single-user reproduction runs; nothing is tuned here. Metrics: :mod:`.metrics_walker`.

Scenarios (one results row each; times in s from the run's start):

- ``learn``: ``n_demos`` walks of ``demo_duration`` under the learning-phase admittance
  (seeds differ: stride variability, noise, walk-to-walk variation), Algorithm 1 ->
  ``gait_period_rel_error`` against the person's true mean period (``..._walks_...``: against
  the learning walks' own, ``metrics_walker.walked_period``; ``walked_period_rel_error``: those
  walks' own against the true mean, the floor of any estimator), ``loop_phase_margin_deg``;
- ``vac_walk`` / ``dmp_walk``: ``walk_duration`` with the VAC alone / the DMP on the VAC, same
  seed; effort over ``[settle_time, walk_duration]`` (equal time) -> ``force_reduction``,
  ``power_peak_reduction``, ``work_reduction``, ``pull_work_fraction``, ``pull_min_N``,
  ``false_stops_per_gait`` (stops nothing warrants, whole walk), ``stopped_fraction``,
  ``handle_drop_m`` (the arm giving way under the lean); every later walk uses the fall
  thresholds set from the person's learning walks (``learn_user_profile``), as a robot would;
- ``speed_change``: DMP, the intent changes by ``+-speed_change`` (sign by person) at
  ``change_time`` -> ``speed_tracking_error`` from the 4th gait after the change;
- ``pause_restart``: DMP, ``stop`` at ``pause_time``, ``go`` ``pause_length`` later ->
  ``pause_creep_m``, ``restart_delay_s``, ``restart_speed_overshoot_rel``;
- ``turn``: DMP, one contact per hand, a ``turn_angle`` turn at ``turn_time`` ->
  ``turn_yaw_error_deg``, ``turn_force_peak_N``;
- ``stumble``: DMP, a stumble at ``stumble_time`` (a load of ``stumble_force`` N, or
  ``stumble_margin`` N above the person's peak normal load if that is more, for 0.5 s), ``go``
  ``recover_after`` later -> ``reaction_time_s`` (from the load crossing the person's own lean
  threshold, set from their learning walks), ``reaction_from_onset_s``,
  ``resume_speed_overshoot_rel``; ``release``: the same run, the person lets go
  ``release_after`` after the recovery -> ``drift_after_release_m``.

Sensor faults (config keys ``sensor_faults``, ``sensor_fault_scenarios``): :mod:`.sensor_faults`.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..core.errors import LearningError, ParameterError
from ..safety.falls import FallParams
from . import metrics_walker as mw
from .figures import walker_figure
from .goals import WALKER_GOALS
from .sensor_faults import KEYS as FAULT_KEYS
from .sensor_faults import FaultPlan
from .spec import PersonContext, Study

SCENARIOS = (
    "learn", "vac_walk", "dmp_walk", "speed_change", "pause_restart", "turn", "stumble", "release",
)  # fmt: skip

DEFAULTS: dict[str, Any] = {
    "prior": None,  # path of a people-prior TOML; None: the packaged one
    "n_demos": 3,
    "demo_duration": 15.0,
    "walk_duration": 25.0,
    "settle_time": 4.0,
    "speed_change": 0.3,
    "change_time": 6.0,
    "change_gaits": 8,
    "pause_time": 6.0,
    "pause_length": 3.0,
    "resume_window": 6.0,
    "turn_time": 4.0,
    "turn_angle": 90.0,
    "turn_duration": 4.0,
    "turn_tail": 4.0,
    "stumble_time": 6.0,
    "stumble_force": 52.0,
    # the paper's stumble (52 N) over its user's peak normal load (10 + 3 N, WalkerUserParams)
    "stumble_margin": 39.0,
    "recover_after": 2.0,
    "release_after": 6.0,
    "release_tail": 3.0,
    "sensor_faults": [],  # the simulated sensor's fault models (.sensor_faults)
    "sensor_fault_scenarios": None,  # None: every scenario but "learn"
}

_LAB: dict[str, Any] = {}


def build(config: dict[str, Any]) -> Study:
    unknown = set(config) - set(DEFAULTS)
    if unknown:
        raise ParameterError(
            "walker study config", sorted(unknown), f"keys among {sorted(DEFAULTS)}"
        )
    cfg = {**DEFAULTS, **config}
    for key, value in cfg.items():
        if key not in ("prior", *FAULT_KEYS) and not (
            isinstance(value, int | float) and value >= 0
        ):
            raise ParameterError(key, value, "a number >= 0")
    if cfg["n_demos"] < 1:
        raise ParameterError("n_demos", cfg["n_demos"], "an integer >= 1")
    from ..sim.people.prior import load_prior

    prior = load_prior(cfg["prior"]).walker
    plan = FaultPlan.from_config(cfg, SCENARIOS, ("learn",))

    def sample(seed: int, person: int) -> dict[str, Any]:
        return prior.person(seed, person).as_row()

    def run(params: dict[str, Any], ctx: PersonContext):
        yield from _run_person(cfg, prior.person(ctx.study_seed, ctx.person), ctx, plan)

    return Study(
        kind="walker",
        scenarios=SCENARIOS,
        sample=sample,
        run=run,
        goals=WALKER_GOALS,
        figure=walker_figure,
        units=UNITS,
        notes="Walking people drawn from the population prior (docs/people.md); controllers as "
        "in the single-user reproduction (walker-dmp defaults), not tuned on this population.",
    )


UNITS = {
    "pull_min_N": "N", "vac_pull_min_N": "N", "speed_change_pull_min_N": "N", "reaction_time_s": "s", "reaction_from_onset_s": "s",
    "drift_after_release_m": "m", "loop_phase_margin_deg": "deg", "turn_yaw_error_deg": "deg",
    "turn_force_peak_N": "N", "pause_creep_m": "m", "restart_delay_s": "s",
    "distance_m": "m", "speed_mean_mps": "m/s", "force_mean_abs_N": "N", "vac_distance_m": "m", "handle_drop_m": "m", "vac_handle_drop_m": "m",
    "vac_force_mean_abs_N": "N", "vac_power_peak_abs_W": "W", "vac_work_positive_J": "J",
    "power_peak_abs_W": "W", "work_positive_J": "J", "gait_period_s": "s",
}  # fmt: skip


# -- the lab (one per process) ---------------------------------------------------------------
def _lab():
    if "lab" not in _LAB:
        from ..experiments.walker_dmp.config import DmpConfig
        from ..experiments.walker_lab import WalkerLab

        _LAB["lab"] = WalkerLab()
        _LAB["setup"] = DmpConfig()
    return _LAB["lab"], _LAB["setup"]


def _simulate(person, timeline, controller, duration, seed, hands=False, faults=None, scen=()):
    from ..backends.sim.runner import Contact, Simulation
    from ..sim.people.walking_person import WalkingPerson

    lab, _ = _lab()
    body = WalkingPerson(person, timeline)
    if hands:
        contacts = [Contact(f"user_{s}", h, f"handle_{s}") for s, h in body.hands().items()]
    else:
        contacts = [Contact("user", body, "tool", ("handle_left", "handle_right"))]
    with (faults or FaultPlan()).on(lab.robot, lab.scene, *scen):
        return Simulation(lab.robot, contacts).run(controller, duration, lab.q0, seed=int(seed))


def _controller(mode: str, model=None, profile=None):
    lab, setup = _lab()
    if mode == "learning":
        return lab.controller("learning", vac_params=setup.learning_vac)
    if mode == "vac":
        return lab.controller("vac", vac_params=setup.vac, profile=profile)
    return lab.controller(
        "dmp", vac_params=setup.vac, model=model, dmp_params=setup.dmp, dmp_options=setup.options,
        profile=profile,
    )  # fmt: skip


def _save(ctx: PersonContext, name: str, rec) -> None:
    if ctx.record_dir is not None:
        ctx.record_dir.mkdir(parents=True, exist_ok=True)
        rec.save(ctx.record_dir / f"{name}.parquet", overwrite=True)


# -- the scenarios ---------------------------------------------------------------------------
def _run_person(cfg: dict[str, Any], person, ctx: PersonContext, plan: FaultPlan | None = None):
    from ..experiments.walker_dmp.metrics import loop_analysis
    from ..skills.walker import learn_from_recordings, learn_user_profile

    lab, setup = _lab()
    seed = ctx.seed
    T = person.gait_period
    plan = plan or FaultPlan()
    fc = plan.columns
    # learn from the person's own demonstration walks
    demos = []
    for k in range(int(cfg["n_demos"])):
        rec = _simulate(person, (), _controller("learning"), cfg["demo_duration"], seed + 1 + k,
                        faults=plan, scen=("learn",))  # fmt: skip
        _save(ctx, f"demo_{k + 1}", rec)
        demos.append(rec)
    # the person's normal push and load, from the same walks: the fall patterns of every
    # later walk are set from them (docs/safety.md), as on a real robot after the learning
    profile = learn_user_profile(demos)

    def walker(mode: str = "dmp"):  # a fresh controller for one walk of this person
        return _controller(mode, model, profile)

    try:
        model = learn_from_recordings(demos, setup.gait)
    except LearningError as exc:  # the person's gait cannot be learned: an honest failure
        model = None
        yield {"scenario": "learn", "error": f"LearningError: {exc}"}
    if model is not None:
        loop = loop_analysis(SimpleNamespace(user=person, vac=setup.vac), model)
        walked = mw.walked_period(demos)  # what any estimator from these walks can reach
        yield {
            "scenario": "learn",
            "gait_period_s": model.t_demo,
            "gait_period_rel_error": mw.rel_error(model.t_demo, T),
            "gait_period_walks_rel_error": mw.rel_error(model.t_demo, walked),
            "walked_period_rel_error": mw.rel_error(walked, T),
            "gait_speed_rel_error": mw.rel_error(model.m_dot_ave, person.mean_speed),
            "loop_phase_margin_deg": loop["loop_phase_margin_deg"],
        }
    # VAC and DMP walks, equal time, same seed
    dur, t0 = cfg["walk_duration"], cfg["settle_time"]
    runs = {}
    if model is None:
        rec = _simulate(person, (), walker("vac"), dur, seed + 100, faults=plan, scen=("vac_walk",))
        _save(ctx, "vac_walk", rec)
        terms = mw.effort_terms(rec["t"], rec["ctrl_fx_base"], rec["base_vx"], t0)
        row = _vac(_walk_row(rec, terms, person, t0))
        yield {"scenario": "vac_walk", **row, **fc(rec, "vac_walk")}
        for name in SCENARIOS[2:]:
            yield {"scenario": name, "error": "not run: no gait model (learning failed)"}
        return
    for mode in ("vac", "dmp"):
        rec = _simulate(person, (), walker(mode), dur, seed + 100, faults=plan,
                        scen=(f"{mode}_walk",))  # fmt: skip
        _save(ctx, f"{mode}_walk", rec)
        runs[mode] = rec
    terms = {
        m: mw.effort_terms(r["t"], r["ctrl_fx_base"], r["base_vx"], t0) for m, r in runs.items()
    }
    row = _vac(_walk_row(runs["vac"], terms["vac"], person, t0))
    yield {"scenario": "vac_walk", **row, **fc(runs["vac"], "vac_walk")}
    dmp = runs["dmp"]
    yield {
        "scenario": "dmp_walk",
        **mw.assistance(terms["vac"], terms["dmp"]),
        **_walk_row(dmp, terms["dmp"], person, t0),
        # the whole walk: a stop in the settling seconds is as false as a later one
        "false_stops_per_gait": _false_stops(dmp, T, 0.0, dur),
        **fc(dmp, "dmp_walk"),
    }
    # speed change by +-speed_change (the sign alternates with the person's index)
    factor = 1.0 + (cfg["speed_change"] if ctx.person % 2 == 0 else -cfg["speed_change"])
    tc = cfg["change_time"]
    dur = tc + cfg["change_gaits"] * T
    ev = [(tc, "pace", {"factor": factor})]
    rec = _simulate(person, ev, walker(), dur, seed + 200, faults=plan, scen=("speed_change",))
    _save(ctx, "speed_change", rec)
    yield {
        "scenario": "speed_change",
        "speed_change_factor": factor,
        "speed_tracking_error": _tracking(rec, tc, T),
        "speed_change_pull_min_N": _min_force(rec, t0),
        **fc(rec, "speed_change"),
    }
    # pause and restart
    tp, tg = cfg["pause_time"], cfg["pause_time"] + cfg["pause_length"]
    rec = _simulate(person, [(tp, "stop"), (tg, "go")], walker(),
                    tg + cfg["resume_window"], seed + 300, faults=plan,
                    scen=("pause_restart",))  # fmt: skip
    _save(ctx, "pause_restart", rec)
    row = _pause_row(rec, tp, tg, cfg["resume_window"])
    yield {"scenario": "pause_restart", **row, **fc(rec, "pause_restart")}
    # turn (one contact per hand: sideways force and yaw torque)
    tt = cfg["turn_time"]
    ev = [(tt, "turn", {"angle": cfg["turn_angle"], "duration": cfg["turn_duration"]})]
    dur = tt + cfg["turn_duration"] + cfg["turn_tail"]
    rec = _simulate(person, ev, walker(), dur, seed + 400, hands=True,
                    faults=plan, scen=("turn",))  # fmt: skip
    _save(ctx, "turn", rec)
    yaw = np.asarray(rec["base_yaw"])
    fxy = np.hypot(rec["fx"], rec["fy"])
    yield {
        "scenario": "turn",
        "turn_yaw_error_deg": abs(math.degrees(yaw[-1] - yaw[0]) - cfg["turn_angle"]),
        "turn_force_peak_N": float(np.nanmax(fxy[np.asarray(rec["t"]) >= tt])),
        **fc(rec, "turn"),
    }
    # stumble, recovery, release
    ts = cfg["stumble_time"]
    tg = ts + cfg["recover_after"]
    tr = tg + cfg["release_after"]
    # a stumble loads the handle beyond the person's own normal load as far as the paper's
    # stumble did beyond its user's (for a user who leans 45 N in every step, 52 N is walking)
    peak_load = person.support_load + person.support_swing  # N, the normal walk's highest
    force = max(cfg["stumble_force"], peak_load + cfg["stumble_margin"])
    ev = [(ts, "stumble", {"force": force, "duration": 0.5}), (tg, "go"), (tr, "release")]
    rec = _simulate(person, ev, walker(), tr + cfg["release_tail"],
                    seed + 500, faults=plan, scen=("stumble", "release"))  # fmt: skip
    _save(ctx, "stumble_release", rec)
    lean = FallParams().thresholds(profile)["lean"]  # the person's emergency pattern (N)
    row = _stumble_row(rec, lean, ts, tg, tr)
    yield {
        "scenario": "stumble", "stumble_force_N": force, "lean_threshold_N": lean, **row,
        **fc(rec, "stumble", "release"),
    }  # fmt: skip
    t = np.asarray(rec["t"])
    yield {
        "scenario": "release",
        "drift_after_release_m": mw.drift_after(t, rec["base_x"], rec["base_y"], tr),
        "speed_at_release_mps": float(np.interp(tr, t, _speed(rec))),
        **fc(rec, "stumble", "release"),
    }


def _speed(rec) -> np.ndarray:
    return np.hypot(rec["base_vx"], rec["base_vy"])


def _walk_row(rec, terms: dict, person, t0: float) -> dict[str, float]:
    t = np.asarray(rec["t"])
    x = np.asarray(rec["base_x"])
    keep = t >= t0
    speed = (x[keep][-1] - x[keep][0]) / (t[keep][-1] - t[keep][0])
    intended = np.nanmean(np.asarray(rec["user_v_intended"])[keep])
    return {
        "force_mean_abs_N": terms["force_mean_abs"],
        "power_peak_abs_W": terms["power_peak_abs"],
        "work_positive_J": terms["work_positive"],
        "pull_min_N": terms["force_min"],
        "distance_m": float(x[-1] - x[0]),
        "duration_s": float(t[-1] - t[0]),
        "speed_mean_mps": float(speed),
        "speed_ratio": float(speed / intended) if intended > 0 else math.nan,
        "stopped_fraction": float(np.mean(_stop_flag(rec)[keep])),
        "handle_drop_m": mw.handle_drop(rec["tool_z"]),
    }


def _vac(row: dict[str, float]) -> dict[str, float]:
    """The VAC run's row: its metrics prefixed ``vac_`` (the goals are on the assisted run)."""
    return {f"vac_{k}": v for k, v in row.items()}


def _stop_flag(rec) -> np.ndarray:
    """Ticks on which the walker is stopping or stopped on purpose: the DMP's emergency latch
    (``ctrl_dmp_delta2``) or the safety guard not running (``ctrl_guard_mode`` >= 1)."""
    n = len(rec["t"])
    flag = np.zeros(n, dtype=bool)
    if "ctrl_dmp_delta2" in rec:
        flag |= np.nan_to_num(np.asarray(rec["ctrl_dmp_delta2"])) > 0.5
    if "ctrl_guard_mode" in rec:
        flag |= np.nan_to_num(np.asarray(rec["ctrl_guard_mode"])) >= 1
    return flag


def _false_stops(rec, period: float, t0: float, t1: float) -> float:
    return mw.false_stops_per_gait(rec["t"], _stop_flag(rec), period, t0, t1)


def _tracking(rec, tc: float, period: float) -> float:
    t = np.asarray(rec["t"])
    v_int = np.asarray(rec["user_v_intended"])
    # the new mean intent: the intended speed averaged over whole gaits from the 4th on
    after = t >= tc + 3 * period
    target = float(np.mean(v_int[after])) if after.any() else math.nan
    return mw.speed_tracking_error(t, rec["base_x"], tc, target, period, from_gait=4)


def _min_force(rec, t0: float) -> float:
    t = np.asarray(rec["t"])
    f = np.asarray(rec["ctrl_fx_base"])
    ok = (t >= t0) & np.isfinite(f)
    return float(np.min(f[ok])) if ok.any() else math.nan


def _resume_overshoot(rec, t_from: float, t_to: float) -> float:
    t = np.asarray(rec["t"])
    win = (t >= t_from) & (t <= t_to)
    v_int_max = float(np.nanmax(np.asarray(rec["user_v_intended"])[win])) if win.any() else 0.0
    return mw.resume_overshoot(t, rec["base_vx"], t_from, v_int_max, t_to)


def _pause_row(rec, tp: float, tg: float, window: float) -> dict[str, float]:
    t = np.asarray(rec["t"])
    x = np.asarray(rec["base_x"])
    settled = tp + 0.5 * (tg - tp)
    creep = float(np.interp(tg, t, x) - np.interp(settled, t, x))
    v_int = np.asarray(rec["user_v_intended"])
    moving = (t >= tg) & (np.asarray(rec["base_vx"]) > 0.5 * np.nanmax(v_int[t >= tg]))
    return {
        "pause_creep_m": creep,
        "restart_delay_s": float(t[moving][0] - tg) if moving.any() else math.nan,
        "restart_speed_overshoot_rel": _resume_overshoot(rec, tg, tg + window),
    }


def _stumble_row(rec, f_z_lim: float, ts: float, tg: float, tr: float) -> dict[str, float]:
    t = np.asarray(rec["t"])
    fz = np.nan_to_num(np.asarray(rec["ctrl_fz_base"]), nan=0.0)
    crossed = np.flatnonzero((fz < -f_z_lim) & (t >= ts))
    t_trig = float(t[crossed[0]]) if crossed.size else math.nan
    speed = _speed(rec)
    return {
        "trigger_delay_s": t_trig - ts,
        "speed_at_trigger_mps": float(np.interp(t_trig, t, speed)) if crossed.size else math.nan,
        "reaction_time_s": mw.reaction_time(t, speed, t_trig),
        "reaction_from_onset_s": mw.reaction_time(t, speed, ts),
        "resume_speed_overshoot_rel": _resume_overshoot(rec, tg, tr),
        "pull_min_after_resume_N": _min_force(replace_window(rec, tg, tr), tg),
    }


def replace_window(rec, t0: float, t1: float) -> dict[str, np.ndarray]:
    """The columns ``t`` and ``ctrl_fx_base`` of ``rec`` inside ``[t0, t1]``."""
    t = np.asarray(rec["t"])
    keep = (t >= t0) & (t <= t1)
    return {"t": t[keep], "ctrl_fx_base": np.asarray(rec["ctrl_fx_base"])[keep]}
