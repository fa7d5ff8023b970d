"""The walking person (sim/people/walking_person.py): documented properties on a planar rig."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import ConfigError, ParameterError
from wmm_assist.sim.people.gait_variability import StrideClock
from wmm_assist.sim.people.handle_rig import HandleRig, HandleRigParams
from wmm_assist.sim.people.person import PointState
from wmm_assist.sim.people.prior import load_prior
from wmm_assist.sim.people.walking_params import WalkingPersonParams
from wmm_assist.sim.people.walking_person import WalkingPerson

DT = 0.01


def centre_rig(person, **kw):
    return HandleRig([("user", person, "tool")], **kw)


def hands_rig(person, **kw):
    h = person.hands()
    return HandleRig([("l", h["left"], "handle_left"), ("r", h["right"], "handle_right")], **kw)


def stride_means(res, key_series):
    """Per-stride mean of a series, from the person's gait_cycle log (complete strides only)."""
    cycles = np.array([lg["gait_cycle"] for lg in res["logs"]])
    out = []
    for c in range(cycles[0] + 1, cycles[-1]):
        m = cycles == c
        out.append(float(np.mean(key_series[m])))
    return np.array(out), cycles


def test_transparent_walker_reaches_intended_speed():
    for params in (WalkingPersonParams(), *load_prior().walker.sample(3, 7)):
        res = centre_rig(WalkingPerson(params)).run(40.0)
        t = res["t"]
        v = res["vel"][:, 0]
        means, _ = stride_means(res, v)
        person_v = WalkingPerson(params)
        person_v.reset(1000)  # the rig resets with seed + 1000
        late = means[-max(3, len(means) // 3) :]
        # the walk's own mean (trial variation) with fatigue at t ~ 30 s
        target = person_v.mean_speed_ * (1 - params.fatigue_speed_per_min * np.mean(t[-1]) / 60)
        assert abs(np.mean(late) / target - 1.0) < 0.06, (np.mean(late), target)


def test_hands_equal_centre_contact_on_a_straight_walk():
    a = centre_rig(WalkingPerson()).run(10.0)
    b = hands_rig(WalkingPerson()).run(10.0)
    np.testing.assert_allclose(a["force"], b["force"], atol=1e-9)
    np.testing.assert_allclose(b["tau_z"], 0.0, atol=1e-9)


def test_stride_clock_cv_matches_configuration():
    rng = np.random.default_rng(3)
    clock = StrideClock(1.5, 0.03, 0.05, 0.4, rng)
    periods, speeds = [], []
    for _ in range(4000):
        periods.append(clock.stride_period)
        speeds.append(clock.speed_factor)
        clock.phase = 0.999999  # jump to the stride's end
        clock.advance(1e-4)
    periods, speeds = np.array(periods), np.array(speeds)
    assert np.std(periods) / np.mean(periods) == pytest.approx(0.03, rel=0.1)
    assert np.std(speeds) / np.mean(speeds) == pytest.approx(0.05, rel=0.1)
    lag1 = np.corrcoef(periods[:-1], periods[1:])[0, 1]
    assert lag1 == pytest.approx(0.4, abs=0.06)


def test_walked_strides_have_the_configured_variability():
    p = WalkingPersonParams(
        mean_speed=0.6, gait_period=1.2, stride_period_cv=0.04, stride_speed_cv=0.05
    )
    res = centre_rig(WalkingPerson(p)).run(360.0)
    cycles = np.array([lg["gait_cycle"] for lg in res["logs"]])
    starts = res["t"][1:][np.diff(cycles) > 0]
    durations = np.diff(starts)
    assert len(durations) > 250
    assert np.std(durations) / np.mean(durations) == pytest.approx(0.04, rel=0.2)
    v_int = np.array([lg["v_intended"] for lg in res["logs"]])
    means, _ = stride_means(res, v_int)
    assert np.std(means) / np.mean(means) == pytest.approx(0.05, rel=0.2)
    # the body (with inertia) follows the stride speeds: a somewhat smaller but similar CV
    body, _ = stride_means(res, res["vel"][:, 0])
    cv_body = np.std(body[5:]) / np.mean(body[5:])
    assert 0.5 * 0.05 < cv_body < 1.2 * 0.05


def test_repeated_walks_differ_and_a_seed_repeats():
    p = WalkingPersonParams(trial_speed_cv=0.04, stride_period_cv=0.03, force_noise=1.0)
    a = centre_rig(WalkingPerson(p)).run(8.0, seed=1)
    b = centre_rig(WalkingPerson(p)).run(8.0, seed=1)
    c = centre_rig(WalkingPerson(p)).run(8.0, seed=2)
    np.testing.assert_array_equal(a["force"], b["force"])
    assert np.max(np.abs(a["force"] - c["force"])) > 0.5


@settings(max_examples=12, deadline=None)
@given(i=st.integers(0, 10_000), damping=st.floats(0.0, 400.0), mass=st.floats(5.0, 60.0))
def test_forces_within_bounds(i, damping, mass):
    p = load_prior().walker.sample(1, 11, start=i)[0]
    res = centre_rig(WalkingPerson(p), params=HandleRigParams(mass=mass, damping=damping)).run(6.0)
    f = res["force"]
    assert np.all(np.isfinite(f))
    assert np.all(np.hypot(f[:, 0], f[:, 1]) <= p.push_max + 1e-9)
    assert np.all(-f[:, 2] >= 0.0) and np.all(-f[:, 2] <= p.vertical_max + 1e-9)


def kinematic(factor, v=0.1741):
    return lambda t: np.array([factor * v * min(t / 2.0, 1.0), 0.0, 0.0])


def test_reaction_lagging_walker_push_harder_leading_walker_pull_and_brake():
    res = {}
    for name, fac in (("lag", 0.6), ("match", 1.0), ("lead", 1.4)):
        r = centre_rig(WalkingPerson(), velocity=kinematic(fac)).run(20.0)
        m = r["t"] > 8.0
        res[name] = (r["force"][m, 0].mean(), np.mean([lg["propulsion"] for lg in r["logs"][800:]]))
    assert res["lag"][0] > res["match"][0] + 10.0  # pushes harder
    assert res["lead"][0] < -5.0  # arms pulled: the handle force pulls back
    assert res["lead"][1] < 0.0 < res["lag"][1]  # the body brakes / drives


def test_reaction_gains_strengthen_the_reaction():
    soft = WalkingPersonParams(lag_gain=0.0, lead_gain=0.0)
    hard = WalkingPersonParams(lag_gain=40.0, lead_gain=40.0)
    for fac, sign in ((0.6, 1.0), (1.4, -1.0)):
        f = [
            centre_rig(WalkingPerson(p), velocity=kinematic(fac))
            .run(5.0)["force"][200:400, 0]
            .mean()
            for p in (soft, hard)
        ]  # the transient (2-4 s): in steady state the effort reaction bounds the push
        assert sign * (f[1] - f[0]) > 1.0


@pytest.mark.parametrize("angle", [90.0, -90.0])
def test_turn_gives_sideways_force_and_yaw_torque_of_its_sign(angle):
    person = WalkingPerson(timeline=[{"t": 5.0, "event": "turn", "angle": angle, "duration": 4}])
    r = hands_rig(person).run(20.0)
    t = r["t"]
    during = (t > 5.0) & (t < 7.0)
    yaw = r["pose"][:, 2]
    f = r["force"]
    fy_base = -np.sin(yaw) * f[:, 0] + np.cos(yaw) * f[:, 1]
    s = math.copysign(1.0, angle)
    assert s * np.mean(r["tau_z"][during]) > 0.2
    assert s * np.mean(fy_base[during]) > 0.5
    assert math.degrees(yaw[-1]) == pytest.approx(angle, abs=10.0)


def test_stop_go_pause_and_restart():
    tl = [{"t": 8.0, "event": "stop"}, {"t": 16.0, "event": "go"}]
    r = centre_rig(WalkingPerson(timeline=tl)).run(26.0)
    t, v = r["t"], r["vel"][:, 0]
    pause = (t > 12) & (t < 16)
    v_body = np.array([lg["v_user"] for lg in r["logs"]])
    assert np.max(np.abs(v_body[pause])) < 0.02  # the person stands (the light rig drifts a bit)
    assert np.max(np.abs(v[pause])) < 0.03
    assert np.mean(v[t > 22]) > 0.12


def test_speed_change_reached():
    tl = [{"t": 10.0, "event": "speed", "value": 0.3}]
    r = centre_rig(WalkingPerson(timeline=tl)).run(40.0)
    t, v = r["t"], r["vel"][:, 0]
    assert np.mean(v[t > 28.75]) == pytest.approx(0.3, rel=0.05)


def test_stumble_loads_and_halts():
    tl = [{"t": 6.0, "event": "stumble", "force": 60.0, "duration": 0.5}]
    r = centre_rig(WalkingPerson(timeline=tl)).run(10.0)
    t = r["t"]
    assert np.min(r["force"][:, 2]) == pytest.approx(-60.0, abs=1e-6)
    walking = np.array([lg["walking"] for lg in r["logs"]])
    assert np.max(walking[(t > 6.4) & (t < 6.6)]) < 0.2


def test_release_and_regrip_held_still():
    tl = [
        {"t": 5.0, "event": "stop"},
        {"t": 9.0, "event": "regrip", "off": 0.3, "hold": 1.5, "go": True},
    ]
    person = WalkingPerson(WalkingPersonParams(force_noise=0.5), tl)
    r = centre_rig(person).run(20.0)
    t = r["t"]
    ev = [(tt, e) for tt, lg in zip(t, r["logs"], strict=True) for e in lg["events"]]
    names = dict((e, tt) for tt, e in ev)
    assert names["regrip_held"] - names["regrip_grabbed"] == pytest.approx(1.5, abs=0.02)
    off = (t > 9.0) & (t < 9.29)
    assert np.all(r["force"][off] == 0.0)
    still = (t > names["regrip_grabbed"]) & (t < names["regrip_held"])
    assert np.max(np.abs(r["force"][still, 0])) < 3.0  # holds still: no push beyond noise
    assert np.all(r["force"][still, 2] < -5.0)  # both hands on, leaning
    assert np.all([lg["regrip"] for lg, s in zip(r["logs"], still, strict=True) if s])
    assert np.mean(r["vel"][t > 16, 0]) > 0.1  # walks again


def test_letting_go_gives_zero_force():
    r = centre_rig(WalkingPerson(timeline=[{"t": 4.0, "event": "release"}])).run(8.0)
    assert np.all(r["force"][r["t"] > 4.0] == 0.0)
    assert not r["logs"][-1]["holding"]


def test_fatigue_drifts_speed_down():
    p = WalkingPersonParams(mean_speed=0.5, gait_period=1.4, fatigue_speed_per_min=0.05)
    r = centre_rig(WalkingPerson(p)).run(180.0)
    t, v = r["t"], r["vel"][:, 0]
    late = np.mean(v[(t > 170.2) & (t < 178.6)])
    assert late == pytest.approx(0.5 * (1 - 0.05 * 174.4 / 60), rel=0.04)


@pytest.mark.parametrize(
    "field,value",
    [("mean_speed", 1e9), ("mean_speed", 0.0), ("gait_period", 100.0), ("arm_stiffness", 1e7),
     ("body_mass", 1.0), ("support_load", 1e4), ("stride_period_cv", 0.9)],
)  # fmt: skip
def test_implausible_parameters_refused_with_range(field, value):
    with pytest.raises(ParameterError) as err:
        WalkingPersonParams(**{field: value})
    assert err.value.name == field
    assert "plausible" in err.value.allowed or "[" in err.value.allowed
    if field == "mean_speed":
        assert "(0, 2] m/s" in str(err.value)


def test_timeline_events_checked():
    with pytest.raises(ConfigError):
        WalkingPerson(timeline=[{"t": 1.0, "event": "turn", "angle": 270.0}])
    with pytest.raises(ConfigError):
        WalkingPerson(timeline=[{"t": 1.0, "event": "speed", "value": 1e9}])
    with pytest.raises(ConfigError):
        WalkingPerson(timeline=[{"t": 1.0, "event": "fly"}])


def test_step_input_checked():
    person = WalkingPerson()
    with pytest.raises(ParameterError):
        person.step(0.0, 0.01, PointState(np.array([np.nan, 0, 0]), np.zeros(3)))
    with pytest.raises(ParameterError):
        person.step(0.0, 0.0, PointState(np.zeros(3), np.zeros(3)))


def test_plugs_into_the_simulator_both_ways():
    from wmm_assist.backends.sim.runner import Contact, Simulation
    from wmm_assist.experiments.walker_lab import WalkerLab

    lab = WalkerLab()
    single = WalkingPerson()
    two = WalkingPerson(timeline=[{"t": 0.5, "event": "turn", "angle": 90.0, "duration": 2.0}])
    setups = {
        "single": [Contact("user", single, "tool", ("handle_left", "handle_right"))],
        "hands": [Contact(f"user_{s}", h, f"handle_{s}") for s, h in two.hands().items()],
    }
    for name, contacts in setups.items():
        rec = Simulation(lab.robot, contacts).run(lab.controller("vac"), 3.0, lab.q0, seed=0)
        assert np.all(np.isfinite(rec["ctrl_fx_base"][1:]))
        assert rec["base_x"][-1] - rec["base_x"][0] > 0.05 or name == "hands"
        if name == "hands":
            assert "user_left_fx" in rec.columns and "user_right_fx" in rec.columns
            assert np.max(rec["ctrl_tz_base"][np.isfinite(rec["ctrl_tz_base"])]) > 0.5
            assert rec["base_yaw"][-1] > 0.05
