"""Co-manipulation grip loss: the monitor on synthetic wrenches, the simulated co-carrier letting
go, and the closed loop (detect, hold, lower slowly, rest) at 1 and 5 kg (docs/safety.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_assist.core.errors import ParameterError
from wmm_assist.safety.base import Observation
from wmm_assist.safety.comanip import LoadGripLoss, LoadGripLossParams
from wmm_assist.sim.people.cocarrier import CoCarrier, CoCarrierParams
from wmm_assist.skills.comanip.grip_loss import GripLossReactionParams

DT = 0.01
G = 9.81


def run_monitor(h, mass=3.0, share=0.42):
    """Feed the support trace ``h`` (N) as world f_z = h - m g; the first fault time or NaN."""
    mon = LoadGripLoss(LoadGripLossParams(mass * G, share * mass * G))
    obs = Observation()
    for k, hk in enumerate(h):
        obs.t = k * DT
        obs.wrench = (0.0, 0.0, float(hk) - mass * G, 0.0, 0.0, 0.0)
        f = mon.check(obs)
        if f is not None:
            assert f.code == "grip_loss"
            return obs.t
    return math.nan


H0 = 0.58 * 3.0 * G  # the co-carrier's share of a 3 kg object, N


def test_grip_loss_detected_within_lost_time():
    rng = np.random.default_rng(0)
    h = np.r_[np.full(300, H0), np.zeros(200)] + rng.normal(0.0, 0.5, 500)
    t = run_monitor(h)
    assert 3.0 + 0.3 - 1e-9 <= t <= 3.0 + 0.3 + 2 * DT


def test_swinging_object_after_the_release_is_still_detected():
    # the released object bounces: the support crosses the lost threshold back and forth
    k = np.arange(200)
    swing = 0.3 * H0 * np.sin(2 * np.pi * k * DT / 0.3) * np.exp(-k * DT / 0.5)
    t = run_monitor(np.r_[np.full(300, H0), swing])
    assert t <= 3.0 + 0.5


def test_normal_carry_lift_start_and_lower_not_flagged():
    rng = np.random.default_rng(1)
    ramp = np.linspace(0.0, H0, 50)  # lift start: the person takes their share
    carry = np.full(800, H0) + rng.normal(0.0, 0.8, 800)
    # lower: the person lowers their end later than the robot: support dips to 0.4 h0
    dip = H0 * (1.0 - 0.6 * np.sin(np.linspace(0.0, np.pi, 150)))
    assert math.isnan(run_monitor(np.r_[np.zeros(30), ramp, carry, dip, carry]))
    # a short dip below the lost level (0.1 s) is not a release
    assert math.isnan(run_monitor(np.r_[carry, np.zeros(10), carry]))


def test_a_person_pressing_their_end_down_is_no_release():
    # the co-carrier starts their lower early and presses down: the support goes through zero
    # to -0.7 h0 within 0.3 s and stays there (seen at 1 kg, comanip seed 9)
    rng = np.random.default_rng(2)
    press = np.r_[np.linspace(H0, -0.7 * H0, 30), np.full(200, -0.7 * H0)]
    h = np.r_[np.full(300, H0), press] + rng.normal(0.0, 0.3, 530)
    assert math.isnan(run_monitor(h))


def test_never_armed_never_flagged_and_bad_params():
    assert math.isnan(run_monitor(np.zeros(500)))  # nobody ever held it
    with pytest.raises(ParameterError, match="robot_load"):
        LoadGripLossParams(10.0, 12.0)
    with pytest.raises(ParameterError, match="lost_fraction"):
        LoadGripLossParams(10.0, 5.0, held_fraction=0.3, lost_fraction=0.5)
    with pytest.raises(ParameterError, match="descent_speed"):
        GripLossReactionParams(descent_speed=0.0)


def test_cocarrier_lets_go_at_the_time_or_travel():
    co = CoCarrier(CoCarrierParams(object_mass=2.0, support="always", release_time=0.5))
    co.reset(0)
    forces, events = [], []
    for k in range(100):
        out = co.step(k * DT, DT, (np.zeros(3), np.zeros(3)))
        forces.append(out.force)
        events += list(out.log.get("events", ()))
    forces = np.asarray(forces)
    assert forces[40, 2] > 5.0 and np.all(forces[50:] == 0.0)
    assert events == ["release"] and co.released_at == pytest.approx(0.5)
    co = CoCarrier(CoCarrierParams(object_mass=2.0, support="always", release_travel=0.3))
    co.reset(0)
    assert np.any(co.step(0.0, DT, (np.zeros(3), np.zeros(3))).force != 0.0)
    assert np.all(co.step(DT, DT, (np.array([0.2, 0.25, 0.0]), np.zeros(3))).force == 0.0)
    with pytest.raises(ParameterError, match="release_time"):
        CoCarrierParams(release_time=-1.0)


# -- closed loop -------------------------------------------------------------------------------
SHARES = {1.0: 0.50, 5.0: 0.37}
RELEASE = 7.0  # s: mid-carry (the carry runs from about 3.6-4.3 s to 11 s)


@pytest.fixture(scope="module")
def lab():
    from wmm_assist.experiments.comanip.config import ComanipConfig
    from wmm_assist.experiments.comanip.run import _learn, demo_seed, learn_params
    from wmm_assist.experiments.comanip.scenario import _rig, demonstrate, start_configuration
    from wmm_assist.robot.model import WmmModel

    cfg = ComanipConfig(n_demos=2, start="initial", demo_tail=0.5,
                        cocarrier_release_time=RELEASE)  # fmt: skip
    model = WmmModel(end_effector="attachment")
    q0, _ = start_configuration(cfg, model)
    out = {}
    for mass, share in SHARES.items():
        rig = _rig(cfg, mass)
        demos = [demonstrate(cfg, rig, model, q0, mass, share, demo_seed(0, mass, i))[0]
                 for i in range(cfg.n_demos)]  # fmt: skip
        out[mass] = (cfg, rig, model, q0, _learn(demos, learn_params(cfg, mass, share)), share)
    return out


def reproduce_with_release(lab, mass):
    from wmm_assist.experiments.comanip.scenario import reproduce

    cfg, rig, model, q0, skill, share = lab[mass]
    return reproduce(cfg, rig, model, q0, skill, mass, share, 7)


def _event_time(rec, name):
    return next((t for t, n, _ in rec.events if n == name), math.nan)


def _check_limits(rec, ctl):
    cmd = np.column_stack([rec[f"cmd_joint_{j}"] for j in range(1, 8)])
    assert np.isfinite(cmd).all()
    assert np.all(np.abs(cmd) <= ctl.velocity_limits[4:] + 1e-9)
    acc = np.abs(np.diff(cmd, axis=0)) / DT
    assert acc.max() <= ctl.params.safety.joint_accel_max * (1 + 1e-6)


@pytest.mark.slow
def test_closed_loop_grip_loss_1kg_hold_then_lower_to_rest(lab):
    rec, ctl = reproduce_with_release(lab, 1.0)
    assert _event_time(rec, "cocarrier:release") == pytest.approx(RELEASE, abs=DT)
    t_fault = _event_time(rec, "safety:grip_loss")
    assert RELEASE < t_fault <= RELEASE + 1.0  # detected within 1 s of the release
    assert ctl.fault == "grip_loss" and ctl.mode == "grip_rest"
    assert math.isnan(_event_time(rec, "comanip:capacity"))  # the arm could hold it alone
    t = np.asarray(rec["t"])
    mode = np.asarray(rec["ctrl_mode"])
    # the state machine is in the log: hold, lower, rest, in that order
    seen = [m for m in (5.0, 6.0, 7.0) if np.any(mode == m)]
    assert seen == [5.0, 6.0, 7.0]
    assert np.all(np.diff(np.flatnonzero(mode >= 5.0)) == 1)
    _check_limits(rec, ctl)
    v = np.column_stack([rec["tool_vx"], rec["tool_vy"], rec["tool_vz"]])
    speed = np.linalg.norm(v, axis=1)
    assert speed.max() <= ctl.params.linear_speed_max
    lowering = mode >= 6.0
    descent = ctl.grip.params.descent_speed
    assert np.all(-np.asarray(rec["tool_vz"])[lowering] <= descent + 0.01)  # slow, never dropped
    z = np.asarray(rec["tool_z"])
    z_rel = float(np.interp(RELEASE, t, z))
    assert z[-1] < z_rel - 0.1  # lowered (to the emulated table at the start height)
    assert z[-1] >= z[0] - 0.01  # not below the support
    assert speed[-20:].max() < 0.01  # resting
    assert np.all(np.asarray(rec["cmd_joint_1"])[-10:] == 0.0)  # released and stopped


@pytest.mark.slow
def test_closed_loop_grip_loss_5kg_detected_within_limits(lab):
    rec, ctl = reproduce_with_release(lab, 5.0)
    # the check before the carry said so on the first tick (the experiment's policy: warn)
    assert _event_time(rec, "comanip:capacity") == pytest.approx(float(rec["t"][0]), abs=0.02)
    assert ctl.carry_capacity.holdable_ < 2.0
    # the arm cannot hold 5 kg alone: the object falls, and the falling load's catch (about
    # 180 N) trips the tool-force limit before the support reads as let go (it reads as pressed
    # down, which is no release): the first stop, whichever it is, comes within 1 s
    codes = ("safety:grip_loss", "safety:tool_force", "safety:force_step")
    times = [t for t in (_event_time(rec, c) for c in codes) if not math.isnan(t)]
    t_fault = min(times, default=math.nan)
    assert RELEASE < t_fault <= RELEASE + 1.0
    assert ctl.fault in ("grip_loss", "tool_force", "force_step")
    _check_limits(rec, ctl)  # every command finite and within the joint limits


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured: the simulated arm cannot hold 5 kg on a 1 m "
                   "object alone (the check before the carry: about 1.2 kg at this start; "
                   "test_carry_capacity.py); joint 2 reaches its 40 N m limit within 0.1 s of "
                   "the release and the object falls (docs/safety.md, NOT covered)")  # fmt: skip
def test_closed_loop_grip_loss_5kg_object_not_dropped(lab):
    rec, ctl = reproduce_with_release(lab, 5.0)
    assert -np.min(np.asarray(rec["tool_vz"])) <= 0.1


@pytest.mark.slow
def test_the_posture_term_keeps_the_holdable_mass_near_the_start(lab):
    """The check before the carry is made once, at the start pose; it is not optimistic: through
    lift and carry (up to the release) the mass the arm could hold alone never falls below it
    by more than 5 % (the null-space term of eq 9 raises it: 1.23 -> about 1.49 kg here)."""
    from wmm_assist.robot.holding import holdable_mass

    rec, ctl = reproduce_with_release(lab, 1.0)
    cap = ctl.carry_capacity
    model = lab[1.0][2]
    t = np.asarray(rec["t"])
    cols = ["base_x", "base_y", "base_yaw"] + [f"joint_{j}" for j in range(1, 8)]
    q = np.column_stack([rec[c] for c in cols])
    held = [holdable_mass(model, qk, cap.limits, cap.params.object_com)
            for qk in q[(t < RELEASE)][::20]]  # fmt: skip
    assert cap.holdable_ == pytest.approx(held[0], rel=1e-3)  # the first logged pose
    assert min(held) >= 0.95 * held[0]
    assert max(held) > 1.1 * held[0]  # eq 9 at work: the capability rises along the task
