"""Figs 7, 8, 10 metrics (experiments/walker_dmp/metrics.py) with known answers: effort
reductions of constant pushes, the loop's closed-loop pole, a sine's oscillation, the gait
errors, the phase-sweep statistics."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from wmm_assist.core.errors import ParameterError, RecordingError
from wmm_assist.experiments.walker_dmp import DmpConfig
from wmm_assist.experiments.walker_dmp.metrics import (
    after_start_metrics,
    alt_metrics,
    effort_metrics,
    force_oscillation,
    force_swing,
    gait_metrics,
    loop_analysis,
    loop_margins,
    no_sync_metrics,
    sweep_summary,
)
from wmm_assist.io.recording import Recording


def run_rec(force, speed, distance=3.2, arm=0.0):
    """Walk ``distance`` m at ``speed`` m/s pushing ``force`` N (constant), 100 Hz."""
    t = np.linspace(0.0, distance / speed, int(round(distance / speed / 0.01)) + 1)
    cols = {"t": t, "base_x": speed * t, "base_vx": np.full_like(t, speed),
            "ctrl_fx_base": np.full_like(t, force)}  # fmt: skip
    for i in range(1, 8):
        cols[f"cmd_joint_{i}"] = np.zeros_like(t)
    cols["cmd_joint_1"][3] = arm
    return Recording(cols)


def test_effort_metrics_of_constant_pushes():
    # VAC: 16 N at 0.16 m/s; DMP: 6 N at 0.16 m/s over the same 3.2 m (20 s)
    vac, dmp = run_rec(16.0, 0.16), run_rec(6.0, 0.16, arm=0.02)
    m = effort_metrics(vac, dmp)
    assert m["vac_force_mean_N"] == pytest.approx(16.0)
    assert m["force_reduction"] == pytest.approx(1.0 - 6.0 / 16.0)
    assert m["vac_power_peak_W"] == pytest.approx(16.0 * 0.16)
    assert m["power_peak_reduction"] == pytest.approx(1.0 - 6.0 / 16.0)
    assert m["vac_work_J"] == pytest.approx(16.0 * 3.2)  # F d
    assert m["work_reduction"] == pytest.approx(1.0 - 6.0 / 16.0)
    assert m["distance_ratio"] == pytest.approx(1.0)
    assert m["dmp_duration_s"] == pytest.approx(20.0)
    assert m["arm_rate_max_radps"] == pytest.approx(0.02)


def test_distance_ratio_and_the_informational_variants():
    vac, alt = run_rec(10.0, 0.2, 2.0), run_rec(5.0, 0.2, 2.2)
    m = effort_metrics(vac, alt)
    assert m["distance_ratio"] == pytest.approx(1.1)
    a = alt_metrics(vac, alt)
    assert a["dmp_alt_force_reduction"] == pytest.approx(0.5)
    assert a["dmp_alt_work_reduction"] == pytest.approx(1.0 - 5.0 * 2.2 / (10.0 * 2.0))
    n = no_sync_metrics(vac, alt)
    assert n["distance_ratio_no_sync"] == pytest.approx(1.1)
    assert n["power_peak_reduction_no_sync"] == pytest.approx(0.5)


def test_after_start_peak_power():
    t = np.arange(0.0, 10.0, 0.01)
    v = np.full_like(t, 0.2)
    fx = np.where(t < 2.0, 50.0, 10.0)  # a start-up peak, then a steady push
    vac = Recording(
        {"t": t, "base_x": 0.2 * t, "base_vx": v, "ctrl_fx_base": np.full_like(t, 20.0)}
    )
    dmp = Recording({"t": t, "base_x": 0.2 * t, "base_vx": v, "ctrl_fx_base": fx})
    m = after_start_metrics({"vac": vac, "dmp": dmp}, 4.5)
    assert m["dmp_power_peak_after_start_W"] == pytest.approx(2.0)
    assert m["vac_power_peak_after_start_W"] == pytest.approx(4.0)
    assert m["dmp_power_peak_after_start_reduction"] == pytest.approx(0.5)
    with pytest.raises(RecordingError):
        after_start_metrics({"vac": vac}, 99.0)  # nothing after the start-up


def test_loop_analysis_uses_the_coupled_loop_model():
    # the paper's user is a velocity source: the arm alone, Z_h = k / s + c; the VAC alone
    # (issue 15's model: skills/walker/stability.py, its analytic poles tested there)
    from wmm_assist.skills.walker import stability as stab

    cfg = DmpConfig()
    model = SimpleNamespace(params=SimpleNamespace(alpha_n=4.0, beta_n=1.0, tau=1.0))
    m = loop_analysis(cfg, model)
    k, c = cfg.user.arm_stiffness, cfg.user.arm_damping
    ups, lam = cfg.vac.x.damping0, cfg.vac.x.inertia0
    assert m["loop_user_vac_gain_per_s"] == pytest.approx(k / ups)
    assert m["loop_vac_lag_s"] == pytest.approx(lam / ups)
    assert m["loop_dmp_omega_radps"] == pytest.approx(2.0)
    human = stab.HumanLoopParams(k, c, 1e6, 0.5, 0.0)
    vac = stab.loop_margins_at(human, stab.WalkerLoopParams("vac", lam, ups))
    assert m["loop_vac_phase_margin_deg"] == pytest.approx(vac["phase_margin_deg"])
    assert m["loop_vac_pole_real"] == pytest.approx(vac["pole_real"])
    # the deployed follow walker has the margin, the paper's eq 17 path does not
    assert m["loop_phase_margin_deg"] >= 45.0 > m["loop_paper_phase_margin_deg"]


def test_loop_margins_of_an_integrator_has_90_degrees():
    m = loop_margins([2.0], [1.0, 0.0])  # L = 2 / s: crossover 2 rad/s, PM 90 deg
    assert m["crossover_radps"] == pytest.approx(2.0, rel=1e-3)
    assert m["phase_margin_deg"] == pytest.approx(90.0, abs=1e-6)
    assert math.isnan(m["phase_crossover_radps"]) and m["gain_margin_db"] == math.inf
    assert m["pole_real"] == pytest.approx(-2.0) and m["period_s"] == math.inf


def test_force_oscillation_edges():
    t = np.arange(0.0, 2.0, 0.01)
    short = {"t": t, "ctrl_fx_base": np.sin(t)}
    osc = force_oscillation(short, 2.25)  # shorter than one period: NaN
    assert math.isnan(osc["osc_period_s"]) and math.isnan(osc["osc_amplitude_N"])
    const = {"t": np.arange(0.0, 30.0, 0.01), "ctrl_fx_base": np.full(3000, 7.0)}
    osc = force_oscillation(const, 2.25)  # no oscillation: amplitude 0, no cycle
    assert osc["osc_amplitude_N"] == pytest.approx(0.0, abs=1e-9)
    assert math.isnan(osc["osc_period_s"])
    nan = {"t": t, "ctrl_fx_base": np.full(t.size, np.nan)}
    assert math.isnan(force_oscillation(nan, 2.25)["osc_amplitude_N"])
    for bad in (0.0, -1.0, math.nan, "2 s"):
        with pytest.raises(ParameterError, match="period"):
            force_oscillation(const, bad)


def test_gait_metrics_errors():
    model = SimpleNamespace(t_demo=2.3, m_dot_ave=0.17, periods=np.ones(9), residual=0.01)
    user = SimpleNamespace(gait_period=2.0, mean_speed=0.2)
    m = gait_metrics(model, user)
    assert m["gait_period_error"] == pytest.approx(0.15)
    assert m["gait_speed_error"] == pytest.approx(-0.15)
    assert m["gait_count"] == 9


def test_sweep_summary_statistics():
    runs = [
        {"force_reduction": 0.5, "power_peak_reduction": 0.2, "work_reduction": 0.6,
         "force_reduction_no_sync": 0.1},
        {"force_reduction": 0.7, "power_peak_reduction": 0.4, "work_reduction": 0.8,
         "force_reduction_no_sync": 0.3},
    ]  # fmt: skip
    m = sweep_summary(runs)
    assert m["phase_sweep_count"] == 2.0
    assert m["phase_sweep_force_reduction_min"] == 0.5
    assert m["phase_sweep_force_reduction_max"] == 0.7
    assert m["phase_sweep_work_reduction_mean"] == pytest.approx(0.7)
    assert m["phase_sweep_force_reduction_mean_no_sync"] == pytest.approx(0.2)
    assert "phase_sweep_work_reduction_mean_no_sync" not in m
    assert sweep_summary([]) == {"phase_sweep_count": 0.0}


def test_force_swing():
    s = force_swing({"dmp_force_peak_N": 30.0, "dmp_force_min_N": -10.0,
                     "dmp_force_osc_amplitude_N": 5.0})  # fmt: skip
    assert s["swing_N"] == 40.0 and s["gait_locked"] is True
    s = force_swing({"dmp_force_peak_N": 30.0, "dmp_force_min_N": -10.0})
    assert math.isnan(s["slow_N"]) and s["gait_locked"] is False
