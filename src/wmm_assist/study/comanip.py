"""The co-manipulation population study: for each drawn pair (object mass, demonstrator,
co-carrier, their task timing and pauses), ``n_demos`` demonstrations, the automatic step
split, learning, and one reproduction with the demonstrator removed.

People: :meth:`~wmm_assist.sim.people.prior.ComanipPrior.person` (the packaged prior or the
config key ``prior``): masses 1 to 5 kg, the robot end's weight share a documented function of
the mass, hand impedances, co-carrier delay and pauses between steps. Controller and learning:
the experiment's defaults (:class:`~wmm_assist.experiments.comanip.config.ComanipConfig`,
``start="initial"`` unless the config says otherwise), targets ``(0.16, 0.9, -1.35, 0.16)`` m.

Scenarios (rows): ``demonstrations`` (``step_boundary_error_s``: the split's worst boundary
against the simulator's logged truth), ``learning`` (virtual-spring fit residual), ``lift``,
``carry``, ``lower`` (each step's distance-to-target over the step's length and whether the
skill reached it), ``reproduction`` (``target_error_max_rel``, ``force_mae_rel``,
``velocity_mae_rel``, ``reached_by_skill``; the experiment's per-axis
``target_error_axis_max_rel`` beside them). Metrics: :mod:`.metrics_comanip` and the
experiment's :mod:`~wmm_assist.experiments.comanip.metrics`.

Faults: ``sensor_faults`` / ``sensor_fault_scenarios`` (:mod:`.sensor_faults`; by default the
reproduction, whose run gives the ``lift``, ``carry``, ``lower`` and ``reproduction`` rows) and
the co-carrier letting go in the reproduction, ``cocarrier_release_time`` (s) /
``cocarrier_release_travel`` (m) (default ``inf``: never; docs/safety.md).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from ..core.errors import ParameterError
from . import metrics_comanip as mc
from .figures import comanip_figure
from .goals import COMANIP_GOALS
from .sensor_faults import FaultPlan
from .spec import PersonContext, Study

SCENARIOS = ("demonstrations", "learning", "lift", "carry", "lower", "reproduction")

DEFAULTS: dict[str, Any] = {"prior": None, "n_demos": 4, "start": "initial",
                            "sensor_faults": [], "sensor_fault_scenarios": None,
                            "cocarrier_release_time": math.inf,
                            "cocarrier_release_travel": math.inf}  # fmt: skip

UNITS = {
    "step_boundary_error_s": "s",
    "object_mass": "kg",
    "holdable_alone_kg": "kg",
    "stiffness_residual_rms_N": "N",
}

_LAB: dict[str, Any] = {}


def build(config: dict[str, Any]) -> Study:
    unknown = set(config) - set(DEFAULTS)
    if unknown:
        raise ParameterError(
            "comanip study config", sorted(unknown), f"keys among {sorted(DEFAULTS)}"
        )
    cfg = {**DEFAULTS, **config}
    if not (isinstance(cfg["n_demos"], int) and 2 <= cfg["n_demos"] <= 20):
        raise ParameterError("n_demos", cfg["n_demos"], "an integer in [2, 20]")
    if cfg["start"] not in ("initial", "optimised"):
        raise ParameterError("start", cfg["start"], "'initial' or 'optimised'")
    from ..experiments.comanip.config import ComanipConfig
    from ..sim.people.prior import load_prior

    prior = load_prior(cfg["prior"]).comanip
    setup = ComanipConfig(n_demos=cfg["n_demos"], start=cfg["start"],
                          cocarrier_release_time=cfg["cocarrier_release_time"],
                          cocarrier_release_travel=cfg["cocarrier_release_travel"])  # fmt: skip
    plan = FaultPlan.from_config(cfg, SCENARIOS, ("demonstrations", "learning"))

    def draw(seed: int, person: int):
        return prior.person(seed, person, task=setup.task())

    return Study(
        kind="comanip",
        scenarios=SCENARIOS,
        sample=lambda seed, person: draw(seed, person).as_row(),
        run=lambda params, ctx: _run_person(setup, draw(ctx.study_seed, ctx.person), ctx, plan),
        goals=COMANIP_GOALS,
        figure=comanip_figure,
        units=UNITS,
        notes=(
            "Object masses, demonstrators and co-carriers drawn from the population prior "
            "(docs/people.md); learning and reproduction as in the comanip experiment."
        ),
    )


def _start(setup):
    key = ("q0", setup.start)
    if key not in _LAB:
        from ..experiments.comanip.scenario import start_configuration
        from ..robot.model import WmmModel

        model = WmmModel(end_effector="attachment")
        _LAB[key] = (model, start_configuration(setup, model)[0])
    return _LAB[key]


def _save(ctx: PersonContext, name: str, rec) -> None:
    if ctx.record_dir is not None:
        ctx.record_dir.mkdir(parents=True, exist_ok=True)
        rec.save(ctx.record_dir / f"{name}.parquet", overwrite=True)


def _run_person(setup, pair, ctx: PersonContext, plan: FaultPlan | None = None):
    from ..backends.sim.runner import Contact, Simulation
    from ..experiments.comanip.metrics import reproduction_metrics, split_errors
    from ..experiments.comanip.scenario import _rig, log_step_truth
    from ..experiments.comanip.torque_stall import longest_stall_s
    from ..sim.people.cocarrier import CoCarrier
    from ..sim.people.comanip_plan import TaskPlan
    from ..sim.people.demonstrator import Demonstrator
    from ..skills.comanip import (
        ComanipController,
        ReproductionParams,
        learn_from_recordings,
        split_demonstration,
    )

    model, q0 = _start(setup)
    plan = plan or FaultPlan()
    mass = pair.object_mass
    rig = _rig(setup, mass)
    demos, plans = [], []
    for k in range(setup.n_demos):
        seed = ctx.seed + 1 + k
        demo, co = Demonstrator(pair.demonstrator), CoCarrier(pair.cocarrier)
        sim = Simulation(rig.robot, [Contact("demonstrator", demo, "tool"),
                                     Contact("cocarrier", co, "object_far_end")])  # fmt: skip
        demo.reset(seed)
        with plan.on(rig.robot, rig.scene, "demonstrations"):
            rec = sim.run(ComanipController(model), demo.plan_.duration + setup.demo_tail, q0,
                          seed=seed, metadata={"phase": "demonstration", "mass": mass})  # fmt: skip
        log_step_truth(rec, demo.plan_)  # the truth: the tool's own motion (docs/equations.md)
        _save(ctx, f"demo_{k + 1}", rec)
        demos.append(rec)
        plans.append(demo.plan_)
    splits = [split_demonstration(r) for r in demos]
    truths = [r.metadata["step_truth_s"] for r in demos]
    yield {
        "scenario": "demonstrations",
        "step_boundary_error_s": split_errors(splits, truths)["max_s"],
        "demo_duration_mean_s": float(np.mean([p.duration for p in plans])),
        "demo_torque_stall_max_s": max(longest_stall_s(r) for r in demos),
    }
    from ..experiments.comanip.run import learn_params

    share = pair.demonstrator.weight_share
    skill = learn_from_recordings(demos, learn_params(setup, mass, share))
    yield {
        "scenario": "learning",
        "stiffness_residual_rms_N": _residual(skill.info.get("residual_rms_N")),
    }
    # reproduction: the co-carrier follows in x, y and keeps their own plan in z
    task = replace(pair.demonstrator.task, pause_range=(setup.repro_pause,) * 2,
                   start_rest=setup.repro_start_rest)  # fmt: skip
    release = {"release_time": setup.cocarrier_release_time,
               "release_travel": setup.cocarrier_release_travel}  # fmt: skip
    co = CoCarrier(replace(pair.cocarrier, task=task, follow_axes=(True, True, False), **release),
                   plan=TaskPlan.nominal(task))  # fmt: skip
    ctl = ComanipController(model, setup.control(), skill=skill,
                            reproduction=ReproductionParams(targets=setup.targets))  # fmt: skip
    done_at = [math.inf]

    def stop(state) -> bool:
        if ctl.mode in ("done", "stop", "grip_rest") and math.isinf(done_at[0]):
            done_at[0] = state.t
        return state.t > done_at[0] + 1.5

    repro = SCENARIOS[2:]
    with plan.on(rig.robot, rig.scene, *repro):
        rep = Simulation(rig.robot, [Contact("cocarrier", co, "object_far_end")]).run(
            ctl, setup.repro_duration, q0, seed=ctx.seed + 99, stop_when=stop,
            metadata={"phase": "reproduction", "mass": mass},
        )  # fmt: skip
    _save(ctx, "reproduction", rep)
    m = reproduction_metrics(setup, demos, splits, rep, ctl, skill.static_load)
    tg = setup.targets
    targets = mc.step_vectors(*tg)
    r = ctl.reached_
    reached = mc.step_vectors(
        r.get("lift", math.nan), *r.get("carry", (math.nan, math.nan)), r.get("lower", math.nan)
    )
    goals = targets | {"lower": np.array([min(tg[3], r.get("lower_to_table", math.inf))])}
    table_aware = mc.target_errors(reached, targets, goals)
    printed = mc.target_errors(reached, targets)
    step_end = {s: r.get(f"{s}_end", "not reached") for s in mc.STEPS}
    for s in mc.STEPS:
        row = {
            "scenario": s,
            "step_target_error_rel": table_aware[f"target_error_{s}_rel"],
            "step_reached": float(step_end[s] == "reached"),
        }
        if s in ("lift", "lower"):
            row["step_force_mae_N"] = _num(m.get("force_mae_by_step_N", {}).get(s))
        yield {**row, **plan.columns(rep, *repro)}
    yield {
        "scenario": "reproduction",
        "object_mass": mass,
        "target_error_max_rel": table_aware["target_error_max_rel"],
        "target_error_printed_max_rel": printed["target_error_max_rel"],
        "target_error_axis_max_rel": _num(m.get("target_error_max_rel")),
        "force_mae_rel": _num(m.get("force_mae_rel")),
        "force_mae_step_rel": _num(m.get("force_mae_step_rel")),
        "force_mae_time_aligned_N": _num(
            max(m.get("force_mae_time_aligned_N", {}).values(), default=math.nan)
        ),  # fmt: skip
        "velocity_mae_rel": _num(m.get("velocity_mae_rel")),
        "reached_by_skill": mc.reached_by_skill(step_end),
        "faulted": float(bool(ctl.fault)),
        # the check before the carry: could the arm hold the object alone (1/0)?
        "holdable_alone_kg": _num(m.get("holdable_alone_kg")),
        "holdable_alone": float(mass <= m.get("holdable_alone_kg", math.nan)),
        "repro_torque_stall_max_s": longest_stall_s(rep),
        **plan.columns(rep, *repro),
    }


def _num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _residual(v) -> float:
    if isinstance(v, dict):
        vals = [float(x) for x in v.values()]
        return max(vals) if vals else math.nan
    return _num(v)
