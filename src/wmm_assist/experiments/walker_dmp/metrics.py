"""Metrics of Figs 7, 8, 10 (pure): effort of the personalisation runs, the learned gait, the
linearised loop and the slow force oscillation. No simulation, no file IO.

Effort (issue 15, honest; :func:`~wmm_assist.study.metrics_walker.effort_terms`, the one
definition the study uses too): traction force ``f_x`` (F/T sensor, base frame), power
``p = f_x v_x``; ``force_reduction`` from mean |f_x|, ``power_peak_reduction`` from the peak of
|p| (power spent being pulled counts), ``work_reduction`` from the user's positive work,
``pull_work_fraction`` (the walker's work on the user over the VAC's positive work),
``pull_min_N``; reductions are ``1 - DMP / VAC``; the paper's readings (peak of signed p, signed
work) stay as ``*_paper``. The runs end at equal distance; ``*_equal_time`` compares them over
the same time span (the shorter run's).

Loop analysis (:func:`loop_analysis`): the coupled loop of
:mod:`wmm_assist.skills.walker.stability` (arm, body, delays, holds, the base) for the walker's
structure (``loop_*``: the deployed one, ``"follow"`` by default), for the paper's eq 17 path
(``loop_paper_*``, the old ``L(s) = ((k + c s) / Upsilon_0) / (s (tau_a s + 1)) omega^2 /
(s^2 + 2 omega s + omega^2)`` with the delays) and for the VAC alone (``loop_vac_*``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy import signal

from ...core.errors import ParameterError
from ...skills.walker import stability as stab
from ...study.metrics_walker import assistance, effort_terms, speed_tracking_error
from ..walker_metrics import arm_rates_max, effort, reduction, stats
from .config import DmpConfig

#: The headline reductions (also aggregated over the phase sweep).
REDUCTIONS = ("force_reduction", "power_peak_reduction", "work_reduction")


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


def human_of(user) -> stab.HumanLoopParams:
    """The loop model's user: a walking person (body, propulsion, reaction) as it is, or the
    paper's velocity-source user (no body fields: the arm against an immovable body)."""
    if hasattr(user, "body_mass"):
        return stab.HumanLoopParams.from_person(user)
    return stab.HumanLoopParams(
        arm_stiffness=float(user.arm_stiffness), arm_damping=float(user.arm_damping),
        body_mass=1e6, propulsion_time=0.5, integral_time=0.0,
    )  # fmt: skip


def walker_loop(config, model, structure: str) -> stab.WalkerLoopParams:
    """The walker side of the loop for ``structure`` (``"follow"``, ``"attractor"``, ``"vac"``)
    from the experiment's VAC, DMP and follower settings."""
    ax = config.vac.x
    dp = model.params
    if structure == "follow":
        options = getattr(config, "options", None)
        fp = options.follower if options is not None else None
        if fp is None:
            from ...learning.dmp.follower import FollowerParams

            fp = FollowerParams()
        return stab.WalkerLoopParams(
            "follow", fp.inertia, fp.damping, fp.adapt_gain * fp.yield_factor, fp.ripple_max
        )
    return stab.WalkerLoopParams(
        structure, ax.inertia0, ax.damping0, alpha_n=dp.alpha_n, beta_n=dp.beta_n, tau=dp.tau
    )


