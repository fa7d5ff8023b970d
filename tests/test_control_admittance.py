"""Classical admittance (eq 3): exact ZOH step responses, agreement with scipy, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.signal import cont2discrete

from wmm_assist.control import Admittance, AdmittanceParams, zoh_matrices
from wmm_assist.core.errors import ParameterError


def analytic_step(lam, ups, gam, force, t):
    """Velocity and displacement of lam p'' + ups p' + gam p = force, zero initial state."""
    t = np.asarray(t, dtype=float)
    if gam == 0.0:
        tau = lam / ups
        v = force / ups * (1.0 - np.exp(-t / tau))
        p = force / ups * (t - tau * (1.0 - np.exp(-t / tau)))
        return v, p
    wn = math.sqrt(gam / lam)
    zeta = ups / (2.0 * math.sqrt(gam * lam))
    if zeta < 1.0:
        wd = wn * math.sqrt(1.0 - zeta**2)
        env = np.exp(-zeta * wn * t)
        v = force / (lam * wd) * env * np.sin(wd * t)
        p = force / gam * (1.0 - env * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t)))
    elif zeta == 1.0:
        v = force / lam * t * np.exp(-wn * t)
        p = force / gam * (1.0 - (1.0 + wn * t) * np.exp(-wn * t))
    else:
        s = wn * math.sqrt(zeta**2 - 1.0)
        p1, p2 = -zeta * wn + s, -zeta * wn - s
        v = force / (lam * (p1 - p2)) * (np.exp(p1 * t) - np.exp(p2 * t))
        p = force / gam * (1.0 + (p2 * np.exp(p1 * t) - p1 * np.exp(p2 * t)) / (p1 - p2))
    return v, p


CASES = {
    "underdamped": (2.0, 1.0, 8.0),
    "critical": (1.0, 4.0, 4.0),
    "overdamped": (1.0, 5.0, 4.0),
    "gamma0": (100.0, 200.0, 0.0),
}


@pytest.mark.parametrize("case", list(CASES))
def test_step_response_matches_analytic(case):
    lam, ups, gam = CASES[case]
    ctrl = Admittance(AdmittanceParams((lam,), (ups,), (gam,)))
    dt, force, n = 0.01, 3.0, 800
    v = np.array([ctrl.step(dt, (force,))[0] for _ in range(n)])
    t = dt * np.arange(1, n + 1)
    v_ref, p_ref = analytic_step(lam, ups, gam, force, t)
    np.testing.assert_allclose(v, v_ref, rtol=0, atol=1e-9)
    assert ctrl.displacement[0] == pytest.approx(p_ref[-1], abs=1e-9)
    if case == "underdamped":
        assert v.min() < 0.0  # the spring pulls back: the velocity changes sign
    if case == "gamma0":
        assert v[-1] == pytest.approx(force / ups, rel=1e-6)  # e^-16 from steady state


def test_demonstration_axes_are_independent():
    ctrl = Admittance(AdmittanceParams.demonstration())
    f = (10.0, -5.0, 20.0)
    dt, n = 0.005, 400
    for _ in range(n):
        out = ctrl.step(dt, f)
    t = dt * n
    for i, (lam, ups) in enumerate([(100, 200), (100, 200), (200, 400)]):
        assert out[i] == pytest.approx(f[i] / ups * (1 - math.exp(-ups / lam * t)), abs=1e-12)


