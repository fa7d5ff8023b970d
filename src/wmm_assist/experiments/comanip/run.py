"""Sec 7.3, Figs 15-20: heavy-object co-manipulation learned from demonstration.

Per object mass: ``n_demos`` simulated demonstrations (demonstrator at the tool, co-carrier at the
object's far end, robot under the 3-D admittance of Sec 7.3), the automatic lift/carry/lower
split, learning (GMM per step, virtual springs, GMR), and one reproduction with the demonstrator
removed (robot + co-carrier only). Metrics per mass under ``"1kg"``, ``"3kg"``, ``"5kg"``.
"""

from __future__ import annotations

import time
from dataclasses import asdict, replace
from pathlib import Path

from ...core.errors import ParameterError
from ...io.recording import Recording
from ...robot.model import WmmModel
from ...skills.comanip import STEPS, ComanipModel, LearnParams, split_demonstration
from ..base import ExperimentResult, Progress, write_outputs
from .config import ComanipConfig
from .headlines import notes as make_notes
from .metrics import (
    GRAVITY,
    reached_by_skill,
    reproduction_metrics,
    skill_metrics,
    split_errors,
    target_errors,
)
from .scenario import _rig, demonstrate, reproduce, start_configuration


def demo_seed(seed: int, mass: float, index: int) -> int:
    """Seed of demonstration ``index`` (0-based) of ``mass`` kg: it depends on the mass, not on
    which other masses run, so ``--mass 5`` repeats the 5 kg demonstrations of the full run."""
    return seed * 10_000_000 + round(mass * 1000) * 100 + index + 1


def run(config: ComanipConfig | None = None, out_dir: Path | str = "out/comanip", *,
        quick: bool = False, progress: Progress | None = None,
        masses: tuple[float, ...] | None = None) -> ExperimentResult:  # fmt: skip
    """Demonstrate, split, learn and reproduce for each mass; write metrics and figures."""
    config = config or ComanipConfig()
    out_dir = Path(out_dir)
    wall0 = time.perf_counter()
    if quick:
        config = replace(config, masses=config.masses[:1], weight_shares=config.weight_shares[:1],
                         n_demos=min(config.n_demos, 2), demo_tail=0.5,
                         opt_duration=min(config.opt_duration, 5.0))  # fmt: skip
    pairs = list(zip(config.masses, config.weight_shares, strict=True))
    if masses is not None:
        pairs = [(m, s) for m, s in pairs if any(abs(m - x) < 1e-9 for x in masses)]
        if not pairs:
            raise ParameterError("masses", masses, f"a subset of {list(config.masses)}")
    model = WmmModel(end_effector="attachment")
    _say(progress, 0.0, "start configuration")
    q0, start_info = start_configuration(config, model)
    metrics: dict = {}
    series: dict[str, Recording] = {}
    notes: list[str] = []
    learned: dict = {}
    n_jobs = len(pairs) * (config.n_demos + 1)
    done = 0
    for mass, share in pairs:
        key = f"{mass:g}kg"
        rig = _rig(config, mass)
        demos, plans = [], []
        for i in range(config.n_demos):
            _say(progress, done / n_jobs, f"{key}: demonstration {i + 1}")
            seed = demo_seed(config.seed, mass, i)
            rec, plan = demonstrate(config, rig, model, q0, mass, share, seed)
            demos.append(rec)
            plans.append(plan)
            done += 1
        splits = [split_demonstration(r) for r in demos]
        skill = _learn(demos, learn_params(config, mass, share))
        _say(progress, done / n_jobs, f"{key}: reproduction")
        rep, ctl = reproduce(config, rig, model, q0, skill, mass, share, config.seed + 7)
        done += 1
        m = reproduction_metrics(config, demos, splits, rep, ctl, skill.static_load)
        m["split_error"] = split_errors(splits, [r.metadata["step_truth_s"] for r in demos])
        m.update(skill_metrics(skill, mass, share))
        metrics[key] = m
        learned[key] = (skill, demos, splits, rep, ctl)
        for i, rec in enumerate(demos):  # every demonstration: `learn comanip` re-learns
            series[f"demo_{key}_{i + 1}"] = rec
        series[f"reproduction_{key}"] = rep
        skill.save(out_dir / f"comanip_model_{key}.npz")
        make_notes(notes, key, m)
    metrics["start"] = start_info
    figures = []
    _say(progress, 0.97, "figures")
    try:
        from ...report.figures_comanip import make_figures

        figures = make_figures(learned, config, out_dir)
    except ImportError as exc:  # matplotlib missing
        notes.append(f"figures skipped: {exc}")
    metrics["wall_time_s"] = time.perf_counter() - wall0
    if config.start == "optimised" and start_info.get("sigma_final", 0) <= start_info.get(
        "sigma_initial", 0
    ):
        notes.append("the capability optimisation did not raise sigma; started from COMANIP_ARM_Q")
    result = ExperimentResult("comanip", metrics, series, figures, notes,
                              config={**asdict(config), "quick": quick})  # fmt: skip
    write_outputs(result, out_dir)
    _say(progress, 1.0, "done")
    return result


