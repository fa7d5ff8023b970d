"""Task plan, demonstrator and co-carrier of the co-manipulation demonstrations."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import ParameterError
from wmm_assist.sim.people.cocarrier import CoCarrier, CoCarrierParams
from wmm_assist.sim.people.comanip_plan import ComanipTaskParams, TaskPlan
from wmm_assist.sim.people.demonstrator import Demonstrator, DemonstratorParams

G = 9.81
LAMBDA = np.array([100.0, 100.0, 200.0])
UPSILON = np.array([200.0, 200.0, 400.0])
TARGETS = {"lift": (0, 0, 0.16), "carry": (0.9, -1.35, 0.0), "lower": (0, 0, -0.16)}


def test_nominal_reference_hits_targets_at_phase_ends():
    plan = TaskPlan.nominal()
    for label, target in TARGETS.items():
        t0, t1 = plan.step_bounds(label)
        p0, v0, a0 = plan.reference(t0)
        p1, v1, a1 = plan.reference(t1)
        np.testing.assert_allclose(p1 - p0, target, atol=1e-12)
        np.testing.assert_allclose(plan.step_displacement(label), target, atol=1e-12)
        for vec in (v0, a0, v1, a1):
            np.testing.assert_allclose(vec, 0.0, atol=1e-12)
    np.testing.assert_allclose(plan.reference(1e3)[0], [0.9, -1.35, 0.0], atol=1e-12)
    assert plan.step_bounds("lift")[1] - plan.step_bounds("lift")[0] == pytest.approx(3.0)
    assert plan.step_bounds("carry")[1] - plan.step_bounds("carry")[0] == pytest.approx(8.0)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_sampled_plan_varies_within_ranges(seed):
    task = ComanipTaskParams()
    plan = TaskPlan.sample(task, np.random.default_rng(seed))
    nominal_durations = {"lift": 3.0, "carry": 8.0, "lower": 3.0}
    for label, target in TARGETS.items():
        t0, t1 = plan.step_bounds(label)
        assert abs((t1 - t0) / nominal_durations[label] - 1) <= 0.1 + 1e-12
        disp = plan.reference(t1)[0] - plan.reference(t0)[0]
        target = np.array(target)
        np.testing.assert_allclose(disp, target, rtol=0.03 + 1e-12, atol=1e-12)
    pauses = [s.t_end - s.t_start for s in plan.segments[2:5:2]]
    assert all(0.5 <= d <= 1.0 for d in pauses)
    # the carry path bulges sideways at most bulge_max, and only in the middle
    t0, t1 = plan.step_bounds("carry")
    start, end = plan.reference(t0)[0], plan.reference(t1)[0]
    d = (end - start)[:2] / np.linalg.norm((end - start)[:2])
    side = np.array([-d[1], d[0]])
    lateral = [side @ (plan.reference(t)[0] - start)[:2] for t in np.linspace(t0, t1, 41)]
    assert max(abs(v) for v in lateral) <= task.bulge_max + 1e-12
    assert abs(lateral[0]) < 1e-12 and abs(lateral[-1]) < 1e-12


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), frac=st.floats(0.001, 0.999))
def test_reference_derivatives_match_finite_differences(seed, frac):
    plan = TaskPlan.sample(None, np.random.default_rng(seed))
    t = frac * plan.duration
    h = 1e-6
    p_lo, v_lo, _ = plan.reference(t - h)
    p_hi, v_hi, _ = plan.reference(t + h)
    _, v, a = plan.reference(t)
    if any(abs(t - b) < 2 * h for s in plan.segments for b in (s.t_start, s.t_end)):
        return
    np.testing.assert_allclose((p_hi - p_lo) / (2 * h), v, atol=1e-6)
    np.testing.assert_allclose((v_hi - v_lo) / (2 * h), a, atol=1e-5)


def test_reference_is_continuous_across_segments():
    plan = TaskPlan.sample(None, np.random.default_rng(5))
    for seg in plan.segments[1:]:
        before = plan.reference(seg.t_start - 1e-9)
        after = plan.reference(seg.t_start + 1e-9)
        for x, y in zip(before, after, strict=True):
            np.testing.assert_allclose(x, y, atol=1e-6)


def test_phase_labels():
    plan = TaskPlan.nominal()
    times = np.arange(-1.0, plan.duration + 2.0, 0.01)
    labels = plan.phases(times)
    runs = [labels[0]] + [b for a, b in zip(labels[:-1], labels[1:], strict=True) if a != b]
    assert runs == ["rest", "lift", "rest", "carry", "rest", "lower", "rest"]
    for label in ("lift", "carry", "lower"):
        t0, t1 = plan.step_bounds(label)
        assert plan.phase(0.5 * (t0 + t1)) == label
        assert plan.phase(t1) == "rest"
    with pytest.raises(ParameterError, match="label"):
        plan.step_bounds("rest")


def run_admittance(demo, dt=0.002, mass=1.0, share=0.5, start=(0.4, 0.1, 0.75)):
    """Point robot tool under Sec 7.3 admittance (Gamma = 0), loaded by its weight share."""
    x = np.array(start, dtype=float)
    v = np.zeros(3)
    xs, fs, logs = [], [], []
    n = int(round((demo.plan_.duration + 1.0) / dt))
    for i in range(n):
        t = i * dt
        f, lg = demo.step(t, dt, (x, v))
        xs.append(x.copy())
        fs.append(f)
        logs.append(lg)
        weight = share * mass * G if demo.support_force(t) > 0 else 0.0  # lifted off its table
        acc = (f - np.array([0.0, 0.0, weight]) - UPSILON * v) / LAMBDA
        v = v + dt * acc
        x = x + dt * v
    return np.array(xs), np.array(fs), logs


@pytest.mark.parametrize("mass", [1.0, 5.0])
def test_demonstrator_leads_admittance_robot_to_targets(mass):
    demo = Demonstrator(DemonstratorParams(object_mass=mass))
    demo.reset(4)
    dt = 0.002
    xs, fs, logs = run_admittance(demo, dt, mass)
    plan = demo.plan_
    for label in TARGETS:
        t0, t1 = plan.step_bounds(label)
        i0, i1 = int(round(t0 / dt)), int(round(t1 / dt))
        np.testing.assert_allclose(xs[i1] - xs[i0], plan.step_displacement(label), atol=5e-3)
    assert np.all(np.linalg.norm(fs, axis=1) <= 150.0 + 1e-9)
    # resting between carry and lower: the demonstrator just holds the weight share
    t_mid = 0.5 * (plan.segments[4].t_start + plan.segments[4].t_end)
    i = int(round(t_mid / dt))
    assert fs[i, 2] == pytest.approx(0.5 * mass * G, abs=0.5)
    np.testing.assert_allclose(fs[i, :2], 0.0, atol=0.5)
    assert logs[i]["phase"] == "rest"
    assert logs[int(round(np.mean(plan.step_bounds("carry")) / dt))]["phase"] == "carry"


def test_demonstrator_force_at_reference_is_analytic():
    p = DemonstratorParams(object_mass=3.0, weight_share=0.4, support="always")
    demo = Demonstrator(p, plan=TaskPlan.nominal())
    demo.reset(0, start=np.zeros(3))
    t = np.mean(demo.plan_.step_bounds("lift"))
    x, v, a = demo.reference(t)
    f, _ = demo.step(t, 0.01, (x, v))
    expect = LAMBDA * a + UPSILON * v + np.array([0.0, 0.0, 0.4 * 3.0 * G])
    np.testing.assert_allclose(f, expect, atol=1e-9)
    # the lift speed at mid-lift is 15/8 * 0.16 / 3 m/s: ~40 N of admittance damping in z
    assert v[2] == pytest.approx(15 / 8 * 0.16 / 3)
    assert UPSILON[2] * v[2] == pytest.approx(40.0, rel=0.01)
    # "task" support: nothing before the lift, full share during the carry
    demo2 = Demonstrator(DemonstratorParams(object_mass=3.0), plan=TaskPlan.nominal())
    assert demo2.support_force(0.5) == 0.0
    assert demo2.support_force(np.mean(demo2.plan_.step_bounds("carry"))) == pytest.approx(
        0.5 * 3.0 * G
    )
    assert demo2.support_force(demo2.plan_.duration + 1.0) == 0.0


def test_same_seed_shares_the_plan_and_repeats():
    d1, d2, c1 = Demonstrator(), Demonstrator(), CoCarrier()
    for person in (d1, d2, c1):
        person.reset(21)
    for a, b in ((d1.plan_, d2.plan_), (d1.plan_, c1.plan_)):
        for sa, sb in zip(a.segments, b.segments, strict=True):
            assert sa.t_end == sb.t_end
            np.testing.assert_array_equal(sa.end, sb.end)
    d3 = Demonstrator()
    d3.reset(22)
    assert d3.plan_.segments[1].t_end != d1.plan_.segments[1].t_end

    def forces(seed):
        demo = Demonstrator(DemonstratorParams(force_noise=1.0))
        demo.reset(seed)
        return run_admittance(demo, dt=0.01)[1]

    np.testing.assert_array_equal(forces(8), forces(8))
    assert not np.array_equal(forces(8), forces(9))


def test_cocarrier_at_its_reference_only_supports_weight():
    co = CoCarrier(CoCarrierParams(object_mass=5.0, weight_share=0.6), plan=TaskPlan.nominal())
    co.reset(0, start=np.array([1.0, 0.0, 0.75]))
    t = np.mean(co.plan_.step_bounds("carry"))
    x, v, _ = co.reference(t)
    f, lg = co.step(t, 0.01, (x, v))
    np.testing.assert_allclose(f, [0.0, 0.0, 0.6 * 5.0 * G], atol=1e-9)
    assert lg["phase"] == "carry"
    # its plan is the demonstrator's, delayed by `delay`
    demo_plan = TaskPlan.nominal()
    np.testing.assert_allclose(
        x - co.start_, demo_plan.reference(t - co.params.delay)[0], atol=1e-12
    )


def test_cocarrier_follows_compliantly():
    """Follower axes: the hand trails by v * lag, so the steady drag is k_f * v * lag."""
    p = CoCarrierParams(follow_axes=(True, True, False), support="always")
    co = CoCarrier(p)
    co.reset(0)
    dt, v = 0.005, np.array([0.1, -0.05, 0.0])
    x = np.array([1.0, 0.0, 0.75])
    for i in range(400):
        f, lg = co.step(i * dt, dt, (x, v))
        x = x + v * dt
    drag = -p.follow_stiffness * v[:2] * p.follow_lag
    np.testing.assert_allclose(f[:2], drag, rtol=0.02)
    np.testing.assert_allclose(lg["v_ref"][:2], v[:2], rtol=0.02)


vec3 = st.lists(st.floats(-10.0, 10.0, allow_nan=False), min_size=3, max_size=3)


@settings(max_examples=50, deadline=None)
@given(
    states=st.lists(st.tuples(vec3, vec3, st.floats(-2.0, 40.0)), min_size=1, max_size=15),
    fmax=st.floats(10.0, 300.0),
    mass=st.floats(0.0, 20.0),
    noise=st.floats(0.0, 10.0),
    follow=st.tuples(st.booleans(), st.booleans(), st.booleans()),
    seed=st.integers(0, 2**31),
)
def test_forces_within_bounds(states, fmax, mass, noise, follow, seed):
    demo = Demonstrator(DemonstratorParams(force_max=fmax, object_mass=mass, force_noise=noise))
    co = CoCarrier(
        CoCarrierParams(force_max=fmax, object_mass=mass, force_noise=noise, follow_axes=follow)
    )
    for person in (demo, co):
        person.reset(seed)
        for pos, vel, t in states:
            f, lg = person.step(t, 0.01, (pos, vel))
            assert f.shape == (3,) and np.all(np.isfinite(f))
            assert np.linalg.norm(f) <= fmax * (1 + 1e-12)
            assert lg["phase"] in ("rest", "lift", "carry", "lower")


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: ComanipTaskParams(lift_height=0.0), "lift_height"),
        (lambda: ComanipTaskParams(carry_xy=(0.0, 0.0)), "carry_xy"),
        (lambda: ComanipTaskParams(carry_duration=-8.0), "carry_duration"),
        (lambda: ComanipTaskParams(pause_range=(1.0, 0.5)), "pause_range[1]"),
        (lambda: ComanipTaskParams(duration_jitter=0.7), "duration_jitter"),
        (lambda: DemonstratorParams(weight_share=1.5), "weight_share"),
        (lambda: DemonstratorParams(support="sometimes"), "support"),
        (lambda: DemonstratorParams(assumed_damping=(200.0, -1.0, 400.0)), "assumed_damping"),
        (lambda: DemonstratorParams(force_max=0.0), "force_max"),
        (lambda: DemonstratorParams(feedforward_gain=3.0), "feedforward_gain"),
        (lambda: CoCarrierParams(follow_axes=(1, 0, 0)), "follow_axes"),
        (lambda: CoCarrierParams(follow_lag=0.0), "follow_lag"),
        (lambda: CoCarrierParams(delay=-0.1), "delay"),
        (lambda: CoCarrierParams(object_mass=-1.0), "object_mass"),
        (lambda: Demonstrator(plan="fast"), "plan"),
    ],
)
def test_bad_parameters_raise(make, name):
    with pytest.raises(ParameterError) as info:
        make()
    assert info.value.name == name
    assert name in str(info.value)


def test_reference_needs_a_start():
    demo = Demonstrator()
    with pytest.raises(RuntimeError, match="start"):
        demo.reference(1.0)
    with pytest.raises(ParameterError, match="robot_state.position"):
        demo.step(0.0, 0.01, (np.full(3, np.inf), np.zeros(3)))


@pytest.mark.parametrize("moving_until", [0.0, 2.0])
def test_cocarrier_waits_for_the_carry_before_lowering(moving_until):
    """Following in x, y: the plan's lower starts only once the object rests horizontally."""
    plan = TaskPlan.nominal()
    t_lower, t_end = plan.step_bounds("lower")
    p = CoCarrierParams(follow_axes=(True, True, False), support="always", delay=0.0)
    co = CoCarrier(p, plan=plan)
    co.reset(0, start=np.array([1.0, 0.0, 0.75]))
    dt = 0.01
    x = np.array([1.0, 0.0, 0.75])
    z_ref = []
    for i in range(int((t_end + moving_until + 1.0) / dt)):
        t = i * dt
        v = np.array([0.1, 0.0, 0.0]) if t < t_lower + moving_until else np.zeros(3)
        z_ref.append((t, co.step(t, dt, (x, v)).log["p_ref"][2]))
        x = x + v * dt
    z_carry = next(z for t, z in z_ref if t >= t_lower - 0.1)
    first_lower = next(t for t, z in z_ref if t >= t_lower - 0.1 and z < z_carry - 1e-6)
    # the lower starts when the object stops (or on time if it already rests)
    assert first_lower == pytest.approx(t_lower + moving_until, abs=0.05)  # min-jerk onset
    # without waiting, the plan's own timing
    co2 = CoCarrier(replace(p, wait_speed=math.inf), plan=plan)
    co2.reset(0, start=np.array([1.0, 0.0, 0.75]))
    moving = (x, np.array([0.1, 0.0, 0.0]))
    assert co2.step(t_lower + 0.5, dt, moving).log["p_ref"][2] < z_carry - 1e-3
    with pytest.raises(ParameterError, match="wait_speed"):
        CoCarrierParams(wait_speed=0.0)


