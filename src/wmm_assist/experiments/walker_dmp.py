"""Figs 7, 8, 10: learning a gait (Algorithm 1) and personalisation (Algorithm 2), Sec. 7.2.

Learning phase: the walker under the learning-phase admittance (Lambda_x = 40 N s^2/m,
Upsilon_x = 80 N s/m), three demonstrations (same user, seeds differ: lean phase and sensor
noise), automatic gait segmentation and the DMP fit -> :class:`GaitModel`.

Personalisation: the proposed VAC alone against the cooperative DMP (on top of the same VAC),
each run until the base has travelled ``distance`` (3.2 m). The user's effort is measured from
the F/T sensor: traction force ``f_x`` (base frame), power ``p = f_x v_x``, work ``int p dt``.

Loop analysis (:func:`loop_analysis`): the linearised loop user force -> VAC ``xdot_f`` ->
attractor ``g`` (eq 17, an integrator) -> DMP spring -> walker -> user's arm spring-damper,
``L(s) = ((k + c s) / Upsilon_0) / (s (tau_a s + 1)) * omega^2 / (s^2 + 2 zeta omega s + omega^2)``,
its margins and dominant closed-loop pole, against the period of the force oscillation measured
in the DMP run. With ``compare_velocity_path`` the opt-in ``xf_path="velocity"`` reading is run
too (``dmp_alt_*`` metrics, informational; the headline numbers stay the paper's eq 17).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy import signal

from ..control.walker_vac import WalkerVacParams
from ..core.errors import ParameterError
from ..core.validation import positive
from ..io.config import to_mapping
from ..learning.dmp.cooperative import CoopDmpParams, PhaseSyncParams
from ..learning.dmp.gait import GaitParams
from ..learning.dmp.gait_model import GaitModel
from ..report import figures_walker as figs
from ..sim.people.walker_user import WalkerUserParams
from ..skills.walker import WalkerDmpOptions, learn_from_recordings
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
    options : WalkerDmpOptions
        Emergency brake and opt-in variants of the DMP walker (default: paper + brake).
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
    compare_velocity_path : bool
        Also run the opt-in ``xf_path="velocity"`` reading (``dmp_alt_*`` metrics).
    compare_no_sync : bool
        When ``dmp.phase_sync`` is on (the default), also run the DMP with the paper-literal gait
        clock (``PhaseSyncParams.off()``): ``*_no_sync`` metrics (informational), and the phase
        sweep with and without the synchronisation.
    phase_sweep : tuple of float
        Gait phases of the simulated user at t = 0 (fractions of a cycle, ``WalkerUserParams.
        gait_phase``) for which learning and personalisation are rerun: how much the reductions
        depend on the user's gait being in or out of phase with the cloned gait
        (``phase_sweep_*`` metrics, informational); ``()`` skips it.
    """

    user: WalkerUserParams = field(default_factory=WalkerUserParams)
    learning_vac: WalkerVacParams = field(default_factory=WalkerVacParams.learning_phase)
    vac: WalkerVacParams = field(default_factory=WalkerVacParams.paper)
    dmp: CoopDmpParams = field(default_factory=CoopDmpParams)
    options: WalkerDmpOptions = field(default_factory=WalkerDmpOptions)
    gait: GaitParams = field(default_factory=GaitParams)
    demo_duration: float = 15.0
    demo_seeds: tuple[int, ...] = (1, 2, 3)
    distance: float = 3.2
    max_duration: float = 60.0
    seed: int = 10
    compare_velocity_path: bool = True
    compare_no_sync: bool = True
    phase_sweep: tuple[float, ...] = (0.25, 0.5, 0.75)

    def __post_init__(self):
        sweep = tuple(float(f) for f in self.phase_sweep)
        if any(not 0.0 <= f < 1.0 for f in sweep):
            raise ParameterError("phase_sweep", self.phase_sweep, "fractions in [0, 1)")
        object.__setattr__(self, "phase_sweep", sweep)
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
        return replace(self, demo_duration=8.0, distance=1.2, max_duration=20.0, phase_sweep=())