def test_changing_dt_uses_the_right_discretisation():
    lam, ups, gam = CASES["underdamped"]
    ctrl = Admittance(AdmittanceParams((lam,), (ups,), (gam,)))
    t = 0.0
    for dt in [0.01] * 50 + [0.03] * 20 + [0.002] * 100 + [0.01] * 7:
        v = ctrl.step(dt, (2.0,))[0]
        t += dt
    assert v == pytest.approx(float(analytic_step(lam, ups, gam, 2.0, t)[0]), abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    lam=st.floats(0.1, 200.0),
    ups=st.floats(0.1, 400.0),
    gam=st.one_of(st.just(0.0), st.floats(0.0, 500.0)),
    dt=st.floats(1e-4, 0.1),
)
def test_zoh_agrees_with_scipy_cont2discrete(lam, ups, gam, dt):
    ad, bd = zoh_matrices(AdmittanceParams((lam,), (ups,), (gam,)), dt)
    a = np.array([[0.0, 1.0], [-gam / lam, -ups / lam]])
    b = np.array([[0.0], [1.0 / lam]])
    a_d, b_d, *_ = cont2discrete((a, b, np.eye(2), np.zeros((2, 1))), dt, method="zoh")
    np.testing.assert_allclose(ad[0], a_d, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(bd[0], b_d[:, 0], rtol=1e-9, atol=1e-14)


def test_random_force_sequence_matches_ode_integration():
    rng = np.random.default_rng(3)
    params = AdmittanceParams((2.0, 1.0), (3.0, 0.5), (5.0, 0.0))
    ctrl = Admittance(params)
    dt, n = 0.02, 60
    forces = rng.normal(0.0, 10.0, size=(n, 2))
    out = np.array([ctrl.step(dt, f) for f in forces])
    lam, ups, gam = map(np.asarray, (params.inertia, params.damping, params.stiffness))
    state = np.zeros(4)
    for k in range(n):
        f = forces[k]

        def rhs(_t, y, f=f):
            p, v = y[:2], y[2:]
            return np.concatenate([v, (f - ups * v - gam * p) / lam])

        state = solve_ivp(rhs, (0, dt), state, rtol=1e-12, atol=1e-13).y[:, -1]
        np.testing.assert_allclose(out[k], state[2:], atol=1e-8)


def test_reset_and_numpy_input():
    ctrl = Admittance(AdmittanceParams.demonstration())
    a = ctrl.step(0.01, np.array([1.0, 2.0, 3.0]))
    ctrl.step(0.01, (5.0, 5.0, 5.0))
    ctrl.reset()
    assert ctrl.velocity == (0.0, 0.0, 0.0) and ctrl.displacement == (0.0, 0.0, 0.0)
    assert ctrl.step(0.01, (1.0, 2.0, 3.0)) == a


def test_non_finite_force_raises_and_keeps_state():
    ctrl = Admittance(AdmittanceParams.demonstration())
    ctrl.step(0.01, (1.0, 1.0, 1.0))
    before = ctrl.velocity
    for bad in [(math.nan, 0.0, 0.0), (0.0, math.inf, 0.0)]:
        with pytest.raises(ParameterError, match="force"):
            ctrl.step(0.01, bad)
    assert ctrl.velocity == before
    with pytest.raises(ParameterError, match="len"):
        ctrl.step(0.01, (1.0, 2.0))


@pytest.mark.parametrize("dt", [0.0, -0.01, math.nan, math.inf])
def test_bad_dt_raises(dt):
    ctrl = Admittance(AdmittanceParams.demonstration())
    with pytest.raises(ParameterError, match="dt"):
        ctrl.step(dt, (1.0, 1.0, 1.0))


@pytest.mark.parametrize(
    "kwargs, name, value",
    [
        (dict(inertia=(1.0, -2.0), damping=(1.0, 1.0)), "inertia[1]", "-2.0"),
        (dict(inertia=(1.0, 0.0), damping=(1.0, 1.0)), "inertia[1]", "0.0"),
        (dict(inertia=(1.0,), damping=(0.0,)), "damping[0]", "0.0"),
        (dict(inertia=(1.0,), damping=(-3.0,)), "damping[0]", "-3.0"),
        (dict(inertia=(1.0,), damping=(1.0,), stiffness=(-1.0,)), "stiffness[0]", "-1.0"),
        (dict(inertia=(1.0,), damping=(math.nan,)), "damping[0]", "nan"),
    ],
)
def test_parameter_errors_name_parameter_value_and_range(kwargs, name, value):
    with pytest.raises(ParameterError) as info:
        AdmittanceParams(**kwargs)
    msg = str(info.value)
    assert info.value.name == name
    assert name in msg and value in msg and "expected" in msg


def test_shape_errors_and_diagonal_matrices():
    with pytest.raises(ParameterError, match="damping.shape"):
        AdmittanceParams((1.0, 2.0), (1.0,))
    with pytest.raises(ParameterError, match="diagonal"):
        AdmittanceParams([[1.0, 0.1], [0.0, 1.0]], (1.0, 1.0))
    p = AdmittanceParams(np.diag([100.0, 100.0, 200.0]), np.diag([200.0, 200.0, 400.0]))
    assert p == AdmittanceParams.demonstration()
    assert p.stiffness == (0.0, 0.0, 0.0)
    with pytest.raises(ParameterError):
        AdmittanceParams((), ())
    lp = AdmittanceParams.walker_learning()
    assert lp.inertia == (40.0, 40.0) and lp.damping == (80.0, 80.0)
