"""Figs 7, 8, 10: learning a gait (Algorithm 1) and personalisation (Algorithm 2), Sec. 7.2.

Learning phase: the walker under the learning-phase admittance (Lambda_x = 40 N s^2/m,
Upsilon_x = 80 N s/m), three demonstrations (same user, seeds differ: lean phase and sensor
noise), automatic gait segmentation and the DMP fit -> :class:`GaitModel`.

Personalisation: the proposed VAC alone against the cooperative DMP walker, each run until the
base has travelled ``distance`` (3.2 m); the user's effort and the loop analysis are in
:mod:`.metrics`. The headline DMP walker is the configured one (default ``xf_path="follow"``,
issue 15: the user leads); beside it the paper-literal Algorithm 2 (eq 17, no phase
synchronisation: ``*_no_sync``), eq 17 with the synchronisation (``*_attractor``) and, with
``compare_velocity_path``, the opt-in ``xf_path="velocity"`` reading (``dmp_alt_*``).
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

from ...core.errors import ParameterError
from ...io.config import to_mapping
from ...learning.dmp.cooperative import PhaseSyncParams
from ...learning.dmp.gait_model import GaitModel
from ...report import figures_walker as figs
from ...skills.walker import learn_from_recordings
from ..base import ExperimentResult, Progress, write_outputs
from ..walker_lab import WalkerLab, sub_progress
from ..walker_metrics import arm_rates_max
from .config import DmpConfig
from .headlines import effort_notes, gait_notes, loop_notes, sweep_notes
from .metrics import (
    effort_metrics,
    gait_metrics,
    loop_metrics,
    no_sync_metrics,
    sweep_summary,
    tracking_metrics,
)


def learn(config: DmpConfig, lab: WalkerLab, progress=None, lo: float = 0.0, hi: float = 0.5):
    """The learning phase: demonstrations and Algorithm 1; returns (recordings, model)."""
    demos = []
    n = len(config.demo_seeds)
    for k, seed in enumerate(config.demo_seeds):
        ctrl = lab.controller("learning", vac_params=config.learning_vac)
        demos.append(
            lab.run(
                ctrl, config.user, duration=config.demo_duration, seed=seed,
                progress=sub_progress(
                    progress, lo + (hi - lo) * k / n, lo + (hi - lo) * (k + 1) / n,
                    f"demonstration {k + 1}",
                ),
                metadata={"experiment": "walker-dmp", "phase": "learning", "seed": seed},
            )
        )  # fmt: skip
    return demos, learn_from_recordings(demos, config.gait)


def personalise(config: DmpConfig, model: GaitModel, lab: WalkerLab, progress=None, lo=0.5,
                hi=None):  # fmt: skip
    """Progress goes from ``lo`` to ``hi`` (default ``lo + 0.9 (1 - lo)``). VAC alone and the cooperative DMP over the same distance (and, with
    ``compare_velocity_path``, the opt-in ``"velocity"`` reading as ``"dmp_alt"``); returns
    the recordings by name."""
    runs = [("vac", "vac", config.options), ("dmp", "dmp", config.options)]
    paper = replace(config.options, xf_path="attractor")
    if config.compare_no_sync and config.dmp.phase_sync.enabled:
        # the paper-literal Algorithm 2: eq 17's attractor path, the gait clock not synchronised
        runs.append(("dmp_no_sync", "dmp", paper))
    if config.compare_no_sync and config.options.xf_path != "attractor":
        runs.append(("dmp_attractor", "dmp", paper))  # eq 17 with the phase synchronisation
    if config.compare_velocity_path:
        runs.append(("dmp_alt", "dmp", replace(config.options, xf_path="velocity")))
    recs = {}
    n = len(runs)
    for k, (name, mode, options) in enumerate(runs):
        ctrl = lab.controller(
            mode, vac_params=config.vac, model=model if mode == "dmp" else None,
            dmp_params=(replace(config.dmp, phase_sync=PhaseSyncParams.off())
                        if name == "dmp_no_sync" else config.dmp),
            dmp_options=options,
        )  # fmt: skip
        top = lo + (1.0 - lo) * 0.9 if hi is None else hi
        a = lo + (top - lo) * k / n
        b = lo + (top - lo) * (k + 1) / n
        recs[name] = lab.run(
            ctrl, config.user, duration=config.max_duration, seed=config.seed,
            distance=config.distance, progress=sub_progress(progress, a, b, f"{name} run"),
            metadata={"experiment": "walker-dmp", "phase": "personalisation", "mode": name,
                      "xf_path": options.xf_path},
        )  # fmt: skip
    return recs


def speed_changes(config: DmpConfig, model: GaitModel, lab: WalkerLab) -> dict:
    """The DMP walker while the user's pace changes by ``+-speed_change`` (issue 15's follow
    test); recordings keyed by the pace factor (empty when ``speed_change`` is 0)."""
    if config.speed_change <= 0.0:
        return {}
    recs = {}
    for factor in (1.0 + config.speed_change, 1.0 - config.speed_change):
        ctrl = lab.controller(
            "dmp", vac_params=config.vac, model=model, dmp_params=config.dmp,
            dmp_options=config.options,
        )  # fmt: skip
        recs[factor] = lab.run(
            ctrl, config.user, [(config.change_time, "pace", {"factor": factor})],
            duration=config.change_time + config.change_gaits * model.t_demo, seed=config.seed,
            metadata={"experiment": "walker-dmp", "phase": "speed change", "factor": factor},
        )  # fmt: skip
    return recs


def phase_sweep(config: DmpConfig, lab: WalkerLab, progress=None, lo: float = 0.5,
                hi: float = 0.95) -> dict[str, float]:  # fmt: skip
    """Rerun learning and personalisation with the user's gait started at each phase of
    ``config.phase_sweep``; the ``phase_sweep_*`` metrics (:func:`.metrics.sweep_summary`).
    Progress rises from ``lo`` to ``hi`` through every run of every phase."""
    per_run = []
    n = len(config.phase_sweep)
    for i, phase in enumerate(config.phase_sweep):
        cfg = replace(
            config, user=replace(config.user, gait_phase=phase), compare_velocity_path=False
        )
        a, b = lo + (hi - lo) * i / n, lo + (hi - lo) * (i + 1) / n
        mid = a + 0.45 * (b - a)
        tell = _relabel(progress, f"phase sweep {i + 1}/{n}: ")
        _, model = learn(cfg, lab, tell, a, mid)
        recs = personalise(cfg, model, lab, tell, mid, b)
        m = effort_metrics(recs["vac"], recs["dmp"])
        if "dmp_no_sync" in recs:
            m.update(no_sync_metrics(recs["vac"], recs["dmp_no_sync"]))
        per_run.append(m)
    return sweep_summary(per_run)


def _relabel(progress, prefix: str):
    """``progress`` with ``prefix`` before every message (None stays None)."""
    if progress is None:
        return None
    return lambda fraction, message="": progress(fraction, prefix + message)


def run(
    config: DmpConfig | None = None,
    out_dir: Path | str = "walker-dmp",
    *,
    quick: bool = False,
    progress: Progress | None = None,
) -> ExperimentResult:
    """Learning phase, Algorithm 1, personalisation against the VAC; Figs 7, 8, 10."""
    config = config or DmpConfig()
    if quick:
        config = config.quick()
    out_dir = Path(out_dir)
    wall = time.perf_counter()
    lab = WalkerLab()
    # progress fractions rise monotonically: learning, personalisation, phase sweep, figures
    cut = (0.2, 0.4) if config.phase_sweep else (0.45, 0.95)
    demos, model = learn(config, lab, progress, 0.0, cut[0])
    out_dir.mkdir(parents=True, exist_ok=True)
    model.save(out_dir / "gait_model.npz")
    recs = personalise(config, model, lab, progress, cut[0], cut[1])
    metrics = effort_metrics(recs["vac"], recs["dmp"])
    metrics.update(loop_metrics(config, model, recs))
    metrics.update(gait_metrics(model, config.user))
    changes = speed_changes(config, model, lab)
    if changes:
        metrics.update(tracking_metrics(changes, config.change_time, model.t_demo))
    metrics["arm_rate_max_radps"] = max(
        metrics["arm_rate_max_radps"], *(arm_rates_max(d) for d in demos)
    )
    if config.phase_sweep:
        metrics.update(phase_sweep(config, lab, progress, cut[1], 0.95))
    notes = effort_notes(metrics) + loop_notes(metrics) + sweep_notes(metrics)
    notes += gait_notes(metrics)
    if progress is not None:
        progress(0.95, "figures")
    figures = [
        figs.fig7_gaits(demos, model, out_dir / "fig7_gaits.png", config.gait.segment),
        figs.fig8_attractors(recs["dmp"], model, out_dir / "fig8_attractors.png"),
        figs.fig10_compare(recs["vac"], recs["dmp"], out_dir / "fig10_compare.png"),
    ]
    notes.append(f"wall time {time.perf_counter() - wall:.1f} s")
    series = {f"demo_{i + 1}": d for i, d in enumerate(demos)}
    series.update({f"personalise_{k}": r for k, r in recs.items()})
    series.update({f"speed_change_{f:.2f}": r for f, r in changes.items()})
    result = ExperimentResult(
        name="walker-dmp", metrics=metrics, series=series, figures=figures, notes=notes,
        config={**to_mapping(config), "quick": quick},
    )  # fmt: skip
    write_outputs(result, out_dir)
    if progress is not None:
        progress(1.0, "done")
    return result


def simulate_model(
    model: GaitModel,
    config: DmpConfig | None = None,
    out_dir: Path | str = "sim-walker",
    progress: Progress | None = None,
) -> ExperimentResult:
    """Personalisation phase with a given learned gait (``wmm-assist sim walker --model``)."""
    if not isinstance(model, GaitModel):
        raise ParameterError("model", model, "a GaitModel (wmm-assist learn walker)")
    config = config or DmpConfig()
    out_dir = Path(out_dir)
    wall = time.perf_counter()
    lab = WalkerLab()
    recs = personalise(config, model, lab, progress, 0.0)
    metrics = effort_metrics(recs["vac"], recs["dmp"])
    metrics.update(loop_metrics(config, model, recs))
    metrics["gait_period_s"] = model.t_demo
    metrics["gait_speed_mps"] = model.m_dot_ave
    notes = effort_notes(metrics) + loop_notes(metrics)
    figures = [
        figs.fig8_attractors(recs["dmp"], model, out_dir / "fig8_attractors.png"),
        figs.fig10_compare(recs["vac"], recs["dmp"], out_dir / "fig10_compare.png"),
    ]
    notes.append(f"wall time {time.perf_counter() - wall:.1f} s")
    result = ExperimentResult(
        name="sim-walker", metrics=metrics,
        series={f"personalise_{k}": r for k, r in recs.items()},
        figures=figures, notes=notes, config=to_mapping(config),
    )  # fmt: skip
    write_outputs(result, out_dir)
    if progress is not None:
        progress(1.0, "done")
    return result
