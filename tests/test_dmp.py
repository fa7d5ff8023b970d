"""Discrete DMP (eqs 10-14, 20-22): analytic targets, fit residual, rollouts, movement_primitives."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_assist.core.errors import LearningError, ParameterError
from wmm_assist.learning.dmp.dmp import (
    Dmp,
    DmpParams,
    ForcingTerm,
    default_basis,
    design_matrix,
    forcing_targets,
    gradient,
    phase,
)
from wmm_assist.learning.dmp.transformation import TransformationSystem

T_DEMO = 2.25


def smooth_gait(t):
    """A smooth synthetic gait: mean speed 0.174 m/s plus two harmonics (m)."""
    w = 2 * np.pi / T_DEMO
    return 0.174 * t + 0.08 / w * (1 - np.cos(w * t)) + 0.015 / w * (1 - np.cos(2 * w * t + 0.4))


def test_params_validation_names_parameter():
    with pytest.raises(ParameterError, match="n_basis"):
        DmpParams(n_basis=1)
    with pytest.raises(ParameterError, match="alpha_n"):
        DmpParams(alpha_n=-1.0)
    with pytest.raises(ParameterError, match="phase"):
        DmpParams(phase="linear")
    assert DmpParams.from_dict(DmpParams().to_dict()) == DmpParams()


def test_sigmoid_phase_closed_form_solves_eq19():
    p = DmpParams()
    r = np.linspace(0.0, 4.0, 4001)
    k = phase(r, p, T_DEMO)
    assert k[0] == 1.0
    assert np.all(np.diff(k) < 0)
    assert abs(k[np.searchsorted(r, T_DEMO)] - 0.5) < 1e-4
    # d kappa / dt = (1/delta_t) x the printed right-hand side of eq 19 (times the kappa(0)=1
    # normalisation 1 + exp(-a T))
    a = p.alpha_kappa / p.delta_t
    u = a * (T_DEMO - r)
    rhs = -p.alpha_kappa * np.exp(u) / (1 + np.exp(u)) ** 2
    rhs *= (1 + math.exp(-a * T_DEMO)) / p.delta_t
    num = np.gradient(k, r)
    assert np.max(np.abs(num[1:-1] - rhs[1:-1])) < 1e-3 * np.max(np.abs(rhs))
    pe = DmpParams(phase="exponential", alpha_kappa=2.0)
    np.testing.assert_allclose(phase(r, pe, T_DEMO), np.exp(-2.0 * r))


def test_gradient_matches_numpy():
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0, 3, 40))
    y = np.column_stack([np.sin(t), t**3])
    want = np.gradient(y, t, axis=0, edge_order=2)
    np.testing.assert_allclose(gradient(y, t), want, rtol=1e-12, atol=1e-12)
    tu = np.linspace(0, 3, 40)
    want = np.gradient(y, tu, axis=0, edge_order=2)
    np.testing.assert_allclose(gradient(y, tu), want, rtol=1e-12, atol=1e-12)


def test_forcing_targets_eq20_analytic():
    p = DmpParams(tau=1.3, alpha_n=4.0, beta_n=1.0)
    t = np.linspace(0, 2, 201)
    m = 0.3 * t**2
    f, g = forcing_targets(t, m, p)
    expected = p.tau**2 * 0.6 - p.alpha_n * (p.beta_n * (m[-1] - m) - p.tau * 0.6 * t)
    # second-order finite differences are exact for a parabola
    np.testing.assert_allclose(f[:, 0], expected, atol=1e-9)
    assert g[0] == m[-1]
    f2, _ = forcing_targets(t, m, p, goal=1.0, m_dot=0.6 * t, m_ddot=np.full_like(t, 0.6))
    e2 = p.tau**2 * 0.6 - p.alpha_n * (p.beta_n * (1.0 - m) - p.tau * 0.6 * t)
    np.testing.assert_allclose(f2[:, 0], e2, atol=1e-12)


def test_default_basis_spread_and_overlap():
    p = DmpParams()
    c, w = default_basis(p, T_DEMO)
    np.testing.assert_allclose(c, np.linspace(0, T_DEMO, 12))
    # each Gaussian is worth `overlap` at its neighbour's centre
    np.testing.assert_allclose(np.exp(-((c[1] - c[0]) ** 2) / (2 * w[0] ** 2)), p.overlap)
    pe = DmpParams(phase="exponential", basis_space="phase", alpha_kappa=4.6)
    ce, we = default_basis(pe, 1.0)
    np.testing.assert_allclose(ce, np.exp(-4.6 * np.linspace(0, 1, 12)))
    assert np.all(we > 0)


def test_design_matrix_rows_sum_to_kappa():
    p = DmpParams()
    c, w = default_basis(p, T_DEMO)
    r = np.linspace(0, T_DEMO, 225)
    phi = design_matrix(r, p, T_DEMO, c, w)
    np.testing.assert_allclose(phi.sum(axis=1), phase(r, p, T_DEMO), rtol=1e-12)
    # far outside every Gaussian the normalisation stays finite
    phi_far = design_matrix(np.array([500.0]), p, T_DEMO, c, w)
    assert np.all(np.isfinite(phi_far))


def test_sigmoid_phase_basis_collapses_for_long_gaits():
    p = DmpParams(basis_space="phase")
    with pytest.raises(LearningError, match="basis_space='time'"):
        default_basis(p, 10.0)


def test_fit_reproduces_f_demo():
    """Learned f matches f_demo (eq 20) on a smooth gait: RMS residual < 1 % of f's range."""
    t = np.linspace(0, T_DEMO, 225)
    dmp = Dmp().fit(t, smooth_gait(t))
    f_range = np.ptp(dmp.f_demo_)
    assert dmp.residual_[0] < 0.01 * f_range
    f = dmp.forcing(t)
    err = np.abs(f - dmp.f_demo_)
    assert np.max(err) < 0.05 * f_range  # the worst samples are at the two ends
    assert np.max(err[12:-12]) < 0.025 * f_range


