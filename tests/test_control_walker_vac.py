"""Walker variable admittance (eqs 4-5): exact updates, steady state, vertical-coupling properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from wmm_assist.control import CouplingAxis, VacAxis, WalkerVac, WalkerVacParams
from wmm_assist.core.errors import ParameterError
from wmm_assist.safety import AXIA80_WALKER_RANGE

DT = 0.01


def run(ctrl, wrenches, dt=DT):
    return np.array([ctrl.step(dt, w) for w in wrenches])


@pytest.mark.parametrize("fx", [-400.0, -60.0, -20.0, 0.0, 5.0, 25.0, 49.0, 80.0, 500.0])
def test_steady_speed_is_force_over_damping(fx):
    ctrl = WalkerVac()
    for _ in range(4000):  # 40 s = 80 time constants
        v = ctrl.step(DT, (fx, 0.0, 0.0, 0.0))
    ups = max(150.0 - 2.0 * min(abs(fx), 50.0), 30.0)
    assert v[0] == pytest.approx(fx / ups, abs=1e-12)
    assert v[0] == pytest.approx(WalkerVacParams().x.steady_velocity(fx), abs=1e-12)


@pytest.mark.parametrize("tz", [-20.0, -3.0, 4.0, 20.0])
def test_yaw_steady_speed(tz):
    ctrl = WalkerVac()
    for _ in range(4000):
        v = ctrl.step(DT, (0.0, 0.0, -300.0, tz))
    assert v[2] == pytest.approx(tz / (10.0 - 0.2 * abs(tz)), abs=1e-12)


def test_step_response_is_exact_first_order():
    ctrl = WalkerVac()
    f = 30.0
    v = run(ctrl, [(f, -f, 0.0, 0.0)] * 300)
    t = DT * np.arange(1, 301)
    ref = f / (150.0 - 2.0 * f) * (1.0 - np.exp(-t / 0.5))
    np.testing.assert_allclose(v[:, 0], ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v[:, 1], -ref, rtol=0, atol=1e-12)


def test_variable_parameters_match_ode_integration():
    """Lambda(f) u' + Upsilon(f) u = f with f held per period, integrated independently."""
    rng = np.random.default_rng(7)
    axis = VacAxis(inertia0=75.0, damping0=150.0, gain=2.0, force_work=50.0)
    params = WalkerVacParams(x=axis, vertical_coupling=False)
    ctrl = WalkerVac(params)
    forces = rng.uniform(-70.0, 70.0, size=40)
    u = 0.0
    for f in forces:
        lam, ups = axis.inertia(f), axis.damping(f)
        sol = solve_ivp(
            lambda _t, y, f=f, lam=lam, ups=ups: (f - ups * y) / lam,
            (0, 0.05),
            [u],
            rtol=1e-12,
            atol=1e-14,
        )
        u = float(sol.y[0, -1])
        assert ctrl.step(0.05, (f, 0.0, 0.0, 0.0))[0] == pytest.approx(u, abs=1e-10)


@given(f=st.floats(-1000.0, 1000.0))
def test_time_constant_is_constant_and_damping_positive(f):
    for axis in (WalkerVacParams().x, WalkerVacParams().yaw):
        assert axis.inertia(f) / axis.damping(f) == pytest.approx(axis.time_constant, rel=1e-12)
        assert axis.damping(f) >= axis.damping_min > 0.0


def test_coupling_steady_state_reduces_speed_by_load_over_damping():
    ctrl = WalkerVac()
    fx, load = 30.0, 10.0
    for _ in range(4000):
        v = ctrl.step(DT, (fx, -fx, -load, 0.0))
    u = fx / (150.0 - 2.0 * fx)
    assert v[0] == pytest.approx(u - load / 200.0, abs=1e-12)
    assert v[1] == pytest.approx(-(u - load / 200.0), abs=1e-12)
    # a heavy lean stops the walker but does not reverse it
    for _ in range(4000):
        v = ctrl.step(DT, (fx, -fx, -400.0, 0.0))
    assert v[:2] == (0.0, 0.0)