CONFIG_CLASS = DmpConfig

HEADLINES: list[Headline] = [
    Headline("vac_force_mean_N", "VAC only: mean traction force |f_x|", 17.9, "N", "info"),
    Headline("dmp_force_mean_N", "cooperative DMP: mean traction force |f_x|", 7.6, "N", "info"),
    # the paper's figures are the floor (issue #7 goals)
    Headline("force_reduction", "traction force reduction", 0.575, "1", ">= 0.575",
             lambda v: v >= 0.575),
    Headline("power_peak_reduction", "peak power reduction", 0.54, "1", ">= 0.54",
             lambda v: v >= 0.54),
    Headline("work_reduction", "work reduction", 0.65, "1", ">= 0.65", lambda v: v >= 0.65),
    Headline("distance_ratio", "distance DMP / VAC (equal distance)", 1.0, "1",
             "within 5 % of 1", lambda v: abs(v - 1.0) <= 0.05),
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
    """VAC alone and the cooperative DMP over the same distance (and, with
    ``compare_velocity_path``, the opt-in ``"velocity"`` reading as ``"dmp_alt"``); returns
    the recordings by name."""
    runs = [("vac", "vac", config.options), ("dmp", "dmp", config.options)]
    if config.compare_no_sync and config.dmp.phase_sync.enabled:
        runs.append(("dmp_no_sync", "dmp", config.options))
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
        a = lo + (1.0 - lo) * 0.9 * k / n
        b = lo + (1.0 - lo) * 0.9 * (k + 1) / n
        recs[name] = lab.run(
            ctrl, config.user, duration=config.max_duration, seed=config.seed,
            distance=config.distance, progress=sub_progress(progress, a, b, f"{name} run"),
            metadata={"experiment": "walker-dmp", "phase": "personalisation", "mode": name,
                      "xf_path": options.xf_path},
        )  # fmt: skip
    return recs


def loop_margins(num, den) -> dict[str, float]:
    """Margins of an open loop ``L(s) = num(s) / den(s)`` (polynomial coefficients, highest
    power first) under unit negative feedback.

    Returns
    -------
    dict
        ``crossover_radps`` (first ``|L| = 1``), ``phase_margin_deg``, ``phase_crossover_radps``
        (first phase -180 deg; NaN if never), ``gain_margin_db`` (inf if no phase crossover),
        ``pole_real``, ``pole_imag`` (dominant closed-loop pole: largest real part, imag >= 0),
        ``period_s`` (``2 pi / pole_imag``), ``damping_ratio`` (``-Re / |p|``).
    """
    num = np.atleast_1d(np.asarray(num, dtype=float))
    den = np.atleast_1d(np.asarray(den, dtype=float))
    w = np.logspace(-3, 3, 60001)
    _, h = signal.freqs(num, den, w)
    mag = np.abs(h)
    phase = np.degrees(np.unwrap(np.angle(h)))
    out: dict[str, float] = {}
    i = np.flatnonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0))
    if i.size:
        j = int(i[0])
        out["crossover_radps"] = float(w[j])
        out["phase_margin_deg"] = float(180.0 + phase[j])
    else:
        out["crossover_radps"] = out["phase_margin_deg"] = math.nan
    i = np.flatnonzero((phase[:-1] > -180.0) & (phase[1:] <= -180.0))
    if i.size:
        j = int(i[0])
        out["phase_crossover_radps"] = float(w[j])
        out["gain_margin_db"] = float(-20.0 * np.log10(mag[j]))
    else:
        out["phase_crossover_radps"] = math.nan
        out["gain_margin_db"] = math.inf
    poles = np.roots(np.polyadd(den, num))
    p = poles[np.argmax(poles.real + 1e-9 * poles.imag)]
    out["pole_real"] = float(p.real)
    out["pole_imag"] = float(abs(p.imag))
    out["period_s"] = 2.0 * math.pi / abs(p.imag) if abs(p.imag) > 1e-12 else math.inf
    out["damping_ratio"] = float(-p.real / abs(p)) if abs(p) > 0.0 else math.nan
    return out


