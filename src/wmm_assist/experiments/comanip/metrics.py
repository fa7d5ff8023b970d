"""Co-manipulation metrics (pure): reached displacements and target errors, force and carry
velocity MAE against the demonstrations, and the step split's timing errors. No simulation,
no file IO.

Recordings: ``tool_x/y/z`` (m), ``tool_vx/vy`` (m/s), ``demonstrator_fz`` (N, demonstrations),
``ctrl_mode`` (1 lift, 2 carry, 3 lower), ``ctrl_f_est`` (N, eq 25), ``ctrl_vx_cmd`` and
``ctrl_vy_cmd`` (m/s) (reproductions). Splits: :class:`~wmm_assist.skills.comanip.StepSplit`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ...core.constants import GRAVITY
from ...io.recording import Recording
from ...skills.comanip import STEPS
from . import step_metrics as _steps
from .step_metrics import reached_by_skill, step_error_rel

__all__ = [
    "force_mae_rel",
    "reached_by_skill",
    "reproduction_metrics",
    "split_errors",
    "step_boundary_error_s",
    "step_error_rel",
    "target_error_max_rel",
    "target_errors",
    "velocity_mae_rel",
]

_GRID = 101


def _resample(x: np.ndarray, n: int = _GRID) -> np.ndarray:
    s = np.linspace(0.0, 1.0, x.size)
    return np.interp(np.linspace(0.0, 1.0, n), s, x)


def _window(rec: Recording, mode: float, axis: str, target: float, onset: float = 0.03):
    """Samples of a reproduction step: in ``mode``, after the motion onset."""
    m = np.flatnonzero(rec["ctrl_mode"] == mode)
    if m.size == 0:
        return None
    pos = np.asarray(rec[f"tool_{axis}"])
    d = pos[m] - pos[m[0]]
    moved = np.flatnonzero(np.abs(d) > onset * abs(target))
    if moved.size == 0:
        return None
    return m[moved[0]], m[-1] + 1


def demo_force_z(rec: Recording, static_load=None) -> np.ndarray:
    """The demonstrator's vertical force (N) of a demonstration: with ``static_load`` (3,) N
    the robot's estimate, the measured ``fz`` minus the payload's static load (what the skill
    learns from); without it the simulator's ground truth ``demonstrator_fz``."""
    if static_load is None:
        return np.asarray(rec["demonstrator_fz"], dtype=float)
    return np.asarray(rec["fz"], dtype=float) - float(np.asarray(static_load)[2])


def step_forces(demos: list[Recording], splits, step: str, static_load=None) -> np.ndarray:
    """Demonstrator force (N, :func:`demo_force_z`) over ``step``, each demo on normalised
    time, (n_demos, GRID)."""
    out = []
    for rec, sp in zip(demos, splits, strict=True):
        a, b = sp.bounds(step)
        out.append(_resample(demo_force_z(rec, static_load)[a:b]))
    return np.array(out)


def _progress_profile(vel: np.ndarray, d: np.ndarray, goal: np.ndarray, grid: np.ndarray):
    s = d @ goal / float(goal @ goal)
    s = np.maximum.accumulate(s)
    keep = np.concatenate(([True], np.diff(s) > 1e-9))
    return np.column_stack([np.interp(grid, s[keep], vel[keep, i]) for i in range(2)])


