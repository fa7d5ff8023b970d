"""Metrics of Figs 7, 8, 10 (pure): effort of the personalisation runs, the learned gait, the
linearised loop and the slow force oscillation. No simulation, no file IO.

Effort (:func:`~..walker_metrics.effort`): traction force ``f_x`` (F/T sensor, base frame),
power ``p = f_x v_x``, work ``int p dt``; reductions are ``1 - DMP / VAC``.

Loop analysis (:func:`loop_analysis`): the linearised loop user force -> VAC ``xdot_f`` ->
attractor ``g`` (eq 17, an integrator) -> DMP spring -> walker -> user's arm spring-damper,
``L(s) = ((k + c s) / Upsilon_0) / (s (tau_a s + 1)) * omega^2 / (s^2 + 2 zeta omega s + omega^2)``,
its margins and dominant closed-loop pole.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy import signal

from ...core.errors import ParameterError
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


def loop_analysis(config: DmpConfig, model) -> dict[str, float]:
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