def loop_analysis(config: DmpConfig, model: GaitModel) -> dict[str, float]:
    """Linearised personalisation loop (module docstring) for the two readings of ``xdot_f``.

    Small-signal VAC gain at zero force: ``1 / Upsilon_0`` with lag ``tau_a = Lambda_0 /
    Upsilon_0``; user arm ``k + c s``; DMP ``g -> m``: ``omega^2 / (s^2 + (alpha_n / tau) s +
    omega^2)``, ``omega^2 = alpha_n beta_n / tau^2``. ``"attractor"`` (eq 17) adds the
    integrator of ``g``; ``"velocity"`` adds ``xdot_f`` to the command (no DMP filter).
    Keys ``loop_*`` (eq 17) and ``loop_alt_*`` (velocity reading), see :func:`loop_margins`.
    """
    k, c = config.user.arm_stiffness, config.user.arm_damping
    ax = config.vac.x
    ups, tau_a = ax.damping0, ax.inertia0 / ax.damping0
    dp = model.params
    w2 = dp.alpha_n * dp.beta_n / dp.tau**2
    dmp_den = [1.0, dp.alpha_n / dp.tau, w2]
    user_vac = np.array([c, k]) / ups
    vac_den = np.polymul([1.0, 0.0], [tau_a, 1.0])  # s (tau_a s + 1)
    m: dict[str, float] = {
        "loop_user_vac_gain_per_s": k / ups,
        "loop_vac_lag_s": tau_a,
        "loop_dmp_omega_radps": math.sqrt(w2),
    }
    eq17 = loop_margins(np.polymul(user_vac, [w2]), np.polymul(vac_den, dmp_den))
    alt = loop_margins(user_vac, vac_den)
    for prefix, res in (("loop_", eq17), ("loop_alt_", alt)):
        for key, val in res.items():
            m[prefix + key] = val
    return m