def learn_params(config: ComanipConfig, mass: float, share: float) -> LearnParams:
    """How the experiment learns: the F/T wrench with the payload compensated (the robot end's
    weight share ``share m g`` of the object, N), the object's mass stored in the model."""
    return LearnParams(n_components=tuple(config.n_components), mass=float(mass),
                       static_load=(0.0, 0.0, -float(share) * float(mass) * GRAVITY))  # fmt: skip


def _learn(demos, lp: LearnParams) -> ComanipModel:
    from ...skills.comanip import learn_from_recordings

    return learn_from_recordings(demos, lp)


def _say(progress: Progress | None, frac: float, what: str) -> None:
    if progress is not None:
        progress(frac, what)


def simulate_model(model: ComanipModel | str | Path, config: ComanipConfig | None = None,
                   out_dir: Path | str = "out/comanip-sim", progress: Progress | None = None,
                   mass: float | None = None) -> ExperimentResult:  # fmt: skip
    """Reproduce a saved model (``wmm-assist sim comanip``).

    The object's mass: ``mass`` (``--mass``) if given, else the model's (stored at learning),
    else the first of ``config.masses``; a ``mass`` that differs from the model's is simulated
    all the same, with a warning in the notes (``result.notes``) and ``mass_mismatch`` in the
    metrics. The robot end's weight share: the model's payload load over ``m g`` when it has
    one, else the config's share. Writes the reproduction recording and ``metrics.json``
    (reached displacements and target errors; no demonstrations, so no force/velocity MAE).
    """
    import math

    config = config or ComanipConfig()
    skill = model if isinstance(model, ComanipModel) else ComanipModel.load(model)
    out_dir = Path(out_dir)
    notes: list[str] = []
    learned = skill.mass
    if mass is not None:
        if not (0.0 < float(mass) <= 10.0):
            raise ParameterError("mass", mass, "a mass in (0, 10] kg")
        mass = float(mass)
        if not math.isnan(learned) and abs(mass - learned) > 1e-6 * max(1.0, learned):
            notes.append(f"warning: --mass {mass:g} kg differs from the model's {learned:g} kg "
                         "(the skill was learned with another object)")  # fmt: skip
    elif not math.isnan(learned):
        mass = learned
    else:
        mass = float(config.masses[0])
        notes.append(f"warning: the model does not store its mass; simulating {mass:g} kg "
                     "(the config's first mass)")  # fmt: skip
    load_z = float(skill.static_load[2])
    if load_z < 0.0:
        share = min(max(-load_z / (mass * GRAVITY), 0.05), 0.95)
    else:
        near = min(range(len(config.masses)), key=lambda i: abs(config.masses[i] - mass))
        share = float(config.weight_shares[near])
    wmm = WmmModel(end_effector="attachment")
    _say(progress, 0.0, "start configuration")
    q0, start_info = start_configuration(config, wmm)
    _say(progress, 0.2, "reproduction")
    rep, ctl = reproduce(config, _rig(config, mass), wmm, q0, skill, mass, share, config.seed)
    reached, rel, errors = target_errors(config.targets, ctl.reached_)
    step_end = {s: ctl.reached_.get(f"{s}_end", "not reached") for s in STEPS}
    metrics = {
        "mass_kg": mass,
        "model_mass_kg": None if math.isnan(learned) else learned,
        "mass_mismatch": bool(notes and notes[0].startswith("warning: --mass")),
        "weight_share": share,
        "reached_m": [float(v) for v in reached],
        **errors,
        "step_end": step_end,
        "reached_by_skill": reached_by_skill(step_end),
        "fault": ctl.fault,
        "start": start_info,
    }
    result = ExperimentResult("comanip-sim", metrics, {"reproduction": rep}, [], notes,
                              config=asdict(config))  # fmt: skip
    write_outputs(result, out_dir)
    _say(progress, 1.0, "done")
    return result