def test_leaning_slows_and_upward_pull_does_nothing_by_default():
    base = run(WalkerVac(), [(20.0, 5.0, 0.0, 0.0)] * 200)
    lean = run(WalkerVac(), [(20.0, 5.0, -40.0, 0.0)] * 200)
    pull = run(WalkerVac(), [(20.0, 5.0, +40.0, 0.0)] * 200)
    assert np.all(lean[1:, :2] < base[1:, :2])
    np.testing.assert_array_equal(pull, base)
    mag = run(WalkerVac(WalkerVacParams(load="magnitude")), [(20.0, 5.0, +40.0, 0.0)] * 200)
    np.testing.assert_allclose(mag, lean, atol=0)


def test_conventional_ignores_vertical_force():
    wr = [(20.0, 5.0, fz, 1.0) for fz in np.linspace(-300.0, 0.0, 200)]
    conv = run(WalkerVac(WalkerVacParams.conventional()), wr)
    none = run(WalkerVac(WalkerVacParams.conventional()), [(20.0, 5.0, 0.0, 1.0)] * 200)
    np.testing.assert_array_equal(conv, none)


def test_learning_phase_preset():
    p = WalkerVacParams.learning_phase()
    assert (p.x.inertia0, p.x.damping0, p.x.gain, p.vertical_coupling) == (40.0, 80.0, 0.0, False)
    ctrl = WalkerVac(p)
    for _ in range(4000):
        v = ctrl.step(DT, (20.0, -8.0, -200.0, 0.0))
    assert v[0] == pytest.approx(20.0 / 80.0, abs=1e-12)
    assert v[1] == pytest.approx(-8.0 / 80.0, abs=1e-12)


wrench_seq = st.lists(
    st.tuples(
        st.floats(-500.0, 500.0),
        st.floats(-500.0, 500.0),
        st.floats(-900.0, 900.0),
        st.floats(-20.0, 20.0),
    ),
    min_size=1,
    max_size=60,
)


@settings(max_examples=150, deadline=None)
@given(seq=wrench_seq, dt=st.sampled_from([0.001, 0.01, 0.05]))
def test_coupling_never_reverses_and_never_speeds_up(seq, dt):
    coupled = WalkerVac()
    plain = WalkerVac(WalkerVacParams.conventional())
    for w in seq:
        vc = coupled.step(dt, w)
        vu = plain.step(dt, w)
        assert all(math.isfinite(x) for x in vc)
        assert coupled.uncoupled_velocity == vu
        assert vc[2] == vu[2]
        for j in range(2):
            assert abs(vc[j]) <= abs(vu[j])
            assert vc[j] == 0.0 or math.copysign(1.0, vc[j]) == math.copysign(1.0, vu[j])


@settings(max_examples=150, deadline=None)
@given(
    data=st.lists(
        st.tuples(
            st.floats(-500.0, 500.0),
            st.floats(-500.0, 500.0),
            st.floats(0.0, 450.0),
            st.floats(0.0, 450.0),
        ),
        min_size=1,
        max_size=60,
    ),
    mode=st.sampled_from(["downward", "magnitude"]),
    upward=st.booleans(),
)
def test_larger_vertical_load_never_gives_higher_speed(data, mode, upward):
    """Two f_z sequences ordered pointwise by |f_z|, same horizontal forces."""
    if upward and mode == "downward":
        upward = False  # upward pulls are not a load in this mode; covered elsewhere
    sgn = 1.0 if upward else -1.0
    params = WalkerVacParams(load=mode)
    lo, hi = WalkerVac(params), WalkerVac(params)
    for fx, fy, a, b in data:
        small, large = min(a, b), max(a, b)
        v1 = lo.step(DT, (fx, fy, sgn * small, 0.0))
        v2 = hi.step(DT, (fx, fy, sgn * large, 0.0))
        assert math.hypot(v2[0], v2[1]) <= math.hypot(v1[0], v1[1])
        for j in range(2):
            assert abs(v2[j]) <= abs(v1[j])
            assert v2[j] == 0.0 or math.copysign(1.0, v2[j]) == math.copysign(1.0, v1[j])


