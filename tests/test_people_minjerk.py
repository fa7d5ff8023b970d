"""Minimum-jerk helper: boundary conditions, analytic values, finite differences."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import ParameterError
from wmm_assist.sim.people.minjerk import min_jerk_unit, minimum_jerk

reals = st.floats(-5.0, 5.0, allow_nan=False)
durations = st.floats(0.1, 20.0, allow_nan=False)


@given(a=reals, b=reals, T=durations)
def test_boundary_conditions(a, b, T):
    pos, vel, acc = minimum_jerk(np.array([-1.0, 0.0, T, T + 3.0]), T, a, b)
    np.testing.assert_allclose(pos, [a, a, b, b], atol=1e-12)
    np.testing.assert_allclose(vel, 0.0, atol=1e-12)
    np.testing.assert_allclose(acc, 0.0, atol=1e-12)


def test_analytic_values():
    a, b, T = 0.2, 1.8, 4.0
    pos, vel, acc = minimum_jerk(T / 2, T, a, b)
    assert pos == pytest.approx(1.0)
    assert vel == pytest.approx(15.0 / 8.0 * (b - a) / T)
    assert acc == pytest.approx(0.0, abs=1e-12)
    # the acceleration peaks at s = 1/2 - 1/(2 sqrt 3) with 10/sqrt(3) (b - a)/T^2
    s_peak = 0.5 - 0.5 / np.sqrt(3.0)
    _, _, acc_peak = minimum_jerk(s_peak * T, T, a, b)
    assert acc_peak == pytest.approx(10.0 / np.sqrt(3.0) * (b - a) / T**2)
    grid = np.linspace(0, T, 2001)
    assert np.max(minimum_jerk(grid, T, a, b).acceleration) <= acc_peak + 1e-12


def test_matches_quintic_from_boundary_conditions():
    """Solve the 6 boundary conditions for a quintic independently and compare."""
    a, b, T = -0.3, 0.7, 2.5
    rows = []
    for tt in (0.0, T):
        rows.append([tt**k for k in range(6)])
        rows.append([k * tt ** (k - 1) if k >= 1 else 0.0 for k in range(6)])
        rows.append([k * (k - 1) * tt ** (k - 2) if k >= 2 else 0.0 for k in range(6)])
    coef = np.linalg.solve(np.array(rows), np.array([a, 0, 0, b, 0, 0]))
    t = np.linspace(0, T, 37)
    poly = np.polynomial.Polynomial(coef)
    got = minimum_jerk(t, T, a, b)
    np.testing.assert_allclose(got.position, poly(t), atol=1e-12)
    np.testing.assert_allclose(got.velocity, poly.deriv(1)(t), atol=1e-11)
    np.testing.assert_allclose(got.acceleration, poly.deriv(2)(t), atol=1e-10)


@settings(max_examples=50)
@given(a=reals, b=reals, T=durations, s=st.floats(0.02, 0.98))
def test_finite_differences(a, b, T, s):
    h = 1e-6 * T
    t = s * T
    p_lo, v_lo, _ = minimum_jerk(t - h, T, a, b)
    p_hi, v_hi, _ = minimum_jerk(t + h, T, a, b)
    _, v, acc = minimum_jerk(t, T, a, b)
    scale = abs(b - a) + 1e-9
    assert (p_hi - p_lo) / (2 * h) == pytest.approx(v, abs=1e-5 * scale / T)
    assert (v_hi - v_lo) / (2 * h) == pytest.approx(acc, abs=1e-5 * scale / T**2)


def test_vector_shapes_and_unit_profile():
    t = np.linspace(0, 3, 7)
    out = minimum_jerk(t, 3.0, np.zeros(3), np.array([0.9, -1.35, 0.16]))
    assert out.position.shape == (7, 3)
    np.testing.assert_allclose(out.position[-1], [0.9, -1.35, 0.16])
    sig, ds, dds = min_jerk_unit(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(sig, [0, 0.5, 1])
    np.testing.assert_allclose(ds, [0, 1.875, 0])
    np.testing.assert_allclose(dds, [0, 0, 0], atol=1e-12)


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ParameterError, match="duration"):
        minimum_jerk(0.5, 0.0)
    with pytest.raises(ParameterError, match="goal.shape"):
        minimum_jerk(0.5, 1.0, np.zeros(3), np.zeros(2))
    with pytest.raises(ParameterError, match="^t "):
        minimum_jerk(np.nan, 1.0)
