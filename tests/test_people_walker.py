"""The simulated walker user, coupled to a tiny 1-D (or 2-D) admittance walker."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import ParameterError
from wmm_assist.sim.people.person import PointState
from wmm_assist.sim.people.walker_user import WalkerUser, WalkerUserParams

V_BAR, T_GAIT = 0.1741, 2.25
HANDLE_Z = 0.9


def run_walker(user, duration, dt=0.01, inertia=40.0, damping=80.0, heading=(1.0, 0.0)):
    """Admittance walker along ``heading``: inertia * a + damping * v = f (planar, per axis)."""
    x = np.array([0.3, -0.2])
    v = np.zeros(2)
    out = {"t": [], "x": [], "v": [], "f": [], "log": []}
    for i in range(int(round(duration / dt))):
        t = i * dt
        f, log = user.step(t, dt, PointState(np.r_[x, HANDLE_Z], np.r_[v, 0.0]))
        out["t"].append(t)
        out["x"].append(x.copy())
        out["v"].append(v.copy())
        out["f"].append(f)
        out["log"].append(log)
        v = v + dt * (f[:2] - damping * v) / inertia
        x = x + dt * v
    return {k: (np.array(val) if k != "log" else val) for k, val in out.items()}


def gait_period(signal, dt, guess):
    """Period of ``signal`` from its autocorrelation peak near ``guess`` (parabolic refinement)."""
    s = signal - signal.mean()
    ac = np.correlate(s, s, "full")[len(s) - 1 :]
    lo, hi = int(0.5 * guess / dt), int(1.5 * guess / dt)
    k = lo + int(np.argmax(ac[lo:hi]))
    y0, y1, y2 = ac[k - 1], ac[k], ac[k + 1]
    return (k + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)) * dt


def spectral_period(signal, dt):
    """Period of the strongest FFT line (zero-padded)."""
    s = signal - signal.mean()
    n = 16 * len(s)
    spec = np.abs(np.fft.rfft(s * np.hanning(len(s)), n))
    freqs = np.fft.rfftfreq(n, dt)
    return 1.0 / freqs[1 + np.argmax(spec[1:])]


def test_pushes_admittance_walker_at_mean_speed_and_gait_period():
    user = WalkerUser()
    user.reset(7)
    dt = 0.01
    rec = run_walker(user, 50.0, dt)
    n0 = int(round(6 * T_GAIT / dt))
    n1 = n0 + int(round(18 * T_GAIT / dt))
    vx = rec["v"][n0:n1, 0]
    assert vx.mean() == pytest.approx(V_BAR, rel=0.02)
    assert gait_period(vx, dt, T_GAIT) == pytest.approx(T_GAIT, rel=0.02)
    assert spectral_period(vx, dt) == pytest.approx(T_GAIT, rel=0.02)
    # the user walked with the walker: same mean speed, bounded gap, holding throughout
    gaps = np.array([lg["gap"] for lg in rec["log"]])
    assert np.all(gaps >= user.params.min_reach) and np.all(gaps <= user.params.max_reach)
    assert all(lg["holding"] for lg in rec["log"])
    fz = rec["f"][n0:n1, 2]
    assert fz.mean() == pytest.approx(-10.0, abs=0.1)
    assert fz.min() >= -13.0 - 1e-9 and fz.max() <= -7.0 + 1e-9


def test_jittered_gait_is_recovered():
    p = WalkerUserParams(speed_jitter=0.1, period_jitter=0.1)
    user = WalkerUser(p)
    user.reset(3)
    assert user.gait_period_ != T_GAIT and user.mean_speed_ != V_BAR
    dt = 0.01
    rec = run_walker(user, 50.0, dt)
    n0 = int(round(6 * user.gait_period_ / dt))
    n1 = n0 + int(round(16 * user.gait_period_ / dt))
    vx = rec["v"][n0:n1, 0]
    assert vx.mean() == pytest.approx(user.mean_speed_, rel=0.02)
    assert gait_period(vx, dt, T_GAIT) == pytest.approx(user.gait_period_, rel=0.02)


def test_diagonal_heading_walks_that_way():
    h = (1.0, 1.0)
    user = WalkerUser(WalkerUserParams(heading=h))
    rec = run_walker(user, 30.0, heading=h)
    disp = rec["x"][-1] - rec["x"][0]
    assert np.linalg.norm(disp) == pytest.approx(V_BAR * 30.0, rel=0.1)
    assert abs(disp[0] - disp[1]) < 1e-3


def test_stop_brings_user_and_force_to_rest():
    user = WalkerUser(timeline=[(10.0, "stop")])
    rec = run_walker(user, 20.0, inertia=75.0, damping=150.0)
    tail = rec["t"] > 16.0
    assert np.max(np.abs(rec["f"][tail, 0])) < 0.2
    assert np.max(np.abs(rec["v"][tail, 0])) < 1e-3
    assert max(abs(lg["v_user"]) for lg, k in zip(rec["log"], tail, strict=True) if k) < 1e-3
    assert rec["log"][-1]["gap"] == pytest.approx(user.params.rest_reach, abs=1e-3)
    # standing still, the user still leans on the handles
    assert rec["f"][-1, 2] == pytest.approx(-10.0, abs=1e-6)


def test_stop_then_go_walks_again():
    user = WalkerUser(timeline=[(5.0, "stop"), (12.0, "go")])
    rec = run_walker(user, 25.0)
    v = rec["v"][:, 0]
    t = rec["t"]
    assert np.max(np.abs(v[(t > 10) & (t < 12)])) < 0.01
    assert v[t > 18].mean() == pytest.approx(V_BAR, rel=0.1)


def test_release_gives_zero_force_and_grab_holds_again():
    user = WalkerUser(timeline=[(6.0, "release"), (12.0, "grab")])
    rec = run_walker(user, 20.0)
    t = rec["t"]
    off = (t >= 6.0) & (t < 12.0)
    assert np.all(rec["f"][off] == 0.0)
    assert not any(lg["holding"] for lg, k in zip(rec["log"], off, strict=True) if k)
    names = [e for lg in rec["log"] for e in lg["events"]]
    assert names.index("release") < names.index("grab") <= names.index("grabbed")
    assert rec["log"][-1]["holding"]
    assert np.any(rec["f"][t > 14.0, 0] != 0.0)


def test_never_walks_through_a_blocked_walker():
    """A walker that does not move (emergency stop): the user slows and stops before it."""
    user = WalkerUser()
    p = user.params
    dt = 0.01
    state = PointState(np.array([0.0, 0.0, HANDLE_Z]), np.zeros(3))
    logs, forces = [], []
    for i in range(1500):
        f, lg = user.step(i * dt, dt, state)
        logs.append(lg)
        forces.append(f)
    gaps = np.array([lg["gap"] for lg in logs])
    assert gaps.min() >= p.min_reach - 1e-12
    assert logs[-1]["v_user"] == pytest.approx(0.0, abs=1e-9)
    # the user stops where the push they would feel walking on reaches stop_force
    # (spring + damping * v_int), short of the compression limit
    k, c, v_max = p.arm_stiffness, p.arm_damping, V_BAR * (1 + p.speed_amplitude)
    assert (
        p.rest_reach - p.stop_force / k <= gaps[-1] <= p.rest_reach - (p.stop_force - c * v_max) / k
    )
    assert gaps[-1] > p.min_reach + 0.04
    assert np.linalg.norm(forces[-1][:2]) <= p.stop_force + 1e-6


def test_walker_driven_back_pushes_the_user_back():
    user = WalkerUser()
    p = user.params
    dt = 0.01
    x = 0.0
    for i in range(600):
        v = -0.5 if i > 100 else 0.0
        _, lg = user.step(i * dt, dt, (np.array([x, 0.0, HANDLE_Z]), np.array([v, 0.0, 0.0])))
        assert lg["gap"] >= p.min_reach - 1e-12
        assert lg["p_user"][0] + p.min_reach <= x + 1e-12
        x += v * dt


def test_runaway_walker_is_released_then_regrabbed():
    user = WalkerUser()
    p = user.params
    dt = 0.01
    x = 0.0
    logs, forces = [], []
    for i in range(3000):
        t = i * dt
        v = 1.0 if 2.0 <= t < 3.0 else 0.0
        f, lg = user.step(t, dt, (np.array([x, 0.0, HANDLE_Z]), np.array([v, 0.0, 0.0])))
        logs.append(lg)
        forces.append(f)
        x += v * dt
    events = [(i, e) for i, lg in enumerate(logs) for e in lg["events"]]
    names = [e for _, e in events]
    assert names == ["released", "grabbed"]
    i_rel, i_grab = events[0][0], events[1][0]
    assert logs[i_rel]["gap"] > p.max_reach
    assert np.all(np.array(forces[i_rel:i_grab]) == 0.0)
    assert logs[i_grab]["gap"] <= p.rest_reach
    for lg in logs:
        if lg["holding"]:
            assert p.min_reach - 1e-12 <= lg["gap"] <= p.max_reach


def test_lean_and_stumble_vertical_loads():
    tl = [
        {"t": 4.0, "event": "stumble", "force": 52.0, "duration": 0.5},
        {"t": 9.8, "event": "lean", "load": 35.0, "duration": 1.0},
    ]
    user = WalkerUser(WalkerUserParams(lean_phase=0.0), tl)
    dt = 0.01
    rec = run_walker(user, 20.0, dt)
    t, fz = rec["t"], rec["f"][:, 2]
    assert fz[np.argmin(np.abs(t - 4.3))] == pytest.approx(-52.0)
    assert np.min(fz[t < 9.8]) == pytest.approx(-52.0)
    assert np.all(fz[(t > 4.6) & (t < 9.8)] >= -13.0 - 1e-9)
    # halted while stumbling: intended speed drops
    v_int = np.array([lg["v_intended"] for lg in rec["log"]])
    assert v_int[np.argmin(np.abs(t - 4.55))] < 0.5 * V_BAR * 0.7
    after = (t >= 11.0) & (t < 11.0 + 2 * T_GAIT - dt / 2)
    assert fz[after].mean() == pytest.approx(-35.0, abs=0.2)
    loads = np.array([lg["load"] for lg in rec["log"]])
    assert loads[np.argmin(np.abs(t - 10.3))] == pytest.approx(10.0 + 25.0 * 0.5, abs=0.3)


def test_pace_scales_speed():
    user = WalkerUser(timeline=[(0.0, "pace", {"factor": 0.5})])
    dt = 0.01
    rec = run_walker(user, 40.0, dt)
    n0 = int(round(4 * T_GAIT / dt))
    n1 = n0 + int(round(12 * T_GAIT / dt))
    assert rec["v"][n0:n1, 0].mean() == pytest.approx(0.5 * V_BAR, rel=0.02)


def test_resistance_slows_the_user():
    """A stiff walker (high damping) needs more push than is comfortable: the user slows."""
    user = WalkerUser()
    rec = run_walker(user, 30.0, inertia=100.0, damping=400.0)
    assert rec["v"][1000:, 0].mean() < 0.9 * V_BAR
    assert np.max(rec["f"][:, 0]) <= user.params.stop_force + 1e-6 + user.params.arm_damping


def test_determinism_for_a_seed():
    p = WalkerUserParams(speed_jitter=0.05, period_jitter=0.05, force_noise=0.5)
    tl = [(3.0, "stumble", {"force": 40.0})]
    recs = []
    for seed in (11, 11, 12):
        user = WalkerUser(p, tl)
        user.reset(seed)
        recs.append(run_walker(user, 6.0)["f"])
    np.testing.assert_array_equal(recs[0], recs[1])
    assert not np.array_equal(recs[0], recs[2])
    # reset restarts the same sequence
    user = WalkerUser(p, tl)
    user.reset(11)
    run_walker(user, 2.0)
    user.reset(11)
    np.testing.assert_array_equal(run_walker(user, 6.0)["f"], recs[0])


vec3 = st.lists(st.floats(-20.0, 20.0, allow_nan=False), min_size=3, max_size=3)


@settings(max_examples=60, deadline=None)
@given(
    states=st.lists(st.tuples(vec3, vec3), min_size=1, max_size=25),
    push_max=st.floats(20.0, 120.0),
    noise=st.floats(0.0, 20.0),
    stumble=st.floats(0.0, 400.0),
    seed=st.integers(0, 2**31),
)
def test_forces_within_bounds(states, push_max, noise, stumble, seed):
    p = WalkerUserParams(
        push_max=push_max,
        comfort_force=0.2 * push_max,
        stop_force=0.6 * push_max,
        force_noise=noise,
        vertical_max=80.0,
    )
    user = WalkerUser(p, [(0.05, "stumble", {"force": stumble, "rise": 0.0})])
    user.reset(seed)
    for i, (pos, vel) in enumerate(states):
        f, lg = user.step(0.03 * i, 0.03, (pos, vel))
        assert f.shape == (3,) and np.all(np.isfinite(f))
        assert math.hypot(f[0], f[1]) <= push_max * (1 + 1e-12)
        assert -80.0 <= f[2] <= 0.0
        assert lg["gap"] >= p.min_reach - 1e-9
        if lg["holding"]:
            assert lg["gap"] <= p.max_reach


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"mean_speed": -0.1}, "mean_speed"),
        ({"gait_period": 0.0}, "gait_period"),
        ({"speed_amplitude": 1.0}, "speed_amplitude"),
        ({"heading": (0.0, 0.0)}, "heading"),
        ({"heading": (1.0, 0.0, 0.0)}, "heading.shape"),
        ({"arm_stiffness": 0.0}, "arm_stiffness"),
        ({"stop_force": 70.0}, "stop_force"),
        ({"comfort_force": 50.0}, "stop_force"),
        ({"rest_reach": 0.1}, "rest_reach"),
        ({"max_reach": 0.3}, "max_reach"),
        ({"vertical_max": 5.0}, "vertical_max"),
        ({"lean_load": float("nan")}, "lean_load"),
        ({"regrab": 1}, "regrab"),
        ({"period_jitter": 0.9}, "period_jitter"),
    ],
)
def test_bad_parameters_raise(kwargs, name):
    with pytest.raises(ParameterError) as info:
        WalkerUserParams(**kwargs)
    assert info.value.name == name
    assert name in str(info.value)


def test_bad_step_inputs_raise():
    user = WalkerUser()
    good = (np.zeros(3), np.zeros(3))
    with pytest.raises(ParameterError, match="robot_state.position"):
        user.step(0.0, 0.01, (np.array([np.nan, 0, 0]), np.zeros(3)))
    with pytest.raises(ParameterError, match="robot_state.velocity.shape"):
        user.step(0.0, 0.01, {"position": np.zeros(3), "velocity": np.zeros(2)})
    with pytest.raises(ParameterError, match="dt"):
        user.step(0.0, 0.0, good)
    with pytest.raises(ParameterError, match="^t "):
        user.step(float("inf"), 0.01, good)
    with pytest.raises(ParameterError, match="seed"):
        user.reset(-1)
    with pytest.raises(ParameterError, match="timeline"):
        WalkerUser(timeline=5)


@pytest.mark.parametrize("phase", [0.25, 0.5, 0.9])
def test_gait_phase_shifts_the_intended_speed(phase):
    """gait_phase = p starts the user p of a cycle later: v(t; p) = v(t + p T; 0)."""
    base = WalkerUser(WalkerUserParams(lean_phase=0.0))
    shifted = WalkerUser(WalkerUserParams(lean_phase=0.0, gait_phase=phase))
    base.reset(0)
    shifted.reset(0)
    t = np.arange(0.0, 5.0, 0.01)
    state = PointState(np.r_[0.0, 0.0, HANDLE_Z], np.zeros(3))
    v0 = np.array([base.step(ti, 0.01, state).log["v_intended"] for ti in t])
    v1 = np.array([shifted.step(ti, 0.01, state).log["v_intended"] for ti in t])
    expected = V_BAR * (1 + 0.3 * np.sin(2 * np.pi * (t / T_GAIT + phase)))
    # the intended speed is scaled by the user's start-up ramp (walking factor), equal in both
    np.testing.assert_allclose(
        v1 / expected, v0 / (V_BAR * (1 + 0.3 * np.sin(2 * np.pi * t / T_GAIT))), rtol=1e-9
    )
    with pytest.raises(ParameterError, match="gait_phase"):
        WalkerUserParams(gait_phase=1.0)