@settings(max_examples=60, deadline=None)
@given(seq=wrench_seq)
def test_outputs_finite_over_the_whole_sensor_range(seq):
    ctrl = WalkerVac()
    for w in seq:
        for wi, r in zip(w, AXIA80_WALKER_RANGE, strict=True):
            assert abs(wi) <= r
        v = ctrl.step(DT, w)
        assert all(math.isfinite(x) for x in v)
        # |v| never exceeds the largest steady speed the sensor range allows
        assert abs(v[0]) <= 500.0 / 50.0 + 1e-12


def test_reset_zeroes_everything():
    ctrl = WalkerVac()
    a = ctrl.step(DT, (10.0, 2.0, -50.0, 1.0))
    for _ in range(20):
        ctrl.step(DT, (40.0, 2.0, -80.0, 3.0))
    ctrl.reset()
    assert ctrl.velocity == (0.0, 0.0, 0.0) and ctrl.coupling_speed == (0.0, 0.0)
    assert ctrl.step(DT, (10.0, 2.0, -50.0, 1.0)) == a


def test_bad_inputs_raise():
    ctrl = WalkerVac()
    with pytest.raises(ParameterError, match="wrench"):
        ctrl.step(DT, (1.0, 2.0, 3.0))
    with pytest.raises(ParameterError, match="finite"):
        ctrl.step(DT, (1.0, math.nan, 3.0, 0.0))
    with pytest.raises(ParameterError, match="dt"):
        ctrl.step(0.0, (1.0, 0.0, 0.0, 0.0))
    assert ctrl.velocity == (0.0, 0.0, 0.0)


def test_gain_that_reaches_the_floor_is_a_configuration_error():
    with pytest.raises(ParameterError) as info:
        VacAxis(inertia0=75.0, damping0=150.0, gain=3.0, force_work=50.0)
    msg = str(info.value)
    assert info.value.name == "VacAxis.gain"
    assert "3.0" in msg and "[0, 2.4]" in msg and "damping_min = 30" in msg
    # at the floor exactly is allowed
    VacAxis(inertia0=75.0, damping0=150.0, gain=2.4, force_work=50.0)
    with pytest.raises(ParameterError, match="VacAxis.gain"):
        VacAxis(inertia0=75.0, damping0=150.0, gain=2.0, force_work=50.0, damping_min=60.0)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(inertia0=0.0, damping0=150.0), "VacAxis.inertia0"),
        (dict(inertia0=-75.0, damping0=150.0), "VacAxis.inertia0"),
        (dict(inertia0=75.0, damping0=0.0), "VacAxis.damping0"),
        (dict(inertia0=75.0, damping0=150.0, gain=-1.0), "VacAxis.gain"),
        (dict(inertia0=75.0, damping0=150.0, force_work=0.0), "VacAxis.force_work"),
        (dict(inertia0=75.0, damping0=150.0, damping_min=200.0), "VacAxis.damping_min"),
        (dict(inertia0=75.0, damping0=150.0, damping_min=-1.0), "VacAxis.damping_min"),
    ],
)
def test_axis_parameter_errors(kwargs, name):
    with pytest.raises(ParameterError) as info:
        VacAxis(**kwargs)
    assert info.value.name == name
    assert name in str(info.value) and "expected" in str(info.value)


def test_other_parameter_errors():
    with pytest.raises(ParameterError, match="CouplingAxis.damping"):
        CouplingAxis(inertia=100.0, damping=-200.0)
    with pytest.raises(ParameterError, match="CouplingAxis.inertia"):
        CouplingAxis(inertia=0.0)
    with pytest.raises(ParameterError, match="WalkerVacParams.load"):
        WalkerVacParams(load="up")
    with pytest.raises(ParameterError, match="WalkerVacParams.x"):
        WalkerVacParams(x=(75.0, 150.0))
    with pytest.raises(ParameterError, match="params"):
        WalkerVac(params="paper")