def loop_analysis(config: DmpConfig, model) -> dict[str, float]:
    """Margins of the coupled loop (module docstring) with the configured user: ``loop_*`` for
    the deployed structure (``config.options.xf_path``; ``"velocity"`` is analysed as the VAC
    alone, its DMP being open loop), ``loop_paper_*`` for eq 17, ``loop_vac_*`` for the VAC.
    The adaptation gain is taken at its fastest (the yield rate) and the ripple at its bound.
    ``config``: anything with ``user`` and ``vac`` (and optionally ``options``)."""
    human = human_of(config.user)
    options = getattr(config, "options", None)
    path = options.xf_path if options is not None else "follow"
    deployed = {"follow": "follow", "attractor": "attractor", "velocity": "vac"}[path]
    ax = config.vac.x
    m: dict[str, float] = {
        "loop_user_vac_gain_per_s": human.arm_stiffness / ax.damping0,
        "loop_vac_lag_s": ax.inertia0 / ax.damping0,
        "loop_dmp_omega_radps": math.sqrt(model.params.alpha_n * model.params.beta_n)
        / model.params.tau,
    }
    for prefix, structure in (("loop_", deployed), ("loop_paper_", "attractor"),
                              ("loop_vac_", "vac")):  # fmt: skip
        res = stab.loop_margins_at(human, walker_loop(config, model, structure))
        for key, val in res.items():
            m[prefix + key] = float(val)
        m[prefix + "period_s"] = (
            2.0 * math.pi / res["pole_imag"] if res["pole_imag"] > 1e-12 else math.inf
        )
        mag = math.hypot(res["pole_real"], res["pole_imag"])
        m[prefix + "damping_ratio"] = -res["pole_real"] / mag if mag > 0 else math.nan
    return m


def force_oscillation(rec, period: float) -> dict[str, float]:
    """Slow oscillation of the user's push in a run: ``f_x`` (sensor, base frame) averaged
    over one gait ``period`` (s; removes the gait ripple), minus its mean. Returns its
    ``osc_period_s`` (first full cycle: between the first and the third zero crossing; NaN if
    fewer) and ``osc_amplitude_N`` (half the peak-to-peak); both NaN when the run holds no more
    than one period (+ 2 samples) of sensor samples.

    Raises
    ------
    ParameterError
        ``period`` is not a finite number > 0.
    """
    try:
        ok = math.isfinite(float(period)) and float(period) > 0.0
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ParameterError("period", period, "a finite gait period > 0 s")
    t = np.asarray(rec["t"], dtype=float)
    fx = np.asarray(rec["ctrl_fx_base"], dtype=float)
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


def honest_effort(vac, dmp, t_to: float = math.inf, suffix: str = "") -> dict[str, float]:
    """Issue 15's effort metrics of the ``dmp`` run against the ``vac`` run over
    ``[0, t_to]`` (:func:`~wmm_assist.study.metrics_walker.assistance`), keys + ``suffix``."""
    tv = effort_terms(vac["t"], vac["ctrl_fx_base"], vac["base_vx"], t_to=t_to)
    td = effort_terms(dmp["t"], dmp["ctrl_fx_base"], dmp["base_vx"], t_to=t_to)
    m = assistance(tv, td)
    m["vac_power_peak_abs_W"] = tv["power_peak_abs"]
    m["dmp_power_peak_abs_W"] = td["power_peak_abs"]
    m["vac_work_pull_J"] = tv["work_pull"]
    m["dmp_work_pull_J"] = td["work_pull"]
    return {k + suffix: float(v) for k, v in m.items()}


def _until(rec, t_to: float):
    t = np.asarray(rec["t"], dtype=float)
    x = np.asarray(rec["base_x"], dtype=float)
    return float(np.interp(min(t_to, t[-1]), t, x) - x[0])