def force_oscillation(rec, period: float) -> dict[str, float]:
    """Slow oscillation of the user's push in a run: ``f_x`` (sensor, base frame) averaged
    over one gait ``period`` (s; removes the gait ripple), minus its mean. Returns its
    ``osc_period_s`` (first full cycle: between the first and the third zero crossing; NaN if
    fewer) and ``osc_amplitude_N`` (half the peak-to-peak)."""
    t = rec["t"]
    fx = rec["ctrl_fx_base"]
    ok = np.isfinite(fx)
    t, fx = t[ok], fx[ok]
    dt = float(np.median(np.diff(t))) if t.size > 1 else math.nan
    n = int(round(period / dt)) if math.isfinite(dt) and dt > 0 else 0
    if n < 1 or fx.size <= n + 2:
        return {"osc_period_s": math.nan, "osc_amplitude_N": math.nan}
    sm = np.convolve(fx, np.ones(n) / n, mode="valid")
    ts = t[n // 2 : n // 2 + sm.size]
    x = sm - sm.mean()
    zc = ts[np.flatnonzero(np.sign(x[:-1]) * np.sign(x[1:]) < 0)]
    per = float(zc[2] - zc[0]) if zc.size >= 3 else math.nan
    return {"osc_period_s": per, "osc_amplitude_N": float(0.5 * (x.max() - x.min()))}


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
    m["distance_ratio"] = m["dmp_distance_m"] / m["vac_distance_m"]
    m["arm_rate_max_radps"] = max(arm_rates_max(vac), arm_rates_max(dmp))
    return m


def alt_metrics(vac, alt) -> dict[str, float]:
    """``dmp_alt_*``: the opt-in ``"velocity"`` reading against the same VAC run."""
    e = effort(alt)
    ev = effort(vac)
    m = {
        "dmp_alt_force_mean_N": e["force_mean"],
        "dmp_alt_force_signed_mean_N": e["force_signed_mean"],
        "dmp_alt_force_peak_N": e["force_peak"],
        "dmp_alt_force_min_N": e["force_min"],
        "dmp_alt_power_peak_W": e["power_peak"],
        "dmp_alt_work_J": e["work"],
        "dmp_alt_distance_m": e["distance"],
        "dmp_alt_speed_mps": e["speed_mean"],
    }
    m["dmp_alt_force_reduction"] = reduction(ev["force_mean"], e["force_mean"])
    m["dmp_alt_power_peak_reduction"] = reduction(ev["power_peak"], e["power_peak"])
    m["dmp_alt_work_reduction"] = reduction(ev["work"], e["work"])
    m["dmp_alt_arm_rate_max_radps"] = arm_rates_max(alt)
    return m


def no_sync_metrics(vac, rec) -> dict[str, float]:
    """``*_no_sync``: the DMP with the paper-literal gait clock against the same VAC run."""
    e, ev = effort(rec), effort(vac)
    m = {
        "dmp_force_mean_N_no_sync": e["force_mean"],
        "dmp_power_peak_W_no_sync": e["power_peak"],
        "dmp_work_J_no_sync": e["work"],
        "dmp_distance_m_no_sync": e["distance"],
        "force_reduction_no_sync": reduction(ev["force_mean"], e["force_mean"]),
        "power_peak_reduction_no_sync": reduction(ev["power_peak"], e["power_peak"]),
        "work_reduction_no_sync": reduction(ev["work"], e["work"]),
        "distance_ratio_no_sync": e["distance"] / ev["distance"],
    }
    return m


def after_start_metrics(recs, t_from: float) -> dict[str, float]:
    """Peak power after the start-up (rows with ``t >= t_from`` s) per run and its reductions
    against the VAC (informational: in the DMP runs the overall peak is the start-up, when the
    DMP accelerates from rest and the user's arm spring is compressed)."""
    m = {"after_start_from_s": float(t_from)}
    peaks = {k: effort(r, t_from)["power_peak"] for k, r in recs.items()}
    for k, v in peaks.items():
        m[f"{k}_power_peak_after_start_W"] = v
    for k in peaks:
        if k != "vac":
            m[f"{k}_power_peak_after_start_reduction"] = reduction(peaks["vac"], peaks[k])
    return m


def _loop_metrics(config: DmpConfig, model: GaitModel, recs) -> dict[str, float]:
    m = loop_analysis(config, model)
    m.update(after_start_metrics(recs, 2.0 * model.t_demo))
    osc = force_oscillation(recs["dmp"], model.t_demo)
    m["dmp_force_osc_period_s"] = osc["osc_period_s"]
    m["dmp_force_osc_amplitude_N"] = osc["osc_amplitude_N"]
    if "dmp_no_sync" in recs:
        m.update(no_sync_metrics(recs["vac"], recs["dmp_no_sync"]))
    if "dmp_alt" in recs:
        m.update(alt_metrics(recs["vac"], recs["dmp_alt"]))
        osc = force_oscillation(recs["dmp_alt"], model.t_demo)
        m["dmp_alt_force_osc_amplitude_N"] = osc["osc_amplitude_N"]
    return m


def _loop_notes(m: dict[str, float]) -> list[str]:
    notes = [
        "loop analysis (linearised, zero-force VAC gain 1/Upsilon_0): L(s) = ((k + c s)/Upsilon_0)"
        " omega^2 / (s (tau_a s + 1) (s^2 + 2 omega s + omega^2)) with k/Upsilon_0 = "
        f"{m['loop_user_vac_gain_per_s']:.2f} /s, tau_a = {m['loop_vac_lag_s']:.2f} s, omega = "
        f"{m['loop_dmp_omega_radps']:.2f} rad/s: crossover {m['loop_crossover_radps']:.2f} "
        f"rad/s, phase margin {m['loop_phase_margin_deg']:.1f} deg, gain margin "
        f"{m['loop_gain_margin_db']:.2f} dB; dominant closed-loop pole "
        f"{m['loop_pole_real']:+.3f} +- {m['loop_pole_imag']:.3f}j (period "
        f"{m['loop_period_s']:.2f} s, damping ratio {m['loop_damping_ratio']:.3f}). Measured in "
        "the DMP run: gait-averaged force oscillation "
        + (
            f"first cycle {m['dmp_force_osc_period_s']:.2f} s, "
            if math.isfinite(m["dmp_force_osc_period_s"])
            else "(no full slow cycle in the run), "
        )
        + f"amplitude {m['dmp_force_osc_amplitude_N']:.1f} N. The slow mode is close to marginal,"
        " so whatever excites it (a start-up far from steady walking, a change of pace) decays"
        " only slowly; user model and Table 1 gains are fixed, not tuned",
    ]
    if "dmp_alt_force_mean_N" in m:
        notes.append(
            "opt-in reading xf_path='velocity' (Fig 8: the walker follows two trajectories, "
            "generated by m_dot_ave and xdot_f; the DMP spring tracks only int m_dot_ave, xdot_f "
            "is added to the command): loop phase margin "
            f"{m['loop_alt_phase_margin_deg']:.1f} deg; |f_x| {m['dmp_alt_force_mean_N']:.2f} N "
            f"(reduction {m['dmp_alt_force_reduction']:.3f}), peak power reduction "
            f"{m['dmp_alt_power_peak_reduction']:.3f}, work reduction "
            f"{m['dmp_alt_work_reduction']:.3f} (informational; headline numbers are eq 17's)"
        )
    if "force_reduction_no_sync" in m:
        notes.append(
            "paper-literal gait clock (no phase synchronisation, informational *_no_sync): "
            f"|f_x| {m['dmp_force_mean_N_no_sync']:.2f} N (reduction "
            f"{m['force_reduction_no_sync']:.3f}), peak power {m['dmp_power_peak_W_no_sync']:.2f}"
            f" W (reduction {m['power_peak_reduction_no_sync']:.3f}), work "
            f"{m['dmp_work_J_no_sync']:.1f} J (reduction {m['work_reduction_no_sync']:.3f})"
        )
    if "dmp_power_peak_after_start_W" in m:
        txt = (
            "peak power after the start-up (t >= 2 T_demo = "
            f"{m['after_start_from_s']:.2f} s): VAC {m['vac_power_peak_after_start_W']:.2f} W, "
            f"DMP {m['dmp_power_peak_after_start_W']:.2f} W (reduction "
            f"{m['dmp_power_peak_after_start_reduction']:.3f})"
        )
        if "dmp_alt_power_peak_after_start_W" in m:
            txt += (
                f", velocity reading {m['dmp_alt_power_peak_after_start_W']:.2f} W (reduction "
                f"{m['dmp_alt_power_peak_after_start_reduction']:.3f})"
            )
        at_start = m["dmp_power_peak_after_start_W"] < 0.95 * m["dmp_power_peak_W"]
        notes.append(
            txt
            + (
                "; the DMP run's overall peak is in the start-up (informational)"
                if at_start
                else "; the DMP run's peak is not in the start-up (informational)"
            )
        )
    return notes


def _effort_notes(m: dict[str, float]) -> list[str]:
    notes = [
        "traction force = mean |f_x| (base frame, F/T sensor) so that being pulled by the walker "
        "(f_x < 0) counts as effort; the signed mean is *_force_signed_mean_N. Work = int f_x v_x "
        "dt as in the paper (signed); *_work_positive_J integrates only p > 0",
    ]
    swing = m["dmp_force_peak_N"] - m["dmp_force_min_N"]
    if swing > 10.0:
        slow = m.get("dmp_force_osc_amplitude_N", math.nan)
        gait_locked = math.isfinite(slow) and slow < 0.25 * swing
        notes.append(
            f"under the cooperative DMP the force still swings between {m['dmp_force_min_N']:.1f}"
            f" and {m['dmp_force_peak_N']:.1f} N; averaged over one gait period it varies by "
            f"{slow:.1f} N, so the swing is "
            + (
                "mostly at the gait period: the simulated user's gait clock runs from the start"
                " of the run, the cloned gait from the moment contact is detected, and the two"
                " stay out of phase (a person entrains to the walker's rhythm; the user model, fixed"
                " by the simulated-lab issue, does not). That residual push and pull is what keeps"
                " the peak power up"
                if gait_locked
                else "a slow oscillation of the user-walker loop (loop analysis below)"
            )
        )
    for key, paper in (("force_reduction", 0.575), ("power_peak_reduction", 0.54),
                       ("work_reduction", 0.65)):  # fmt: skip
        v = m[key]
        if not v > 0.0:
            notes.append(f"{key} = {v:.3f}: no reduction (goal >= {paper} missed)")
        elif v < paper:
            notes.append(f"{key} = {v:.3f} is short of the paper's {paper} (the goal)")
    return notes


REDUCTIONS = ("force_reduction", "power_peak_reduction", "work_reduction")


def _phase_sweep(config: DmpConfig, lab: WalkerLab, progress=None) -> dict[str, float]:
    """Rerun learning and personalisation with the user's gait started at other phases."""
    values: dict[str, list[float]] = {}
    for phase in config.phase_sweep:
        cfg = replace(
            config, user=replace(config.user, gait_phase=phase), compare_velocity_path=False
        )
        _, model = learn(cfg, lab)
        recs = personalise(cfg, model, lab)
        m = effort_metrics(recs["vac"], recs["dmp"])
        if "dmp_no_sync" in recs:
            m.update(no_sync_metrics(recs["vac"], recs["dmp_no_sync"]))
        for key in REDUCTIONS:
            for k in (key, f"{key}_no_sync"):
                if k in m:
                    values.setdefault(k, []).append(m[k])
        if progress is not None:
            progress(0.9, f"phase sweep {phase:.2f}")
    out: dict[str, float] = {"phase_sweep_count": float(len(config.phase_sweep))}
    for key, vals in values.items():
        base, suffix = (
            (key[: -len("_no_sync")], "_no_sync") if key.endswith("_no_sync") else (key, "")
        )
        for stat, fn in (("min", min), ("max", max), ("mean", lambda v: sum(v) / len(v))):
            out[f"phase_sweep_{base}_{stat}{suffix}"] = float(fn(vals))
    return out


def _sweep_notes(m: dict[str, float]) -> list[str]:
    if "phase_sweep_count" not in m:
        return []

    def span(suffix):
        return ", ".join(
            f"{key} {m[f'phase_sweep_{key}_min{suffix}']:.2f} .. "
            f"{m[f'phase_sweep_{key}_max{suffix}']:.2f} (mean {m[f'phase_sweep_{key}_mean{suffix}']:.2f})"
            for key in REDUCTIONS
        )

    notes = [
        f"the same experiment with the user's gait started {int(m['phase_sweep_count'])} other "
        f"ways in its cycle (WalkerUserParams.gait_phase): {span('')} (informational; the "
        "headline run is the default user, gait_phase = 0)"
    ]
    if "phase_sweep_force_reduction_min_no_sync" in m:
        notes.append(
            "phase sweep with the paper-literal gait clock (no phase synchronisation): "
            f"{span('_no_sync')}"
        )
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
    metrics.update(_loop_metrics(config, model, recs))
    metrics["gait_period_s"] = model.t_demo
    metrics["gait_speed_mps"] = model.m_dot_ave
    metrics["gait_count"] = int(model.periods.size)
    metrics["gait_fit_residual"] = model.residual
    metrics["gait_period_error"] = model.t_demo / config.user.gait_period - 1.0
    metrics["gait_speed_error"] = model.m_dot_ave / config.user.mean_speed - 1.0
    metrics["arm_rate_max_radps"] = max(
        metrics["arm_rate_max_radps"], *(arm_rates_max(d) for d in demos)
    )
    if config.phase_sweep:
        metrics.update(_phase_sweep(config, lab, progress))
    notes = _effort_notes(metrics) + _loop_notes(metrics) + _sweep_notes(metrics)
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
    series.update({f"personalise_{k}": r for k, r in recs.items()})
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
    metrics.update(_loop_metrics(config, model, recs))
    metrics["gait_period_s"] = model.t_demo
    metrics["gait_speed_mps"] = model.m_dot_ave
    notes = _effort_notes(metrics) + _loop_notes(metrics)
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