def test_rollout_reproduces_demonstration():
    t = np.linspace(0, T_DEMO, 226)
    y = smooth_gait(t)
    dmp = Dmp().fit(t, y)
    tr, yr, vr = dmp.rollout(dt=0.01)
    assert tr[-1] == pytest.approx(T_DEMO)
    err = np.max(np.abs(yr[:, 0] - np.interp(tr, t, y)))
    assert err < 0.005 * np.ptp(y)
    v = np.gradient(y, t)
    assert np.max(np.abs(vr[:, 0] - np.interp(tr, t, v))) < 0.05 * np.ptp(v) + 1e-3


def test_lwr_solver_and_multiple_dims():
    t = np.linspace(0, T_DEMO, 225)
    y = np.column_stack([smooth_gait(t), 0.05 * np.sin(2 * np.pi * t / T_DEMO)])
    both = Dmp().fit(t, y)
    one = Dmp().fit(t, y[:, 1])
    np.testing.assert_allclose(both.weights_[1], one.weights_[0], rtol=1e-10, atol=1e-10)
    lwr = Dmp(DmpParams(solver="lwr", n_basis=40, overlap=0.3)).fit(t, y[:, 0])
    assert lwr.residual_[0] < 0.1 * np.ptp(lwr.f_demo_)


def test_rank_deficient_fit_is_refused():
    t = np.linspace(0, 1, 30)
    # every Gaussian sits far outside the data and they are identical: singular Gram matrix
    c = np.full(12, 50.0)
    w = np.full(12, 0.1)
    with pytest.raises(LearningError, match="rank deficient"):
        Dmp(DmpParams(), centres=c, widths=w).fit(t, t**2)
    with pytest.raises(LearningError):
        Dmp().fit(t[:5], t[:5])


def _mp_config(n_basis: int, execution_time: float) -> DmpParams:
    """Our DMP in movement_primitives' formulation: tau = execution time, exponential phase
    reaching 0.01 at the end, their alpha/beta, Gaussians in phase overlapping at 0.8."""
    return DmpParams(
        n_basis=n_basis,
        tau=execution_time,
        alpha_n=25.0,
        beta_n=6.25,
        phase="exponential",
        alpha_kappa=-math.log(0.01),
        basis_space="phase",
        overlap=0.8,
    )


def test_agrees_with_movement_primitives():
    from movement_primitives.dmp import DMP

    T, dt = 1.5, 0.01
    t = np.arange(0, T + dt / 2, dt)
    u = t / T
    y = 0.3 * (10 * u**3 - 15 * u**4 + 6 * u**5) + 0.04 * np.sin(2 * np.pi * u) * u
    mp = DMP(n_dims=1, execution_time=T, dt=dt, n_weights_per_dim=10)
    mp.imitate(t, y[:, None])
    t_mp, y_mp = mp.open_loop()
    ours = Dmp(_mp_config(10, T))
    # movement_primitives sets the last velocity and acceleration of the demo to zero
    v = np.gradient(y, t)
    v[-1] = 0.0
    a = np.gradient(v, t)
    a[-1] = 0.0
    ours.fit(t, y, m_dot=v, m_ddot=a)
    np.testing.assert_allclose(ours.centres_, mp.forcing_term.centers, rtol=1e-12)
    np.testing.assert_allclose(1 / (2 * ours.widths_**2), mp.forcing_term.widths, rtol=1e-10)
    np.testing.assert_allclose(ours.weights_, mp.forcing_term.weights_, rtol=1e-6, atol=1e-6)
    tr, yr, _ = ours.rollout(dt=dt, start_velocity=[0.0])
    assert tr.shape == t_mp.shape
    # their RK4 evaluates the phase one step ahead; the rollouts agree within 1.5 % of the range
    assert np.max(np.abs(yr[:, 0] - y_mp[:, 0])) < 0.015 * np.ptp(y)