def effort_metrics(vac, dmp) -> dict[str, float]:
    """Fig 10 metrics of the two runs (keys of :data:`HEADLINES` plus details): the honest
    effort (module docstring) at equal distance (the runs as they are) and at equal time
    (``*_equal_time``), the paper's readings as ``*_paper``, distances and durations."""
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
    m.update(honest_effort(vac, dmp))
    m["force_signed_reduction"] = reduction(
        m["vac_force_signed_mean_N"], m["dmp_force_signed_mean_N"]
    )
    m["power_peak_reduction_paper"] = reduction(m["vac_power_peak_W"], m["dmp_power_peak_W"])
    m["work_reduction_paper"] = reduction(m["vac_work_J"], m["dmp_work_J"])
    m["work_positive_reduction"] = m["work_reduction"]
    m["distance_ratio"] = m["dmp_distance_m"] / m["vac_distance_m"]
    m["duration_ratio"] = m["dmp_duration_s"] / m["vac_duration_s"]
    t_eq = min(float(vac["t"][-1]), float(dmp["t"][-1]))
    m["equal_time_s"] = t_eq
    eq = honest_effort(vac, dmp, t_eq, "_equal_time")
    m.update({k: v for k, v in eq.items() if not k.startswith(("vac_", "dmp_"))})
    m["vac_distance_equal_time_m"] = _until(vac, t_eq)
    m["dmp_distance_equal_time_m"] = _until(dmp, t_eq)
    m["distance_ratio_equal_time"] = m["dmp_distance_equal_time_m"] / m["vac_distance_equal_time_m"]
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
    m["dmp_alt_power_peak_reduction_paper"] = reduction(ev["power_peak"], e["power_peak"])
    m["dmp_alt_work_reduction_paper"] = reduction(ev["work"], e["work"])
    h = honest_effort(vac, alt)
    for key in ("power_peak_reduction", "work_reduction", "pull_work_fraction", "pull_min_N"):
        m[f"dmp_alt_{key}"] = h[key]
    m["dmp_alt_arm_rate_max_radps"] = arm_rates_max(alt)
    return m


def variant_metrics(vac, rec, suffix: str) -> dict[str, float]:
    """A variant DMP run against the same VAC run: its honest effort metrics (keys +
    ``suffix``), the paper's readings (``*_paper`` + suffix), its force, power, work and
    distance."""
    e, ev = effort(rec), effort(vac)
    m = {
        f"dmp_force_mean_N{suffix}": e["force_mean"],
        f"dmp_power_peak_W{suffix}": e["power_peak"],
        f"dmp_work_J{suffix}": e["work"],
        f"dmp_distance_m{suffix}": e["distance"],
        f"distance_ratio{suffix}": e["distance"] / ev["distance"],
        f"power_peak_reduction_paper{suffix}": reduction(ev["power_peak"], e["power_peak"]),
        f"work_reduction_paper{suffix}": reduction(ev["work"], e["work"]),
    }
    h = honest_effort(vac, rec)
    for key in ("force_reduction", "power_peak_reduction", "work_reduction",
                "pull_work_fraction", "pull_min_N", "dmp_power_peak_abs_W"):  # fmt: skip
        m[key + suffix] = h[key]
    return m


def no_sync_metrics(vac, rec) -> dict[str, float]:
    """``*_no_sync``: the paper-literal DMP (eq 17 attractor path, no phase synchronisation)
    against the same VAC run."""
    return variant_metrics(vac, rec, "_no_sync")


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


def loop_metrics(config: DmpConfig, model, recs: Mapping) -> dict[str, float]:
    """Loop analysis, peak power after the start-up (from 2 T_demo), the slow force oscillation
    of the DMP run and, where those runs exist, the ``*_no_sync`` and ``dmp_alt_*`` metrics.
    ``recs``: recordings keyed ``"vac"``, ``"dmp"`` and optionally ``"dmp_no_sync"``,
    ``"dmp_alt"``; ``model``: the learned :class:`GaitModel`."""
    m = loop_analysis(config, model)
    m.update(after_start_metrics(recs, 2.0 * model.t_demo))
    osc = force_oscillation(recs["dmp"], model.t_demo)
    m["dmp_force_osc_period_s"] = osc["osc_period_s"]
    m["dmp_force_osc_amplitude_N"] = osc["osc_amplitude_N"]
    if "dmp_no_sync" in recs:
        m.update(no_sync_metrics(recs["vac"], recs["dmp_no_sync"]))
    if "dmp_attractor" in recs:
        m.update(variant_metrics(recs["vac"], recs["dmp_attractor"], "_attractor"))
    if "dmp_alt" in recs:
        m.update(alt_metrics(recs["vac"], recs["dmp_alt"]))
        osc = force_oscillation(recs["dmp_alt"], model.t_demo)
        m["dmp_alt_force_osc_amplitude_N"] = osc["osc_amplitude_N"]
    return m