def test_cocarrier_lowers_with_the_object_not_ahead_of_it():
    """Following in x, y and planning z: while the robot still holds the object up, the
    co-carrier's plan waits with at least ``keep_fraction`` of their share lifted; without the
    reaction their hand runs ahead and lets the weight drop onto the robot. Once the object
    comes down with them, their plan goes on to its end."""
    plan = TaskPlan.nominal()
    t_lower, t_end = plan.step_bounds("lower")
    p = CoCarrierParams(follow_axes=(True, True, False), support="always", delay=0.0)
    share = p.weight_share * p.object_mass * p.gravity
    dt, x0 = 0.01, np.array([1.0, 0.0, 0.75])

    def lifts(params, follow_from):
        co = CoCarrier(params, plan=plan)
        co.reset(0, start=x0.copy())
        x, out = x0.copy(), []
        for i in range(int((t_end + 6.0) / dt)):
            t = i * dt
            v = np.zeros(3)
            if t < t_lower or t >= follow_from:  # the end follows the hand's reference
                v[2] = float(np.clip((co.reference(t)[0][2] - x[2]) / 0.1, -0.1, 0.1))
            # (from the lower's start until follow_from the robot holds the object up)
            out.append((t, co.step(t, dt, (x, v)).force[2], co.reference(t)[0][2]))
            x = x + v * dt
        return out

    held = lifts(p, math.inf)  # the robot never lowers
    lowering = [f for t, f, _ in held if t_lower <= t]
    assert min(lowering) >= p.keep_fraction * share - 0.5
    ahead = lifts(replace(p, keep_fraction=0.0), math.inf)
    assert min(f for t, f, _ in ahead if t >= t_lower) < 0.1 * share
    moving = lifts(p, t_lower + 1.0)  # the robot lowers one second late
    assert moving[-1][2] == pytest.approx(x0[2], abs=1e-3)  # the plan reached its end
    with pytest.raises(ParameterError, match="keep_fraction"):
        CoCarrierParams(keep_fraction=1.0)
