"""Cooperative DMP controller (eqs 15-19, Algorithm 2): rest, cloning, emergency, numerics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import ParameterError
from wmm_assist.learning.dmp.cooperative import CoopDmpParams, CooperativeDmp
from wmm_assist.learning.dmp.gait import learn_gait, segment_gaits

T = 2.25
DT = 0.01


def v_demo(t):
    return 0.174 + 0.08 * np.sin(2 * np.pi * t / T) + 0.03 * np.sin(4 * np.pi * t / T + 0.5)


def x_demo(t):
    w = 2 * np.pi / T
    return (
        0.174 * t
        + 0.08 / w * (1 - np.cos(w * t))
        + 0.03 / (2 * w) * (math.cos(0.5) - np.cos(2 * w * t + 0.5))
    )


@pytest.fixture(scope="module")
def model():
    t = np.arange(0, 20, DT)
    return learn_gait({"t": t, "x": x_demo(t), "x_dot": v_demo(t)})


def run(ctrl, n, xdot_f=0.0, f_x=0.0, f_z=-10.0):
    return [ctrl.step(DT, xdot_f, f_x, f_z) for _ in range(n)]


def test_params_validation():
    with pytest.raises(ParameterError, match="eta"):
        CoopDmpParams(eta=0.0)
    with pytest.raises(ParameterError, match="release"):
        CoopDmpParams(release="never")
    with pytest.raises(ParameterError, match="f_z_contact"):
        CoopDmpParams(f_z_contact=50.0)


def test_without_contact_the_walker_stays_put(model):
    ctrl = CooperativeDmp(model)
    ctrl.reset(0.7)
    out = run(ctrl, 300, f_z=0.0)
    assert all(o.m == 0.7 and o.m_dot == 0.0 and o.delta1 == 0 for o in out)


def test_cloned_gait_reproduces_the_demonstrated_velocity(model):
    ctrl = CooperativeDmp(model)
    ctrl.reset(0.0)
    out = run(ctrl, 10 * 225)
    assert all(o.delta1 == 1 and o.delta2 == 0 for o in out)
    v = np.array([o.m_dot for o in out[-225:]])
    assert np.mean(v) == pytest.approx(model.m_dot_ave, rel=1e-3)
    # the phase restarts every T_demo: the last gait starts at a demo gait boundary (velocity min)
    ts = np.arange(0, 20, DT)
    t0 = segment_gaits(ts, x_demo(ts), v_demo(ts)).bounds[0, 0]
    err = np.abs(v - v_demo(t0 + DT * np.arange(1, 226)))
    assert err.max() < 0.01  # m/s, against a 0.19 m/s peak-to-peak gait


def test_letting_go_brings_the_walker_to_rest(model):
    ctrl = CooperativeDmp(model)
    ctrl.reset(0.0)
    run(ctrl, 700, xdot_f=0.05)
    g = ctrl.g
    out = run(ctrl, 1000, f_z=0.0)
    assert all(o.delta1 == 0 and o.g == g for o in out)
    assert abs(out[-1].m_dot) < 1e-4
    assert abs(out[-1].m - g) < 1e-3
    # critically damped spring to g: no overshoot past the frozen attractor
    assert max(o.m for o in out) <= g + 1e-9


def test_emergency_latches_limit_and_never_passes_it(model):
    ctrl = CooperativeDmp(model)
    ctrl.reset(0.0)
    before = run(ctrl, 800, xdot_f=0.05, f_x=8.0)[-1]
    out = run(ctrl, 400, f_x=8.0, f_z=-52.0)
    m_l = out[0].m_limit
    assert m_l == pytest.approx(max(before.g, before.m) + 0.01)
    assert all(o.delta2 == 1 and o.delta1 == 0 and o.m_limit == m_l for o in out)
    assert all(o.m < m_l and o.barrier < 0 for o in out)
    assert all(o.g == out[0].g for o in out)
    assert abs(out[-1].m_dot) < 0.005  # stopped
    # back to a normal load at rest: the emergency clears and nothing moves without contact
    after = run(ctrl, 300, f_z=0.0)
    assert after[-1].delta2 == 0 and after[-1].reason == ""
    assert abs(after[-1].m - after[0].m) < 1e-3


def test_release_reset_needs_reset(model):
    ctrl = CooperativeDmp(model, CoopDmpParams(release="reset"))
    ctrl.reset(0.0)
    run(ctrl, 200)
    run(ctrl, 5, f_z=-60.0)
    out = run(ctrl, 500)
    assert all(o.delta2 == 1 and o.delta1 == 0 for o in out)
    ctrl.reset(out[-1].m)
    assert ctrl.step(DT, 0.0, 0.0, -10.0).delta2 == 0


def test_invalid_input_stops_with_reason(model):
    ctrl = CooperativeDmp(model)
    ctrl.reset(0.0)
    run(ctrl, 300)
    o = ctrl.step(DT, float("nan"), 0.0, -10.0)
    assert o.delta2 == 1 and o.reason == "invalid input"
    assert math.isfinite(o.m_dot)


def test_barrier_step_satisfies_backward_euler(model):
    """Inside an emergency the tick solves tau m_dot = n + A at the new state (eq 16)."""
    ctrl = CooperativeDmp(model)
    ctrl.reset(0.0)
    run(ctrl, 500)
    run(ctrl, 50, f_z=-50.0)
    for _ in range(20):
        o = ctrl.step(DT, 0.0, 0.0, -50.0)
        assert o.delta2 == 1
        want = (ctrl.n + o.barrier) / model.params.tau
        assert o.m_dot == pytest.approx(want, rel=1e-8, abs=1e-12)


def test_velocity_is_saturated(model):
    ctrl = CooperativeDmp(model, CoopDmpParams(v_max=0.5))
    ctrl.reset(0.0)
    out = run(ctrl, 500, xdot_f=100.0)
    assert max(abs(o.m_dot) for o in out) <= 0.5 + 1e-12
    assert max(o.m_dot for o in out) == pytest.approx(0.5)


forces = st.lists(
    st.tuples(
        st.floats(-2.0, 2.0),  # xdot_f, m/s
        st.floats(-80.0, 80.0),  # f_x, N
        st.floats(-80.0, 20.0),  # f_z, N
        st.integers(1, 40),  # ticks held
    ),
    min_size=1,
    max_size=25,
)


@settings(max_examples=60, deadline=None)
@given(seq=forces, dt=st.sampled_from([0.002, 0.01, 0.033]))
def test_random_forces_bounded_and_never_past_limit(model, seq, dt):
    p = CoopDmpParams()
    ctrl = CooperativeDmp(model, p)
    ctrl.reset(0.0)
    limit = None
    m_prev = 0.0
    for xdot_f, f_x, f_z, k in seq:
        for _ in range(k):
            o = ctrl.step(dt, xdot_f, f_x, f_z)
            assert all(math.isfinite(v) for v in (o.m, o.m_dot, o.g, o.kappa, o.barrier))
            assert abs(o.m_dot) <= p.v_max + 1e-12
            assert abs(o.m - m_prev) <= p.v_max * dt * (1 + 1e-9) + 1e-12
            if o.delta2:
                if limit is None:
                    limit = o.m_limit
                assert o.m_limit == limit
                assert o.m < limit
            else:
                limit = None
            m_prev = o.m


def test_gait_start_places_the_attractor_lead(model):
    """On first contact g = m + m_dot_ave tau / beta_n, the lead of g_demo in the learned gait;
    without it the walker starts a full lag behind and moves less in the first gait."""
    dp = model.params
    lead = model.m_dot_ave * dp.tau / dp.beta_n
    with_lead = CooperativeDmp(model)
    with_lead.reset(0.5)
    out = run(with_lead, 1)
    assert out[0].g == pytest.approx(0.5 + lead + model.m_dot_ave * DT, rel=1e-9)
    without = CooperativeDmp(model, CoopDmpParams(lead_attractor=False))
    without.reset(0.5)
    out_no = run(without, 1)
    assert out_no[0].g == pytest.approx(0.5 + model.m_dot_ave * DT, rel=1e-9)
    n = int(round(model.t_demo / DT))
    gait_with = run(with_lead, n - 1)[-1].m - 0.5
    gait_without = run(without, n - 1)[-1].m - 0.5
    # with the lead the first gait covers about the demonstrated stride, without it much less
    stride = model.m_dot_ave * model.t_demo
    assert abs(gait_with - stride) < abs(gait_without - stride)
    assert gait_with == pytest.approx(stride, rel=0.25)


# --- gait phase synchronisation (PhaseSyncParams) ---------------------------------------------

from wmm_assist.learning.dmp.cooperative import PhaseSyncParams  # noqa: E402


def _spring_user_loop(ctrl, offset, seconds=40.0, k=300.0, c=30.0, amp=0.3):
    """A user walking at 0.174 (1 + amp sin(w t + 2 pi offset)) holding the walker through a
    spring-damper arm; returns (t, m_dot, s) of the DMP."""
    w = 2 * np.pi / T
    x_u, m_prev = 0.35, 0.0
    ts, vs, ss = [], [], []
    ctrl.reset(0.0)
    for i in range(int(seconds / DT)):
        t = i * DT
        v_u = 0.174 * (1 + amp * math.sin(w * t + 2 * np.pi * offset))
        x_u += v_u * DT
        f_x = 10.0 + k * (x_u - ctrl.m - 0.35) + c * (v_u - ctrl.m_dot)
        o = ctrl.step(DT, 0.0, f_x, -10.0)
        ts.append(t)
        vs.append(o.m_dot)
        ss.append(o.gait_s)
        m_prev = o.m
    assert math.isfinite(m_prev)
    return np.array(ts), np.array(vs), np.array(ss)


def _lock_error(model, ctrl, t, s, offset):
    """Cycle fraction between the clone's ripple phase and the user's gait at the end."""
    w = 2 * np.pi / T
    phi_r = math.atan2(*ctrl.sync.ripple)  # ripple = R sin(w s + phi_r)
    tail = t > t[-1] - 2 * T
    e = (w * t[tail] + 2 * np.pi * offset) - (2 * np.pi * s[tail] / model.t_demo + phi_r)
    z = np.mean(np.exp(1j * e))
    return abs(np.angle(z)) / (2 * np.pi)


@pytest.mark.parametrize("offset", [0.0, 0.2, 0.45, 0.7])
def test_phase_sync_recovers_known_phase_shift(model, offset):
    # the clone's gait ripple ends in phase with the user's (within 0.08 of a cycle: the arm's
    # damper biases the lock by atan(c w / k) ~ 0.04 cycle)
    ctrl = CooperativeDmp(model, CoopDmpParams(phase_sync=PhaseSyncParams()))
    t, _, s = _spring_user_loop(ctrl, offset)
    assert _lock_error(model, ctrl, t, s, offset) < 0.08


def test_phase_sync_off_is_paper_clock(model):
    ctrl = CooperativeDmp(model, CoopDmpParams(phase_sync=PhaseSyncParams.off()))
    t, _, s = _spring_user_loop(ctrl, 0.45, seconds=10.0)
    expected = np.mod(np.arange(t.size) * DT, model.t_demo)
    assert np.allclose(s, expected, atol=1e-6)
    # out of phase by ~ half a cycle and nothing corrects it
    assert _lock_error(model, ctrl, t, s, 0.45) > 0.2


@pytest.mark.parametrize("offset", [0.0, 0.3, 0.6])
def test_phase_sync_command_is_smooth(model, offset):
    # the clock only changes rate (and moves once while the forcing term is off), so the
    # command never changes faster than the 1 m/s^2 comfort acceleration of the base
    ctrl = CooperativeDmp(model)
    _, v, _ = _spring_user_loop(ctrl, offset, seconds=25.0)
    assert np.all(np.isfinite(v)) and np.max(np.abs(v)) <= 1.0
    assert np.max(np.abs(np.diff(v))) / DT < 1.0


def test_phase_sync_rate_bounded_and_reset(model):
    ps = PhaseSyncParams(max_rate=0.2)
    ctrl = CooperativeDmp(model, CoopDmpParams(phase_sync=ps))
    rng = np.random.default_rng(3)
    for _ in range(800):
        o = ctrl.step(DT, 0.0, float(rng.normal(10, 15)), -10.0)
        assert abs(o.sync_rate) <= 0.2 + 1e-12 and math.isfinite(o.gait_s)
    ctrl.reset(0.0)
    assert ctrl.sync_rate == 0.0 and ctrl.fade == 0.0 and ctrl.sync.covered == 0.0


@pytest.mark.parametrize(
    "kw",
    [{"gain": 0.0}, {"max_rate": 1.0}, {"max_rate": 0.0}, {"force_floor": -1.0}, {"window": 0.0},
     {"fade": 0.0}, {"enabled": 1}, {"acquire": "yes"}],
)  # fmt: skip
def test_phase_sync_params_validated(kw):
    with pytest.raises(ParameterError):
        PhaseSyncParams(**kw)


def test_coop_params_rejects_bad_phase_sync():
    with pytest.raises(ParameterError):
        CoopDmpParams(phase_sync={"gain": 1.0})


# --- one implementation: the DMP's forcing term and integrator ---------------------------------

from wmm_assist.learning.dmp.dmp import Dmp  # noqa: E402
from wmm_assist.learning.dmp.gait_model import GaitModel  # noqa: E402
from wmm_assist.learning.dmp.phase_sync import PhaseSync  # noqa: E402
from wmm_assist.learning.dmp.transformation import TransformationSystem  # noqa: E402


def _model_of(dmp: Dmp, demo: np.ndarray) -> GaitModel:
    """A gait model holding the DMP's weights, with a fixed attractor and no mean speed (so that
    g does not move: eq 17's coupling off)."""
    assert dmp.params.tau == 1.0  # t_demo = tau T exactly
    return GaitModel(
        params=dmp.params,
        weights=dmp.weights_[0],
        centres=dmp.centres_,
        widths=dmp.widths_,
        t_demo=dmp.duration_,
        m_dot_ave=0.0,
        periods=np.array([dmp.duration_]),
        m_demo=demo - demo[0],
        attractor="final",
    )