def carry_profiles(demos, splits, goal: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Demonstrated carry velocity (m/s) vs progress ``grid``, shape (n_demos, G, 2)."""
    out = []
    for rec, sp in zip(demos, splits, strict=True):
        a, b = sp.bounds("carry")
        pos = rec.stack(["tool_x", "tool_y"])[a:b]
        vel = rec.stack(["tool_vx", "tool_vy"])[a:b]
        out.append(_progress_profile(vel, pos - pos[0], goal, grid))
    return np.array(out)


TARGET_AXES = ("lift", "carry_x", "carry_y", "lower")


def target_errors(targets, reached_: dict) -> tuple[np.ndarray, np.ndarray, dict]:
    """Reached displacements (4,) m, their relative errors (4,) and the metrics entries.

    ``targets``: (lift dz, carry dx, carry dy, lower |dz|) m; ``reached_``: the controller's
    record. The lower's destination is the table when the table was nearer than the lower
    target at the start of the lower (``lower_to_table``): the object cannot go below it, so
    its error is measured to the table (relative to the lower target all the same).
    ``target_error_printed_rel`` keeps the error to the printed lower target.
    """
    tg = np.asarray(targets, dtype=float)
    reached = np.array([reached_.get("lift", math.nan),
                        *reached_.get("carry", (math.nan, math.nan)),
                        reached_.get("lower", math.nan)])  # fmt: skip
    with np.errstate(divide="ignore", invalid="ignore"):  # a level axis: inf/NaN per axis
        printed = np.abs(reached - tg) / np.abs(tg)
    goal = tg.copy()
    to_table = reached_.get("lower_to_table", math.inf)
    goal[3] = min(tg[3], to_table)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.abs(reached - goal) / np.abs(tg)

    def as_dict(v):
        return dict(zip(TARGET_AXES, (float(x) for x in v), strict=True))

    def worst(v):
        return float(np.max(v)) if np.all(np.isfinite(v)) else math.inf

    by_step = _steps.target_errors(_steps.step_vectors(*reached), _steps.step_vectors(*tg),
                                   _steps.step_vectors(*goal))  # fmt: skip
    by_step_printed = _steps.target_errors(_steps.step_vectors(*reached),
                                           _steps.step_vectors(*tg))  # fmt: skip
    return (
        reached,
        rel,
        {
            "lower_destination_m": float(goal[3]),
            # the goal metric: per step the distance to the target over the step's length
            "target_error_step_rel": {s: by_step[f"target_error_{s}_rel"] for s in STEPS},
            "target_error_max_rel": by_step["target_error_max_rel"],
            "target_error_printed_max_rel": by_step_printed["target_error_max_rel"],
            # per axis (the earlier reading), kept beside it
            "target_error_rel": as_dict(rel),
            "target_error_axis_max_rel": worst(rel),
            "target_error_printed_rel": as_dict(printed),
            "target_error_axis_printed_max_rel": worst(printed),
        },
    )


def target_error_max_rel(targets, reached_: dict, table_aware: bool = True) -> float:
    """The worst step's distance to its target over the step's length (``targets`` as in
    :func:`target_errors`); ``table_aware``: the lower's goal is the table when nearer."""
    errs = target_errors(targets, reached_)[2]
    return errs["target_error_max_rel" if table_aware else "target_error_printed_max_rel"]


def force_mae_rel(f_reproduced, f_demonstrated, f_peak: float) -> float:
    """Mean |reproduced - demonstrated| force over the peak demonstrated force (both (n,), N,
    sampled at the same points); ``inf`` for empty input or a zero peak."""
    a = np.asarray(f_reproduced, dtype=float)
    b = np.asarray(f_demonstrated, dtype=float)
    if a.shape != b.shape or a.size == 0 or not float(f_peak) > 0.0:
        return math.inf
    return float(np.mean(np.abs(a - b)) / float(f_peak))


def velocity_mae_rel(v_reproduced, v_demonstrated, v_commanded) -> float:
    """Worst axis of mean |reproduced - demonstrated| velocity over the largest |commanded|
    velocity of that axis; inputs (n, D) m/s on a common grid (``v_commanded`` (m, D))."""
    a = np.atleast_2d(np.asarray(v_reproduced, dtype=float))
    b = np.atleast_2d(np.asarray(v_demonstrated, dtype=float))
    c = np.atleast_2d(np.asarray(v_commanded, dtype=float))
    if a.shape != b.shape or a.size == 0 or c.shape[1] != a.shape[1]:
        return math.inf
    vmax = np.max(np.abs(c), axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.mean(np.abs(a - b), axis=0) / vmax
    rel = np.where(vmax > 0, rel, math.inf)
    return float(np.max(rel))


def step_boundary_error_s(detected: dict, truth: dict) -> float:
    """Largest |detected - true| boundary time, s, over the steps: both map a step name to its
    ``(t_start, t_end)`` (a step missing from ``detected`` gives ``inf``)."""
    worst = 0.0
    for step, (ta, tb) in truth.items():
        if step not in detected:
            return math.inf
        da, db = detected[step]
        worst = max(worst, abs(float(da) - float(ta)), abs(float(db) - float(tb)))
    return worst


def reproduction_metrics(config, demos, splits, rep: Recording, ctl, static_load=None) -> dict:
    """Reached displacements, target errors, force and velocity MAE (docs/equations.md).

    ``config``: anything with ``targets`` (lift dz, carry dx, carry dy, lower |dz|), m;
    ``demos``/``splits``: the demonstrations and their step splits; ``rep``: the reproduction;
    ``ctl``: anything with the controller's record ``reached_`` (dict) and ``fault`` (str)
    (and ``carry_capacity``: ``holdable_alone_kg`` and ``object_mass_kg``, NaN without it).
    Force MAE: the reproduced ``f_est`` against the mean demonstrated force at the same
    displacement from the step's start; ``force_mae_rel`` is the largest of lift and lower
    over the maximal support force (the larger of the two steps' peaks of the mean
    demonstrated force), ``force_mae_step_rel`` each step over its own peak; velocity MAE:
    the measured carry velocity against the mean demonstrated one on a common progress grid,
    relative to the largest commanded velocity, worst axis. A step that never started or
    never moved gives ``inf`` for its MAE entries.

    ``static_load`` (3,) N (the model's): the demonstrated force is the robot's own estimate,
    the measured F/T force minus the payload load (what the skill learned from, as the paper's
    robot measured it) and ``force_mae_truth_rel`` compares with the simulator's ground truth
    ``demonstrator_fz`` beside it; None: the ground truth only.
    """
    tg = np.asarray(config.targets)
    reached, rel, errors = target_errors(tg, ctl.reached_)
    out = {
        "lift_reached_m": reached[0], "carry_reached_x_m": reached[1],
        "carry_reached_y_m": reached[2], "lower_reached_m": reached[3],
        **errors,
        "step_end": {s: ctl.reached_.get(f"{s}_end", "not reached") for s in STEPS},
        "fault": ctl.fault,
    }  # fmt: skip
    out["reached_by_skill"] = reached_by_skill(out["step_end"])
    # the check before the carry: the object mass the arm could hold alone (NaN: not checked)
    cap = getattr(ctl, "carry_capacity", None)
    out["holdable_alone_kg"] = float(getattr(cap, "holdable_", math.nan))
    out["object_mass_kg"] = float(getattr(cap, "mass", math.nan))
    # force: reproduced f_est vs the mean demonstrated force at the same displacement (the
    # headline, eq 25 is a function of position); on normalised step time as well
    out.update(_force_mae(tg, demos, splits, rep, static_load))
    if static_load is not None and all("demonstrator_fz" in r for r in demos):
        truth = _force_mae(tg, demos, splits, rep, None)
        out.update(force_mae_truth_rel=truth["force_mae_rel"],
                   force_mae_truth_N=truth["force_mae_N"])  # fmt: skip
    out.update(_velocity_mae(tg, demos, splits, rep))
    return out


def _force_mae(tg, demos, splits, rep, static_load) -> dict:
    f_pos, f_time, f_rel, f_peak = {}, {}, {}, {}
    for step, code, target in (("lift", 1.0, tg[0]), ("lower", 3.0, tg[3])):
        w = _window(rep, code, "z", target)
        if w is None:
            f_pos[step] = f_time[step] = f_rel[step] = math.inf
            continue
        f_rep = np.asarray(rep["ctrl_f_est"][w[0] : w[1]])
        demo_t = step_forces(demos, splits, step, static_load).mean(axis=0)
        f_time[step] = float(np.mean(np.abs(_resample(f_rep) - demo_t)))
        # displacement from the step's start (where the controller's dz is zero), not from
        # the motion onset: f_est is eq 25 at that displacement
        z0 = rep["tool_z"][np.flatnonzero(rep["ctrl_mode"] == code)[0]]
        zr = np.abs(np.asarray(rep["tool_z"][w[0] : w[1]]) - z0)
        prof = []
        for rec, sp in zip(demos, splits, strict=True):
            a, b = sp.bounds(step)
            zd = np.abs(np.asarray(rec["tool_z"][a:b]) - rec["tool_z"][a])
            fd = demo_force_z(rec, static_load)[a:b]
            order = np.argsort(zd, kind="stable")
            prof.append(np.interp(zr, zd[order], fd[order]))
        demo_z = np.mean(prof, axis=0)
        f_pos[step] = float(np.mean(np.abs(f_rep - demo_z)))
        f_peak[step] = float(np.max(np.abs(demo_t)))
        f_rel[step] = f_pos[step] / f_peak[step]
    # the paper's reading: the largest step MAE over the scenario's maximal support force
    # (docs/equations.md); the 0.5.0 reading, each step over its own peak, beside it
    worst = max(f_pos, key=lambda k: f_pos[k])
    support = max(f_peak.values(), default=math.nan)
    rel = f_pos[worst] / support if math.isfinite(f_pos[worst]) else math.inf
    return dict(force_mae_N=f_pos[worst], force_mae_rel=rel, force_mae_step=worst,
                force_mae_step_rel=max(f_rel.values()), force_mae_by_step_N=f_pos,
                force_mae_time_aligned_N=f_time, max_support_force_N=f_peak)  # fmt: skip


def _velocity_mae(tg, demos, splits, rep) -> dict:
    out: dict = {}
    # velocity: reproduced (measured) carry velocity vs the mean demonstrated, by progress
    goal = tg[1:3]
    w = _window(rep, 2.0, "x", tg[1])
    if w is None:
        out.update(velocity_mae_mps=math.inf, velocity_mae_rel=math.inf)
        return out
    pos = rep.stack(["tool_x", "tool_y"])
    d = pos[w[0] : w[1]] - pos[np.flatnonzero(rep["ctrl_mode"] == 2.0)[0]]
    s_end = float(np.max(d @ goal / float(goal @ goal)))
    grid = np.linspace(0.02, max(0.05, min(0.98, s_end - 0.02)), _GRID)
    demo_v = carry_profiles(demos, splits, goal, grid).mean(axis=0)
    rep_v = _progress_profile(rep.stack(["tool_vx", "tool_vy"])[w[0] : w[1]], d, goal, grid)
    cmd = rep.stack(["ctrl_vx_cmd", "ctrl_vy_cmd"])[w[0] : w[1]]
    mae = np.mean(np.abs(rep_v - demo_v), axis=0)
    vmax = np.max(np.abs(cmd), axis=0)
    relv = mae / vmax
    k = int(np.argmax(relv))
    out.update(
        velocity_mae_mps=float(mae[k]), velocity_mae_rel=float(relv[k]),
        velocity_mae_axis="xy"[k], velocity_mae_by_axis_mps={"x": mae[0], "y": mae[1]},
        max_commanded_velocity_mps={"x": vmax[0], "y": vmax[1]},
    )  # fmt: skip
    return out


def split_errors(splits, truths) -> dict:
    """Largest |detected - ground truth| boundary time per step (s), and overall
    (:func:`step_boundary_error_s` per step). Each truth: a mapping step -> (onset, offset) of
    the tool's motion (a demonstration's ``metadata["step_truth_s"]``, docs/equations.md "Step
    segmentation (issue 16)"), or a plan (anything with ``step_bounds``: the plan's times)."""
    errs = {s: 0.0 for s in STEPS}
    for sp, truth in zip(splits, truths, strict=True):
        for s in STEPS:
            tb = truth[s] if isinstance(truth, Mapping) else truth.step_bounds(s)
            e = step_boundary_error_s({s: sp.times[s]}, {s: tuple(tb)})
            errs[s] = max(errs[s], e)
    return {**{f"{s}_s": v for s, v in errs.items()}, "max_s": max(errs.values())}


def skill_metrics(skill, mass: float, share: float) -> dict:
    """What the learned skill says about the demonstrations: ``demo_displacement_mean_m``
    (the mean step displacements, m), ``stiffness_residual_rms_N`` (virtual-spring fit) and
    ``stable_support_force_N`` (the robot end's share of the weight, ``share m g``, N).
    ``skill``: anything with ``targets`` and ``info["residual_rms_N"]`` (a ComanipModel)."""
    return {
        "demo_displacement_mean_m": [float(v) for v in skill.targets],
        "stable_support_force_N": float(share * mass * GRAVITY),
        "stiffness_residual_rms_N": skill.info["residual_rms_N"],
    }
