"""The safety layer inside the walker controller, every mode: bad data, a bag, limits, latch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_assist.core.types import RobotState, WrenchSample
from wmm_assist.io.recording import Recording
from wmm_assist.robot import presets
from wmm_assist.robot.model import WmmModel
from wmm_assist.skills.walker import WalkerController, learn_from_recordings

MODEL = WmmModel(end_effector="walker")
DT = 0.01
Q = presets.q_full(presets.WALKER_ARM_Q)
TOOL_POS, TOOL_ROT = MODEL.fk(Q, "tool")


def state(t, w, q=Q, q_dot=None, stamp=None):
    w = None if w is None else np.asarray(w, dtype=float) if not isinstance(w, list) else w
    sample = None if w is None else WrenchSample(t if stamp is None else stamp, w)
    return RobotState(
        t=t, q=q, q_dot=np.zeros(10) if q_dot is None else q_dot, wheel_rates=np.zeros(4),
        arm_torque=np.zeros(7), wrench=sample, wrench_world=w, sensor_rot=np.eye(3),
        tool_pos=TOOL_POS, tool_rot=TOOL_ROT, tool_vel=np.zeros(6),
    )  # fmt: skip


def person(t, rng, push=15.0, load=10.0):
    ph = math.sin(2 * math.pi * t / 2.25)
    n = rng.normal(0, 0.2, 6)
    return np.array([push + 5 * ph + n[0], n[1], -(load + 3 * ph) + n[2], 0, 0, 0.05 * n[5]])


@pytest.fixture(scope="module")
def gait_model():
    t = np.arange(0.0, 15.0, DT)
    T, v, a = 2.25, 0.1741, 0.3
    x = v * t - v * a * T / (2 * np.pi) * (np.cos(2 * np.pi * t / T) - 1.0)
    rec = Recording({"t": t, "base_x": x, "fx": 10 + 0 * t, "fz": -10 + 0 * t})
    return learn_from_recordings([rec])


def controllers(gait_model):
    return {m: WalkerController(m, robot_model=MODEL, model=gait_model if m == "dmp" else None)
            for m in ("vac", "conventional", "learning", "dmp")}  # fmt: skip


@pytest.mark.parametrize("mass", [0.25, 1.0])
def test_bag_does_not_drive_the_dmp_walker(gait_model, mass):
    """A bag on the handle (f_x = 0, f_z = -m g): nobody holds it, the walker never moves."""
    ctrl = WalkerController("dmp", robot_model=MODEL, model=gait_model)
    rng = np.random.default_rng(0)
    for k in range(3000):
        w = np.array([0.0, 0.0, -9.81 * mass, 0, 0, 0]) + rng.normal(0, 0.2, 6)
        c = ctrl.step(DT, state(k * DT, w))
        assert np.all(c.wheel_rates == 0.0)
    assert ctrl.signals()["hands_on"] == 0.0


def test_nan_joint_state_and_malformed_wrench_give_a_safe_command(gait_model):
    rng = np.random.default_rng(1)
    bad_q = Q.copy()
    bad_q[5] = math.nan
    bad_inputs = [
        lambda t: state(t, person(t, rng), q=bad_q),
        lambda t: state(t, person(t, rng), q_dot=np.full(10, math.nan)),
        lambda t: state(t, person(t, rng)[:5]),
        lambda t: state(t, ["a", 0, 0, 0, 0, 0]),
        lambda t: state(t, np.zeros((2, 6))),
        lambda t: state(t, person(t, rng), q=np.zeros(3)),
        lambda t: state(t, person(t, rng), stamp=math.nan),
    ]
    for make_bad in bad_inputs:
        for ctrl in controllers(gait_model).values():
            for k in range(300):
                ctrl.step(DT, state(k * DT, person(k * DT, rng)))
            assert ctrl.signals()["cmd_vx"] > 0.02
            cmds = [ctrl.step(DT, make_bad(3.0 + k * DT)) for k in range(20)]
            for c in cmds:
                assert np.all(np.isfinite(c.wheel_rates)) and np.all(c.arm_rates == 0.0)
            assert np.all(cmds[-1].wheel_rates == 0.0)  # standstill within 100 ms
            assert any(e[1].startswith("safety:") for e in ctrl.events)


def test_every_mode_within_limits(gait_model):
    """Person-like pushes with random spikes up to 499 N: every command inside the limits."""
    rng = np.random.default_rng(2)
    for mode, ctrl in controllers(gait_model).items():
        lim = ctrl.limits
        prev = np.zeros(3)
        for k in range(1500):
            t = k * DT
            w = person(t, rng, push=20.0)
            if rng.random() < 0.01:
                w[int(rng.integers(0, 3))] += rng.uniform(-499, 499)
            if k % 400 == 399:
                ctrl.request_reset()
            c = ctrl.step(DT, state(t, w))
            sig = ctrl.signals()
            v = np.array([sig["cmd_vx"], sig["cmd_vy"], sig["cmd_wz"]])
            assert lim.within(v), (mode, k, v)
            if sig["guard_mode"] == 0.0:
                assert np.all(np.abs(v - prev) <= np.array(lim.accel) * DT + 1e-9), (mode, k)
            assert np.max(np.abs(c.wheel_rates)) <= lim.wheel_speed_max + 1e-9
            prev = v


def test_stop_latches_until_reset_in_dmp_mode(gait_model):
    ctrl = WalkerController("dmp", robot_model=MODEL, model=gait_model)
    rng = np.random.default_rng(3)
    for k in range(400):
        ctrl.step(DT, state(k * DT, person(k * DT, rng)))
    assert ctrl.signals()["cmd_vx"] > 0.05
    for k in range(30):  # stumble
        ctrl.step(
            DT, state(4.0 + k * DT, np.array([0.0, 0, -55.0, 0, 0, 0]) + rng.normal(0, 0.2, 6))
        )
    vx = []
    for k in range(500):  # normal load again: stays stopped (no self-release)
        ctrl.step(DT, state(4.3 + k * DT, person(4.3 + k * DT, rng)))
        vx.append(ctrl.signals()["cmd_vx"])
    assert all(v == 0.0 for v in vx[10:])
    assert ctrl.signals()["dmp_delta2"] == 1.0
    ctrl.request_reset()
    vx = []
    for k in range(400):
        ctrl.step(DT, state(9.3 + k * DT, person(9.3 + k * DT, rng)))
        vx.append(ctrl.signals()["cmd_vx"])
    assert max(vx) > 0.05
    lim = ctrl.limits
    n_soft = int(lim.soft_time / DT) - 1
    assert np.max(np.diff(vx[:n_soft])) <= lim.soft_factor * lim.accel_x * DT + 1e-12  # soft
    names = [e[1] for e in ctrl.events]
    assert "safety:heavy_lean" in names and "safety:reset" in names