def gait_metrics(model, user) -> dict[str, float]:
    """The learned gait (Algorithm 1) against the simulated user's: ``gait_period_s``,
    ``gait_speed_mps``, ``gait_count``, ``gait_fit_residual`` and the relative errors
    ``gait_period_error``, ``gait_speed_error``. ``model``: a :class:`GaitModel`; ``user``:
    anything with ``gait_period`` (s) and ``mean_speed`` (m/s)."""
    return {
        "gait_period_s": model.t_demo,
        "gait_speed_mps": model.m_dot_ave,
        "gait_count": int(model.periods.size),
        "gait_fit_residual": model.residual,
        "gait_period_error": model.t_demo / user.gait_period - 1.0,
        "gait_speed_error": model.m_dot_ave / user.mean_speed - 1.0,
    }


def sweep_summary(runs: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """Phase-sweep aggregate: for each of :data:`REDUCTIONS` (and its ``_no_sync`` twin) present
    in the per-run metrics ``runs``, ``phase_sweep_{key}_{min,max,mean}[_no_sync]``, plus
    ``phase_sweep_count`` (the number of runs). An empty ``runs`` gives only the count (0)."""
    values: dict[str, list[float]] = {}
    for m in runs:
        for key in REDUCTIONS:
            for k in (key, f"{key}_no_sync"):
                if k in m:
                    values.setdefault(k, []).append(m[k])
    out: dict[str, float] = {"phase_sweep_count": float(len(runs))}
    for key, vals in values.items():
        base, suffix = (
            (key[: -len("_no_sync")], "_no_sync") if key.endswith("_no_sync") else (key, "")
        )
        for stat, value in stats(vals).items():
            out[f"phase_sweep_{base}_{stat}{suffix}"] = float(value)
    return out


def force_swing(m: Mapping[str, float]) -> dict[str, float | bool]:
    """How the DMP run's push swings, from its metrics: ``swing_N`` (peak minus minimum f_x),
    ``slow_N`` (the gait-averaged oscillation amplitude, NaN if absent) and ``gait_locked``
    (the slow part is under a quarter of the swing: the swing is at the gait period)."""
    swing = m["dmp_force_peak_N"] - m["dmp_force_min_N"]
    slow = m.get("dmp_force_osc_amplitude_N", math.nan)
    return {"swing_N": swing, "slow_N": slow,
            "gait_locked": bool(math.isfinite(slow) and slow < 0.25 * swing)}  # fmt: skip


def tracking_metrics(recs: Mapping, t_change: float, period: float) -> dict[str, float]:
    """The follow test (issue 15): per speed-change run (``recs`` keyed by the pace factor,
    e.g. ``{1.3: rec, 0.7: rec}``) the walker's gait-mean speed against the user's new
    intended speed (its mean from the 4th gait after ``t_change``), from the 4th gait:
    ``speed_tracking_error_up`` / ``_down``, their max ``speed_tracking_error``, and the most
    negative handle force after ``t_change`` (``speed_change_pull_min_N``)."""
    m: dict[str, float] = {}
    worst, pull = -math.inf, math.inf
    for factor, rec in recs.items():
        t = np.asarray(rec["t"], dtype=float)
        after = t >= t_change + 3.0 * period
        target = float(np.mean(np.asarray(rec["user_v_intended"], dtype=float)[after]))
        err = speed_tracking_error(t, rec["base_x"], t_change, target, period, from_gait=4)
        m["speed_tracking_error_" + ("up" if factor > 1.0 else "down")] = err
        worst = max(worst, err)
        f = np.asarray(rec["ctrl_fx_base"], dtype=float)
        ok = (t >= t_change) & np.isfinite(f)
        pull = min(pull, float(np.min(f[ok])) if ok.any() else math.nan)
    m["speed_tracking_error"] = worst
    m["speed_change_pull_min_N"] = pull
    return m
