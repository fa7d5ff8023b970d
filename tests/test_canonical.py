"""Canonical systems of the DMP (eqs 12 and 19): closed forms against the printed ODEs."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import cumulative_trapezoid, solve_ivp

from wmm_assist.core.errors import ParameterError
from wmm_assist.learning.dmp.canonical import (
    PHASES,
    ExponentialPhase,
    SigmoidPhase,
    canonical_system,
)
from wmm_assist.learning.dmp.dmp import DmpParams, phase

T = 2.25  # demonstration duration in phase time (s)


def eq19_printed_rhs(r, alpha_kappa, delta_t, duration):
    """The right-hand side of eq 19 as printed, at tau = 1 (t = r)."""
    u = (alpha_kappa / delta_t) * (duration - r)
    return -alpha_kappa * np.exp(u) / (1.0 + np.exp(u)) ** 2


# --- eq 12 ------------------------------------------------------------------------------------


def test_exponential_is_the_analytic_solution_of_eq12():
    tau, alpha = 1.7, 2.0
    cs = ExponentialPhase(alpha)
    s = np.linspace(0.0, 3.0, 61)
    # tau kappa_dot = -alpha kappa, kappa(0) = 1, integrated by scipy in real time s
    sol = solve_ivp(lambda _, k: -alpha * k / tau, (0.0, 3.0), [1.0], t_eval=s, rtol=1e-11,
                    atol=1e-13)  # fmt: skip
    np.testing.assert_allclose(cs.kappa(s / tau), sol.y[0], rtol=1e-8)
    np.testing.assert_allclose(cs.kappa(s / tau), np.exp(-alpha * s / tau), rtol=1e-15)
    assert cs.kappa(0.0) == 1.0 and cs.at(0.0) == 1.0


def test_exponential_rate_is_its_derivative():
    cs = ExponentialPhase(3.0)
    r = np.linspace(0.0, 2.0, 2001)
    np.testing.assert_allclose(cs.rate(r), -3.0 * cs.kappa(r), rtol=1e-15)
    num = np.gradient(cs.kappa(r), r, edge_order=2)
    np.testing.assert_allclose(num, cs.rate(r), rtol=2e-5)


# --- eq 19 ------------------------------------------------------------------------------------


def test_sigmoid_starts_at_one_as_the_paper_asks():
    for alpha, dt, dur in ((0.05, 0.01, T), (0.05, 0.01, 0.4), (0.2, 0.002, 8.0)):
        cs = SigmoidPhase(alpha, dt, dur)
        assert cs.kappa(0.0) == 1.0
        assert cs.at(0.0) == 1.0
        assert cs.kappa(np.zeros(3)).tolist() == [1.0, 1.0, 1.0]


def test_sigmoid_decreases_monotonically_to_zero():
    cs = SigmoidPhase(0.05, 0.01, T)
    r = np.linspace(0.0, T + 4.0, 8001)
    k = cs.kappa(r)
    assert np.all(np.diff(k) < 0.0)
    assert np.all(cs.rate(r) < 0.0)
    # centred on T: kappa(T) = c / 2, and it is gone a few 1/a after T
    assert cs.at(T) == pytest.approx(0.5 * cs.norm, rel=1e-15)
    assert k[-1] < 1e-8
    # far past T: no overflow, kappa -> 0 and the rate -> 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        far = cs.kappa(np.array([1e3, 1e6]))
        rate_far = cs.rate(np.array([1e3, 1e6]))
        assert cs.at(1e6) == far[1]
    assert np.all((far >= 0.0) & (far < 1e-300)) and np.all(np.abs(rate_far) < 1e-300)


def test_sigmoid_integrates_its_own_rate():
    cs = SigmoidPhase(0.05, 0.01, T)
    r = np.linspace(0.0, 2.0 * T, 9001)
    k = cs.kappa(r)
    rate = cs.rate(r)
    # finite differences of kappa give the rate ...
    num = np.gradient(k, r, edge_order=2)
    assert np.max(np.abs(num - rate)) < 1e-5 * np.max(np.abs(rate))
    # ... and integrating the rate from kappa(0) = 1 gives kappa back
    integral = 1.0 + cumulative_trapezoid(rate, r, initial=0.0)
    assert np.max(np.abs(integral - k)) < 1e-6


def test_sigmoid_rate_is_eq19_per_sample():
    """The rate is c / delta_t times eq 19's printed right-hand side (tau = 1), and solving that
    ODE from the paper's kappa(0) = 1 (scipy) gives the closed form."""
    alpha, dt = 0.05, 0.01
    cs = SigmoidPhase(alpha, dt, T)
    r = np.linspace(0.0, 2.0 * T, 901)
    printed = eq19_printed_rhs(r, alpha, dt, T)
    np.testing.assert_allclose(cs.rate(r), cs.norm / dt * printed, rtol=1e-12, atol=1e-300)

    def ode(t, k):
        return cs.norm / dt * eq19_printed_rhs(t, alpha, dt, T)

    sol = solve_ivp(ode, (0.0, 2.0 * T), [1.0], t_eval=r, rtol=1e-11, atol=1e-13, max_step=0.01)
    np.testing.assert_allclose(sol.y[0], cs.kappa(r), atol=1e-9)