# --- the forcing term (eq 13) and the transformation system (eqs 10-11) -------------------------


def test_forcing_term_scalar_path_matches_the_batch():
    t = np.linspace(0, T_DEMO, 225)
    for params in (DmpParams(), DmpParams(phase="exponential", basis_space="phase", alpha_kappa=3)):
        dmp = Dmp(params).fit(t, smooth_gait(t))
        term = ForcingTerm(params, dmp.duration_, dmp.centres_, dmp.widths_, dmp.weights_[0])
        s = np.linspace(0.0, 1.5 * T_DEMO, 301)
        f_batch = dmp.forcing(s)[:, 0]
        scale = np.max(np.abs(f_batch))
        pairs = [term.at(float(v)) for v in s]
        np.testing.assert_allclose([f for f, _ in pairs], f_batch, rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(
            [k for _, k in pairs], phase(s, params, dmp.duration_), rtol=1e-14
        )
        assert term.kappa_at(0.7) == term.at(0.7)[1]
        # far outside every Gaussian both paths shift the normalisation and stay finite
        far_batch = float(dmp.forcing([400.0])[0, 0])
        assert math.isfinite(term.at(400.0)[0]) and math.isfinite(far_batch)
        assert term.at(400.0)[0] == pytest.approx(far_batch, rel=1e-9, abs=1e-300)
    with pytest.raises(ParameterError, match="weights.shape"):
        dmp.forcing_term_.at(0.1)  # weights (D, N): batch only


def test_transformation_step_solves_backward_euler():
    ts = TransformationSystem(1.3, 4.0, 1.0)
    rng = np.random.default_rng(0)
    for _ in range(50):
        m, n, g, f = rng.normal(size=4)
        h = float(rng.uniform(1e-4, 0.2))
        m1, n1 = ts.step(h, m, n, g, f)
        # the implicit equations of eqs 10-11 hold at the new state
        assert m1 == pytest.approx(m + h * n1 / ts.tau, abs=1e-13)
        rhs = ts.alpha_n * (ts.beta_n * (g - m1) - n1) + f
        assert n1 == pytest.approx(n + h * rhs / ts.tau, abs=1e-13)
    # arrays of D dimensions step like D floats
    m, n, g, f = rng.normal(size=(4, 3))
    ma, na = ts.step(0.01, m, n, g, f)
    for j in range(3):
        assert (ma[j], na[j]) == ts.step(0.01, m[j], n[j], g[j], f[j])
    # at rest at the attractor with no forcing nothing moves, whatever the step
    assert ts.step(5.0, 0.3, 0.0, 0.3, 0.0) == (0.3, 0.0)
    with pytest.raises(ParameterError, match="alpha_n"):
        TransformationSystem(1.0, 0.0, 1.0)


def test_transformation_step_converges_to_the_analytic_solution():
    """Critically damped (alpha_n = 4, beta_n = 1, tau = 1): m - g = (x0 + (v0 + 2 x0) t) e^-2t;
    backward Euler is first order: halving the step halves the error."""
    ts = TransformationSystem(1.0, 4.0, 1.0)
    x0, v0, t_end = 0.2, -0.5, 1.5
    exact = (x0 + (v0 + 2 * x0) * t_end) * math.exp(-2 * t_end)
    errors = []
    for steps in (100, 200, 400, 800):
        m, n = x0, v0
        for _ in range(steps):
            m, n = ts.step(t_end / steps, m, n, 0.0, 0.0)
        errors.append(abs(m - exact))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(np.abs(ratios - 2.0) < 0.05)
    assert errors[-1] < 1e-4


def test_rollout_is_the_transformation_system_driven_by_the_forcing_term():
    t = np.linspace(0, T_DEMO, 226)
    dmp = Dmp().fit(t, smooth_gait(t))
    dt, sub = 0.01, 3
    tr, yr, vr = dmp.rollout(dt=dt, substeps=sub)
    ts = TransformationSystem(1.0, 4.0, 1.0)
    h = dt / sub
    m, n = dmp.start_.copy(), dmp.start_velocity_.copy()
    fs = dmp.forcing(np.arange((tr.size - 1) * sub) * h)
    for k in range((tr.size - 1) * sub):
        m, n = ts.step(h, m, n, dmp.goal_, fs[k])
        if (k + 1) % sub == 0:
            i = (k + 1) // sub
            assert np.array_equal(yr[i], m) and np.array_equal(vr[i], n)
