"""Figs 7, 8, 10: learning a gait (Algorithm 1) and personalisation (Algorithm 2), Sec. 7.2.

Learning phase: the walker under the learning-phase admittance (Lambda_x = 40 N s^2/m,
Upsilon_x = 80 N s/m), three demonstrations (same user, seeds differ: lean phase and sensor
noise), automatic gait segmentation and the DMP fit -> :class:`GaitModel`.

Personalisation: the proposed VAC alone against the cooperative DMP (on top of the same VAC),
each run until the base has travelled ``distance`` (3.2 m). The user's effort is measured from
the F/T sensor: traction force ``f_x`` (base frame), power ``p = f_x v_x``, work ``int p dt``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..control.walker_vac import WalkerVacParams
from ..errors import ParameterError
from ..io.config import to_mapping
from ..learning.coop_dmp import CoopDmpParams
from ..learning.gait import GaitParams
from ..learning.gait_model import GaitModel
from ..report import figures_walker as figs
from ..sim.walker_user import WalkerUserParams
from ..tasks.walker import learn_from_recordings
from ..validation import positive
from .base import ExperimentResult, Headline, Progress, write_outputs
from .walker_common import WalkerLab, arm_rates_max, effort, reduction, sub_progress


@dataclass(frozen=True)
class DmpConfig:
    """Set-up of the learning and personalisation experiments (defaults: Sec. 7.2, Table 1).

    Parameters
    ----------
    user : WalkerUserParams
        The simulated user (fixed defaults: 0.1741 m/s, 2.25 s).
    learning_vac : WalkerVacParams
        Learning-phase admittance (Lambda = 40, Upsilon = 80).
    vac : WalkerVacParams
        The proposed VAC (used alone, and as ``xdot_f`` under the DMP).
    dmp : CoopDmpParams
        Algorithm 2 thresholds and barrier (Table 1).
    gait : GaitParams
        Algorithm 1 (DMP of Table 1, automatic segmentation).
    demo_duration : float
        Length of each demonstration, s.
    demo_seeds : tuple of int
        One demonstration per seed (three in the paper).
    distance : float
        Distance each personalisation run covers, m (about 3.2 m in Fig 10).
    max_duration : float
        Upper bound of a personalisation run, s.
    seed : int
        Seed of the personalisation runs.
    """

    user: WalkerUserParams = field(default_factory=WalkerUserParams)
    learning_vac: WalkerVacParams = field(default_factory=WalkerVacParams.learning_phase)
    vac: WalkerVacParams = field(default_factory=WalkerVacParams.paper)
    dmp: CoopDmpParams = field(default_factory=CoopDmpParams)
    gait: GaitParams = field(default_factory=GaitParams)
    demo_duration: float = 15.0
    demo_seeds: tuple[int, ...] = (1, 2, 3)
    distance: float = 3.2
    max_duration: float = 60.0
    seed: int = 10

    def __post_init__(self):
        for name in ("demo_duration", "distance", "max_duration"):
            positive(name, getattr(self, name))
        seeds = tuple(self.demo_seeds)
        if not seeds or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in seeds):
            raise ParameterError("demo_seeds", self.demo_seeds, "one or more integers >= 0")
        object.__setattr__(self, "demo_seeds", seeds)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", self.seed, "an integer >= 0")

    def quick(self) -> DmpConfig:
        """Short horizons for tests: 8 s demonstrations, 1.2 m personalisation runs."""
        return replace(self, demo_duration=8.0, distance=1.2, max_duration=20.0)


CONFIG_CLASS = DmpConfig

HEADLINES: list[Headline] = [
    Headline("vac_force_mean_N", "VAC only: mean traction force |f_x|", 17.9, "N", "info"),
    Headline("dmp_force_mean_N", "cooperative DMP: mean traction force |f_x|", 7.6, "N", "info"),
    Headline("force_reduction", "traction force reduction", 0.575, "1", "> 0",
             lambda v: v > 0.0),
    Headline("power_peak_reduction", "peak power reduction", 0.54, "1", "> 0",
             lambda v: v > 0.0),
    Headline("work_reduction", "work reduction", 0.65, "1", "> 0", lambda v: v > 0.0),
    Headline("gait_period_s", "learned gait period T_demo", 2.25, "s", "within 3 % of 2.25",
             lambda v: abs(v / 2.25 - 1.0) <= 0.03),
    Headline("gait_speed_mps", "learned gait speed m_dot_ave", 0.1741, "m/s",
             "within 3 % of 0.1741", lambda v: abs(v / 0.1741 - 1.0) <= 0.03),
]  # fmt: skip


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


def personalise(config: DmpConfig, model: GaitModel, lab: WalkerLab, progress=None, lo=0.5):
    """VAC alone and the cooperative DMP over the same distance; returns the two recordings."""
    recs = {}
    for k, mode in enumerate(("vac", "dmp")):
        ctrl = lab.controller(
            mode, vac_params=config.vac, model=model if mode == "dmp" else None,
            dmp_params=config.dmp,
        )  # fmt: skip
        a = lo + (1.0 - lo) * 0.9 * k / 2
        b = lo + (1.0 - lo) * 0.9 * (k + 1) / 2
        recs[mode] = lab.run(
            ctrl, config.user, duration=config.max_duration, seed=config.seed,
            distance=config.distance, progress=sub_progress(progress, a, b, f"{mode} run"),
            metadata={"experiment": "walker-dmp", "phase": "personalisation", "mode": mode},
        )  # fmt: skip
    return recs


def effort_metrics(vac, dmp) -> dict[str, float]:
    """Fig 10 metrics of the two runs (keys of :data:`HEADLINES` plus details)."""
    e = {"vac": effort(vac), "dmp": effort(dmp)}
    m: dict[str, float] = {}
    for name in ("vac", "dmp"):
        x = e[name]
        m[f"{name}_force_mean_N"] = x["force_mean"]
        m[f"{name}_force_signed_mean_N"] = x["force_signed_mean"]
        m[f"{name}_force_peak_N"] = x["force_peak"]
        m[f"{name}_force_min_N"] = x["force_min"]
        m[f"{name}_power_peak_W"] = x["power_peak"]
        m[f"{name}_work_J"] = x["work"]
        m[f"{name}_work_positive_J"] = x["work_positive"]
        m[f"{name}_distance_m"] = x["distance"]
        m[f"{name}_duration_s"] = x["duration"]
        m[f"{name}_speed_mps"] = x["speed_mean"]
    m["force_reduction"] = reduction(m["vac_force_mean_N"], m["dmp_force_mean_N"])
    m["force_signed_reduction"] = reduction(
        m["vac_force_signed_mean_N"], m["dmp_force_signed_mean_N"]
    )
    m["power_peak_reduction"] = reduction(m["vac_power_peak_W"], m["dmp_power_peak_W"])
    m["work_reduction"] = reduction(m["vac_work_J"], m["dmp_work_J"])
    m["work_positive_reduction"] = reduction(m["vac_work_positive_J"], m["dmp_work_positive_J"])
    m["arm_rate_max_radps"] = max(arm_rates_max(vac), arm_rates_max(dmp))
    return m


def _effort_notes(m: dict[str, float]) -> list[str]:
    notes = [
        "traction force = mean |f_x| (base frame, F/T sensor) so that being pulled by the walker "
        "(f_x < 0) counts as effort; the signed mean is *_force_signed_mean_N. Work = int f_x v_x "
        "dt as in the paper (signed); *_work_positive_J integrates only p > 0",
    ]
    if m["dmp_force_min_N"] < -5.0:
        notes.append(
            f"under the cooperative DMP the force swings between {m['dmp_force_min_N']:.1f} and "
            f"{m['dmp_force_peak_N']:.1f} N: the loop user force -> VAC xdot_f -> integrated "
            "attractor g (eq 17) -> DMP (alpha_n = 4, beta_n = 1) -> walker -> user's arm spring "
            "(k = 300 N/m) has too little phase margin and settles into a slow oscillation "
            "(period of several seconds) around the user; the signed force and the work fall a lot, "
            "the force magnitude and the peak power much less"
        )
    for key, paper in (("force_reduction", 0.575), ("power_peak_reduction", 0.54),
                       ("work_reduction", 0.65)):  # fmt: skip
        v = m[key]
        if not v > 0.0:
            notes.append(f"{key} = {v:.3f}: no reduction (goal > 0 missed; paper {paper})")
        elif v < paper:
            notes.append(f"{key} = {v:.3f} is below the paper's {paper}")
    return notes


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
    demos, model = learn(config, lab, progress, 0.0, 0.45)
    out_dir.mkdir(parents=True, exist_ok=True)
    model.save(out_dir / "gait_model.npz")
    recs = personalise(config, model, lab, progress, 0.45)
    metrics = effort_metrics(recs["vac"], recs["dmp"])
    metrics["gait_period_s"] = model.t_demo
    metrics["gait_speed_mps"] = model.m_dot_ave
    metrics["gait_count"] = int(model.periods.size)
    metrics["gait_fit_residual"] = model.residual
    metrics["gait_period_error"] = model.t_demo / config.user.gait_period - 1.0
    metrics["gait_speed_error"] = model.m_dot_ave / config.user.mean_speed - 1.0
    metrics["arm_rate_max_radps"] = max(
        metrics["arm_rate_max_radps"], *(arm_rates_max(d) for d in demos)
    )
    notes = _effort_notes(metrics)
    for key in ("gait_period_error", "gait_speed_error"):
        if abs(metrics[key]) > 0.03:
            notes.append(f"{key} = {metrics[key]:+.3f}: outside the 3 % goal")
    if progress is not None:
        progress(0.95, "figures")
    figures = [
        figs.fig7_gaits(demos, model, out_dir / "fig7_gaits.png", config.gait.segment),
        figs.fig8_attractors(recs["dmp"], model, out_dir / "fig8_attractors.png"),
        figs.fig10_compare(recs["vac"], recs["dmp"], out_dir / "fig10_compare.png"),
    ]
    notes.append(f"wall time {time.perf_counter() - wall:.1f} s")
    series = {f"demo_{i + 1}": d for i, d in enumerate(demos)}
    series.update({"personalise_vac": recs["vac"], "personalise_dmp": recs["dmp"]})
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
    metrics["gait_period_s"] = model.t_demo
    metrics["gait_speed_mps"] = model.m_dot_ave
    notes = _effort_notes(metrics)
    figures = [
        figs.fig8_attractors(recs["dmp"], model, out_dir / "fig8_attractors.png"),
        figs.fig10_compare(recs["vac"], recs["dmp"], out_dir / "fig10_compare.png"),
    ]
    notes.append(f"wall time {time.perf_counter() - wall:.1f} s")
    result = ExperimentResult(
        name="sim-walker", metrics=metrics,
        series={"personalise_vac": recs["vac"], "personalise_dmp": recs["dmp"]},
        figures=figures, notes=notes, config=to_mapping(config),
    )  # fmt: skip
    write_outputs(result, out_dir)
    if progress is not None:
        progress(1.0, "done")
    return result