def test_sigmoid_time_scaling():
    """In real time s with temporal scaling tau the phase is kappa(s / tau): tau kappa_dot is the
    rate at r = s / tau."""
    cs = SigmoidPhase(0.05, 0.01, T)
    tau = 1.6
    s = np.linspace(0.0, 2 * T * tau, 4001)
    k = cs.kappa(s / tau)
    tau_kdot = tau * np.gradient(k, s, edge_order=2)
    rate = cs.rate(s / tau)
    assert np.max(np.abs(tau_kdot - rate)) < 1e-5 * np.max(np.abs(rate))


@settings(max_examples=80, deadline=None)
@given(
    alpha=st.floats(1e-3, 1.0),
    dt=st.floats(1e-3, 0.1),
    dur=st.floats(0.1, 20.0),
    r=st.floats(0.0, 100.0),
)
def test_sigmoid_properties(alpha, dt, dur, r):
    cs = SigmoidPhase(alpha, dt, dur)
    assert cs.at(0.0) == 1.0
    k = cs.at(r)
    assert 0.0 <= k <= 1.0
    assert k == pytest.approx(float(cs.kappa(r)), rel=1e-14, abs=1e-300)
    assert cs.at(r + 0.5) <= k
    assert float(cs.rate(r)) <= 0.0


# --- both -------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", PHASES)
def test_scalar_and_array_paths_agree(kind):
    cs = canonical_system(kind, 0.05 if kind == "sigmoid" else 1.3, 0.01, T)
    r = np.linspace(0.0, 3 * T, 999)
    scalar = np.array([cs.at(float(v)) for v in r])
    np.testing.assert_allclose(scalar, cs.kappa(r), rtol=1e-14, atol=0.0)
    assert cs.kind == kind


def test_dmp_phase_is_the_canonical_system():
    for p in (DmpParams(), DmpParams(phase="exponential", alpha_kappa=2.0)):
        r = np.linspace(0.0, 5.0, 500)
        want = canonical_system(p.phase, p.alpha_kappa, p.delta_t, T).kappa(r)
        np.testing.assert_array_equal(phase(r, p, T), want)


def test_validation_names_the_parameter():
    with pytest.raises(ParameterError, match="phase"):
        canonical_system("linear", 0.05, 0.01, T)
    with pytest.raises(ParameterError, match="alpha_kappa"):
        ExponentialPhase(-1.0)
    with pytest.raises(ParameterError, match="duration"):
        SigmoidPhase(0.05, 0.01, 0.0)
    with pytest.raises(ParameterError, match="delta_t"):
        SigmoidPhase(0.05, math.nan, T)
