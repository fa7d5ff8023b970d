"""The safety monitors inside the co-manipulation controller: every bad input gives a finite
command that stops, never an exception; the command's wheel rates respect the base's limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_assist.core.types import RobotState, WrenchSample
from wmm_assist.robot.model import WmmModel
from wmm_assist.robot.presets import COMANIP_ARM_Q, q_full
from wmm_assist.skills.comanip import ComanipController, ControlParams

DT = 0.01


@pytest.fixture(scope="module")
def wmm():
    return WmmModel(end_effector="attachment")


def state(wmm, t, f, *, stamp=None, q=None, tau=None, flag=False, sensor=None):
    q = q_full(COMANIP_ARM_Q) if q is None else q
    qq = np.where(np.isfinite(q), q, 0.0)
    p, R = wmm.fk(qq, "tool")
    w = np.concatenate((np.asarray(f, dtype=float), np.zeros(3))) if len(f) == 3 else f
    sample = WrenchSample(t if stamp is None else stamp, w if sensor is None else sensor, flag)
    return RobotState(
        t=t, q=q, q_dot=np.zeros(10), wheel_rates=np.zeros(4),
        arm_torque=np.zeros(7) if tau is None else tau, wrench=sample, wrench_world=w,
        sensor_rot=np.eye(3), tool_pos=p, tool_rot=R, tool_vel=np.zeros(6),
    )  # fmt: skip


def live(k, f=(20.0, 0.0, 0.0)):
    """A live sensor: the force plus a small ripple (never bit-constant)."""
    return np.asarray(f) + 0.3 * np.sin(0.7 * k + np.arange(3))


def drive(ctl, wmm, n, t0=0.0, **kw):
    return [ctl.step(DT, state(wmm, t0 + k * DT, live(k), **kw)) for k in range(n)]


BAD = {
    "nan_joint": dict(q=np.where(np.arange(10) == 5, np.nan, q_full(COMANIP_ARM_Q))),
    "stale": dict(stamp=0.0),
    "step_200N": "step",
    "saturated_force": dict(sensor=np.array([500.0, 0, 0, 0, 0, 0])),
    "torque_nan": dict(tau=np.full(7, np.nan)),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_stops_with_a_finite_command(wmm, case):
    ctl = ComanipController(wmm, ControlParams(null_space=False))
    cmds = drive(ctl, wmm, 100)
    assert np.max(np.abs(cmds[-1].wheel_rates)) + np.max(np.abs(cmds[-1].arm_rates)) > 1e-3
    out = []
    for k in range(30):
        t = 2.0 + k * DT
        if BAD[case] == "step":
            f = live(100 + k) + (200.0 if k >= 0 else 0.0)
            out.append(ctl.step(DT, state(wmm, t, f)))
        else:
            out.append(ctl.step(DT, state(wmm, t, live(100 + k), **BAD[case])))
    for c in out:
        assert np.all(np.isfinite(c.wheel_rates)) and np.all(np.isfinite(c.arm_rates))
    assert ctl.mode == "stop"
    assert np.all(out[-1].wheel_rates == 0.0) and np.all(out[-1].arm_rates == 0.0)


def test_malformed_states_never_raise(wmm):
    good = state(wmm, 0.0, live(0))
    variants = [
        dict(q=np.zeros(3)),
        dict(q="abc"),
        dict(tool_pos=None),
        dict(wrench_world=np.zeros(4)),
        dict(wrench_world=["a"] * 6),
        dict(t=math.nan),
    ]
    for v in variants:
        ctl = ComanipController(wmm, ControlParams(null_space=False))
        ctl.step(DT, good)
        fields = {**good.__dict__, **v}
        c = ctl.step(DT, RobotState(**fields))
        assert np.all(np.isfinite(c.wheel_rates)) and ctl.mode == "stop", v


def test_wheel_command_within_the_base_limits(wmm):
    ctl = ComanipController(wmm, ControlParams(null_space=False))
    prev = np.zeros(4)
    base = wmm.spec.base
    for k in range(300):
        f = live(k, (60.0 * math.sin(k / 7.0), 60.0 * math.cos(k / 5.0), 10.0))
        c = ctl.step(DT, state(wmm, k * DT, f))
        assert np.max(np.abs(c.wheel_rates)) <= base.wheel_speed_limit + 1e-9
        assert np.max(np.abs(c.wheel_rates - prev)) <= base.wheel_accel_limit * DT + 1e-9
        prev = c.wheel_rates


FUZZ = ("nan_inf", "beyond_range", "frozen", "dropout", "step_200N", "nan_joint", "malformed")


@pytest.mark.parametrize("cls", FUZZ)
def test_comanip_fuzz_stream(wmm, cls):
    """Seeded fault episodes through the co-manipulation controller: finite commands within
    the wheel and joint limits, standstill within 100 ms of the fault, no resume at all."""
    rng = np.random.default_rng(FUZZ.index(cls))
    ctl = ComanipController(wmm, ControlParams(null_space=False))
    vmax = ctl.velocity_limits
    t_fault = math.nan
    frozen = None
    for k in range(600):
        t = k * DT
        f = live(k, (20.0 * math.sin(k / 40.0), 10.0, 5.0)) + rng.normal(0, 0.2, 3)
        kw: dict = {}
        fault = k >= 300
        if fault:
            if cls == "nan_inf":
                f[int(rng.integers(0, 3))] = rng.choice([math.nan, math.inf, -math.inf])
            elif cls == "beyond_range":
                kw = dict(sensor=np.array([0.0, 0.0, 950.0, 0, 0, 0]), flag=True)
            elif cls == "frozen":
                frozen = f if frozen is None else frozen
                f = frozen
            elif cls == "dropout":
                kw = dict(stamp=3.0 - DT)
            elif cls == "step_200N":
                f = f + np.array([200.0, 0.0, 0.0])
            elif cls == "nan_joint":
                kw = dict(q=np.where(np.arange(10) == 4, np.nan, q_full(COMANIP_ARM_Q)))
        st = state(wmm, t, f, **kw)
        if fault and cls == "malformed":
            st = RobotState(**{**st.__dict__, "wrench_world": np.zeros(int(rng.integers(0, 6)))})
        c = ctl.step(DT, st)
        v = np.concatenate((c.wheel_rates, c.arm_rates))
        assert np.all(np.isfinite(v)) and np.all(np.abs(v) <= vmax + 1e-9), (cls, k)
        if ctl.mode == "stop" and math.isnan(t_fault):
            t_fault = t
        if not math.isnan(t_fault) and t >= t_fault + 0.1 - 1e-9:
            assert np.all(v == 0.0), (cls, k)
    # detected within the frozen window (50 ms) or the staleness age (50 ms) at the latest
    assert 3.0 <= t_fault <= 3.0 + 0.06 + 1e-9, (cls, t_fault)
    assert ctl.mode == "stop"


def _stalled(wmm, t):
    """Joint 2 at its 40 N m limit and sagging at 0.2 rad/s against its command."""
    from dataclasses import replace

    s = state(wmm, t, live(int(round(t / DT))), tau=np.array([0.0, 40.0, 0, 0, 0, 0, 0]))
    q_dot = np.zeros(10)
    q_dot[4] = -0.2
    return replace(s, q_dot=q_dot)


def _stop_time(ctl, wmm, duration):
    for k in range(int(round(duration / DT))):
        ctl.step(DT, _stalled(wmm, k * DT))
        if ctl.mode == "stop":
            return k * DT
    return math.inf


def test_a_stalled_joint_stops_a_reproduction_after_1_s_a_demonstration_after_8(wmm):
    from test_tasks_comanip import plan_recording
    from wmm_assist.skills.comanip import LearnParams, learn_from_recordings

    demo = ComanipController(wmm, ControlParams(null_space=False))
    t_demo = _stop_time(demo, wmm, 9.0)
    assert 8.0 - 1e-6 <= t_demo <= 8.0 + 2 * DT and demo.fault == "torque_saturation"
    recs = [plan_recording(s)[0] for s in range(3)]
    skill = learn_from_recordings(recs, LearnParams(mass=1.0, static_load=(0.0, 0.0, -4.9)))
    rep = ComanipController(wmm, ControlParams(null_space=False), skill=skill)
    t_rep = _stop_time(rep, wmm, 2.0)
    assert 1.0 - 1e-6 <= t_rep <= 1.0 + 2 * DT and rep.fault == "torque_saturation"


def test_longest_stall_on_a_recording_with_known_stalls():
    from wmm_assist.experiments.comanip.torque_stall import longest_stall_s
    from wmm_assist.io.recording import Recording

    t = np.arange(0.0, 5.0, DT)
    cols = {"t": t}
    for i in range(1, 8):
        cols[f"tau_{i}"] = np.zeros_like(t)
        cols[f"joint_{i}"] = np.zeros_like(t)
        cols[f"cmd_joint_{i}"] = np.zeros_like(t)
    at_limit = (t >= 1.0) & (t < 1.7)  # joint 2 at its limit for 0.7 s ...
    cols["tau_2"] = np.where(at_limit, -40.0, 5.0)
    cols["cmd_joint_2"] = np.where((t >= 1.2) & (t < 1.6), 0.3, 0.0)  # ... missing it 0.4 s
    cols["tau_6"] = np.where(t >= 3.0, 16.0, 0.0)  # at its limit, but following its command
    assert longest_stall_s(Recording(cols)) == pytest.approx(0.4, abs=1e-9)
    cols["cmd_joint_2"] = np.where((t >= 1.2) & (t < 1.6), 0.04, 0.0)  # within the 0.05 lag
    assert longest_stall_s(Recording(cols)) == 0.0