def test_without_barrier_and_coupling_the_cooperative_dmp_is_the_plain_dmp():
    """With A = 0 (no emergency), xdot_f = 0, m_dot_ave = 0 and the phase sync off, eqs 15-16 are
    eqs 10-11: the controller's ticks reproduce Dmp.rollout from the same state. The tick is
    2^-7 s so that the controller's clock (a running sum) and the rollout's times (k dt) are the
    same numbers; what remains is the rounding of eq 13 (evaluated per tick in floats, in the
    rollout as one array), so the two agree to 1e-12 m; driven by the controller's own forcing
    values, the DMP's integrator gives the controller's states bit for bit."""
    t = np.linspace(0.0, T, 226)
    demo = x_demo(t)
    dmp = Dmp().fit(t, demo)
    model = _model_of(dmp, demo)
    dt = 2.0**-7
    n = int(T / dt)  # ticks within one gait (the clock restarts at T_demo)
    ctrl = CooperativeDmp(model, CoopDmpParams(phase_sync=PhaseSyncParams.off()))
    m0 = 0.3
    ctrl.reset(m0)
    out, states, kappas = [], [], []
    for _ in range(n):
        o = ctrl.step(dt, 0.0, 0.0, -10.0)
        assert o.delta1 == 1 and o.delta2 == 0 and o.barrier == 0.0 and o.g == m0
        out.append(o)
        states.append((ctrl.m, ctrl.n))
        kappas.append(o.kappa)
    m_c = np.array([s[0] for s in states])
    n_c = np.array([s[1] for s in states])
    tr, yr, vr = dmp.rollout(dt=dt, t_end=n * dt, start=[m0], goal=[m0], start_velocity=[0.0],
                             substeps=1)  # fmt: skip
    assert np.array_equal(tr[1:] - dt, [o.gait_s for o in out])
    np.testing.assert_allclose(m_c, yr[1:, 0], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(n_c, vr[1:, 0] * dmp.params.tau, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(kappas, dmp.forcing_term_.canonical.kappa(tr[:-1]), rtol=1e-14)
    assert np.ptp(m_c) > 0.01  # the forcing term did move the walker
    # the same integrator on the controller's forcing values: identical states
    ts = TransformationSystem(1.0, dmp.params.alpha_n, dmp.params.beta_n)
    m, nn = m0, 0.0
    for i in range(n):
        f, _ = ctrl.forcing(i * dt)
        m, nn = ts.step(dt, m, nn, m0, f)
        assert (m, nn) == states[i]


def test_controller_forcing_is_the_models(model):
    ctrl = CooperativeDmp(model)
    s = np.linspace(0.0, model.t_demo, 97)
    f = np.array([ctrl.forcing(float(v))[0] for v in s])
    np.testing.assert_allclose(f, model.forcing(s), rtol=0, atol=1e-13 * np.ptp(f))
    assert ctrl.forcing(0.3)[1] == pytest.approx(float(model.phase(0.3)), rel=1e-15)


def test_phase_sync_ripple_is_the_gait_velocity_fundamental():
    """v_demo = 0.174 + R sin(w t + phi) + a second harmonic: the ripple's fundamental is
    (c, s) = (R sin phi, R cos phi), whatever the mean speed and the harmonic."""
    R, phi = 0.08, 0.7
    w = 2 * np.pi / T
    tg = np.linspace(0.0, T, 2001)
    m_demo = 0.174 * tg + R / w * (math.cos(phi) - np.cos(w * tg + phi))
    m_demo += 0.02 / (2 * w) * (1 - np.cos(2 * w * tg))
    sync = PhaseSync(PhaseSyncParams(), T, m_demo)
    assert sync.omega == pytest.approx(w)
    np.testing.assert_allclose(sync.ripple, (R * math.sin(phi), R * math.cos(phi)), atol=1e-6)
    assert sync.fade == 0.0 and sync.rate == 0.0 and sync.covered == 0.0
    assert PhaseSync(PhaseSyncParams(acquire=False), T, m_demo).fade == 1.0
    with pytest.raises(ParameterError, match="period"):
        PhaseSync(PhaseSyncParams(), 0.0, m_demo)
