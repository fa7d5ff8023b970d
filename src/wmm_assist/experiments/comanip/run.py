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
from .metrics import reproduction_metrics, skill_metrics, split_errors, target_errors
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
        lp = LearnParams(n_components=tuple(config.n_components))
        skill = _learn(demos, lp)
        _say(progress, done / n_jobs, f"{key}: reproduction")
        rep, ctl = reproduce(config, rig, model, q0, skill, mass, share, config.seed + 7)
        done += 1
        m = reproduction_metrics(config, demos, splits, rep, ctl)
        m["split_error"] = split_errors(splits, plans)
        m.update(skill_metrics(skill, mass, share))
        metrics[key] = m
        learned[key] = (skill, demos, splits, rep, ctl)
        series[f"demo_{key}_1"] = demos[0]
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


def _learn(demos, lp: LearnParams) -> ComanipModel:
    from ...skills.comanip import learn_from_recordings

    return learn_from_recordings(demos, lp)


def _say(progress: Progress | None, frac: float, what: str) -> None:
    if progress is not None:
        progress(frac, what)


def simulate_model(model: ComanipModel | str | Path, config: ComanipConfig | None = None,
                   out_dir: Path | str = "out/comanip-sim", progress: Progress | None = None,
                   ) -> ExperimentResult:  # fmt: skip
    """Reproduce a saved model (``wmm-assist sim comanip``) with the first mass of ``config``.

    Writes the reproduction recording and ``metrics.json`` (reached displacements and target
    errors; no demonstrations, so no force/velocity comparison).
    """
    config = config or ComanipConfig()
    skill = model if isinstance(model, ComanipModel) else ComanipModel.load(model)
    out_dir = Path(out_dir)
    wmm = WmmModel(end_effector="attachment")
    _say(progress, 0.0, "start configuration")
    q0, start_info = start_configuration(config, wmm)
    mass, share = config.masses[0], config.weight_shares[0]
    _say(progress, 0.2, "reproduction")
    rep, ctl = reproduce(config, _rig(config, mass), wmm, q0, skill, mass, share, config.seed)
    reached, rel, errors = target_errors(config.targets, ctl.reached_)
    metrics = {
        "mass_kg": mass,
        "reached_m": [float(v) for v in reached],
        **errors,
        "step_end": {s: ctl.reached_.get(f"{s}_end", "not reached") for s in STEPS},
        "fault": ctl.fault,
        "start": start_info,
    }
    result = ExperimentResult("comanip-sim", metrics, {"reproduction": rep}, [], [],
                              config=asdict(config))  # fmt: skip
    write_outputs(result, out_dir)
    _say(progress, 1.0, "done")
    return result
