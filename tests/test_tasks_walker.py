"""The walker task controller: frames, eq 2 on the base only, safety, DMP mode, learning."""

import math
from dataclasses import replace

import numpy as np
import pytest

from wmm_assist.core.errors import ParameterError, RecordingError
from wmm_assist.core.types import RobotState, WrenchSample
from wmm_assist.io.recording import Recording
from wmm_assist.robot import presets
from wmm_assist.robot.model import WmmModel
from wmm_assist.safety import HandsOnParams, WalkerSafetyParams
from wmm_assist.skills.walker import WalkerController, WalkerDmpOptions, learn_from_recordings

MODEL = WmmModel(end_effector="walker")
#: These tests feed constant, noise-free wrenches, which the safety layer rejects as a frozen
#: signal and as a hand that is not alive (a bag or a tare error, issue 13); the monitors that
#: need a live signal are off here (tests/test_safety_walker.py covers them).
CONST = WalkerSafetyParams(
    frozen_check=False, bias_check=False, hands_on=HandsOnParams(require_live=False)
)
NO_FALLS = replace(CONST, falls_check=False)


def make_state(t, wrench_world, yaw=0.0, stamp=None):
    q = presets.q_full(presets.WALKER_ARM_Q, base=(0.3, -0.2, yaw))
    pos, rot = MODEL.fk(q, "tool")
    w = None if wrench_world is None else np.asarray(wrench_world, float)
    sample = None if w is None else WrenchSample(t if stamp is None else stamp, w.copy())
    return RobotState(
        t=t,
        q=q,
        q_dot=np.zeros(10),
        wheel_rates=np.zeros(4),
        arm_torque=np.zeros(7),
        wrench=sample,
        wrench_world=w,
        sensor_rot=np.eye(3),
        tool_pos=pos,
        tool_rot=rot,
        tool_vel=np.zeros(6),
    )


def run_const(ctrl, wrench, n=300, yaw=0.0, dt=0.01):
    cmds = []
    for k in range(n):
        cmds.append(ctrl.step(dt, make_state(k * dt, wrench, yaw)))
    return cmds


def test_forward_push_moves_handle_forward_with_base_only():
    ctrl = WalkerController("vac", robot_model=MODEL, safety=CONST)
    yaw = 0.7
    f_world = np.array([20.0 * math.cos(yaw), 20.0 * math.sin(yaw), -10.0, 0.0, 0.0, 0.0])
    cmds = run_const(ctrl, f_world, yaw=yaw)
    sig = ctrl.signals()
    # rotated into the base frame: all push along base x
    assert sig["fx_base"] == pytest.approx(20.0, abs=1e-9)
    assert sig["fy_base"] == pytest.approx(0.0, abs=1e-9)
    # the wheels realise the commanded handle velocity (eq 1 applied to the command)
    q = make_state(0.0, f_world, yaw).q
    v = np.concatenate((cmds[-1].wheel_rates, cmds[-1].arm_rates))
    xdot = MODEL.jacobian(q, "tool")[[0, 1, 5]] @ v
    vx = sig["cmd_vx"]
    np.testing.assert_allclose(
        xdot, [vx * math.cos(yaw), vx * math.sin(yaw), sig["cmd_wz"]], atol=1e-9
    )
    assert vx > 0.05
    for c in cmds:
        assert np.all(c.arm_rates == 0.0)


def test_leaning_slows_proposed_not_conventional():
    push = [20.0, 0.0, -10.0, 0, 0, 0]
    lean = [20.0, 0.0, -40.0, 0, 0, 0]
    v = {}
    for mode in ("vac", "conventional"):
        for name, w in (("light", push), ("heavy", lean)):
            ctrl = WalkerController(mode, robot_model=MODEL, safety=CONST)
            run_const(ctrl, w)
            v[mode, name] = ctrl.signals()["cmd_vx"]
    assert v["vac", "heavy"] < v["vac", "light"] - 0.05
    assert v["conventional", "heavy"] == pytest.approx(v["conventional", "light"], abs=1e-12)


def test_torque_taken_about_the_handle_centre():
    # a lateral force at the handle centre has no yaw torque about it (the sensor sees r x f)
    ctrl = WalkerController("vac", robot_model=MODEL, safety=CONST)
    st = make_state(0.0, np.zeros(6))
    p_s = MODEL.fk(st.q, "ft_sensor")[0]
    r = st.tool_pos - p_s
    f = np.array([0.0, 8.0, -10.0])
    w = np.concatenate((f, np.cross(r, f)))  # wrench of f at the tool, expressed at the sensor
    run_const(ctrl, w, n=5)
    assert ctrl.signals()["tz_base"] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("mode", ["vac", "conventional", "learning"])
def test_nan_sample_never_gives_nan_command(mode):
    ctrl = WalkerController(mode, robot_model=MODEL, safety=CONST)
    run_const(ctrl, [25.0, 3.0, -10.0, 0, 0, 0.5], n=100)
    assert ctrl.signals()["cmd_vx"] > 0.0
    bad = [math.nan, 0.0, -10.0, 0, 0, 0]
    cmds = [ctrl.step(0.01, make_state(1.0 + 0.01 * k, bad)) for k in range(40)]
    for c in cmds:
        assert np.all(np.isfinite(c.wheel_rates)) and np.all(c.arm_rates == 0.0)
    np.testing.assert_array_equal(cmds[-1].wheel_rates, np.zeros(4))  # stopped
    assert ctrl.signals()["guard_mode"] == 2.0
    assert any("stopping" in e[1] for e in ctrl.events)


def test_stale_sample_stops():
    ctrl = WalkerController("vac", robot_model=MODEL, safety=CONST)
    run_const(ctrl, [25.0, 0, -10.0, 0, 0, 0], n=100)
    for k in range(40):
        c = ctrl.step(0.01, make_state(2.0 + 0.01 * k, [25.0, 0, -10.0, 0, 0, 0], stamp=1.0))
    np.testing.assert_array_equal(c.wheel_rates, np.zeros(4))


def test_no_sample_yet_stands_still():
    ctrl = WalkerController("vac", robot_model=MODEL, safety=CONST)
    c = ctrl.step(0.01, make_state(0.0, None))
    np.testing.assert_array_equal(c.wheel_rates, np.zeros(4))
    assert not ctrl.events


def test_velocity_limit_respected_for_huge_push():
    ctrl = WalkerController("vac", robot_model=MODEL, safety=CONST)
    run_const(ctrl, [450.0, 0, -5.0, 0, 0, 0], n=500)
    assert abs(ctrl.signals()["cmd_vx"]) <= ctrl.limits.v_forward + 1e-12


def test_bad_mode_and_missing_model():
    with pytest.raises(ParameterError, match="mode"):
        WalkerController("fast", robot_model=MODEL, safety=CONST)
    with pytest.raises(ParameterError, match="model"):
        WalkerController("dmp", robot_model=MODEL, safety=CONST)


def synthetic_recording(T=2.25, v=0.1741, a=0.3, duration=15.0, dt=0.01):
    t = np.arange(0.0, duration, dt)
    x = v * t - v * a * T / (2 * np.pi) * (np.cos(2 * np.pi * t / T) - 1.0)
    vx = v * (1 + a * np.sin(2 * np.pi * t / T))
    return Recording({"t": t, "base_x": x, "base_vx": vx, "fx": 10 + 0 * t, "fz": -10 + 0 * t})


@pytest.fixture(scope="module")
def gait_model():
    return learn_from_recordings([synthetic_recording(), synthetic_recording(duration=12.0)])


def test_learn_from_recordings_and_paths(tmp_path, gait_model):
    assert gait_model.t_demo == pytest.approx(2.25, rel=0.01)
    assert gait_model.m_dot_ave == pytest.approx(0.1741, rel=0.01)
    path = synthetic_recording().save(tmp_path / "demo.csv")
    m2 = learn_from_recordings(path)
    assert m2.t_demo == pytest.approx(2.25, rel=0.01)
    bad = Recording({"t": np.arange(10.0), "base_x": np.arange(10.0)})  # no forces
    with pytest.raises(RecordingError, match="fx"):
        learn_from_recordings([bad])
    with pytest.raises(RecordingError):
        learn_from_recordings([])


def test_dmp_mode_moves_with_contact_and_stops_on_stumble(gait_model):
    ctrl = WalkerController("dmp", model=gait_model, robot_model=MODEL, safety=CONST)
    cmds = run_const(ctrl, [0.0, 0.0, -10.0, 0, 0, 0], n=300)  # leaning only: Delta1 = 1
    sig = ctrl.signals()
    assert sig["dmp_delta1"] == 1.0 and sig["cmd_vx"] > 0.05
    assert np.linalg.norm(cmds[-1].wheel_rates) > 0.1
    for k in range(200):  # stumble: f_z beyond -f_z_lim
        c = ctrl.step(0.01, make_state(3.0 + 0.01 * k, [0.0, 0.0, -55.0, 0, 0, 0]))
        assert np.all(np.isfinite(c.wheel_rates)) and np.all(c.arm_rates == 0.0)
    sig = ctrl.signals()
    assert sig["dmp_delta2"] == 1.0
    assert abs(sig["cmd_vx"]) < 0.01
    assert any(e[1] == "dmp:emergency" for e in ctrl.events)


def test_dmp_mode_sensor_fault_wins(gait_model):
    ctrl = WalkerController("dmp", model=gait_model, robot_model=MODEL, safety=CONST)
    run_const(ctrl, [0.0, 0.0, -10.0, 0, 0, 0], n=200)
    v0 = ctrl.signals()["cmd_vx"]
    assert v0 > 0.05
    out = []
    for k in range(30):
        c = ctrl.step(0.01, make_state(2.0 + 0.01 * k, [math.inf, 0, -10.0, 0, 0, 0]))
        assert np.all(np.isfinite(c.wheel_rates))
        out.append(ctrl.signals()["cmd_vx"])
    assert all(b <= a + 1e-12 for a, b in zip(out, out[1:], strict=False))  # ramps down
    assert out[-1] == 0.0


def _walk_then_stumble(ctrl, n_walk=300, n_stumble=200):
    run_const(ctrl, [0.0, 0.0, -10.0, 0, 0, 0], n=n_walk)
    v0 = ctrl.signals()["cmd_vx"]
    cmds, vx = [], []
    for k in range(n_stumble):
        c = ctrl.step(0.01, make_state(3.0 + 0.01 * k, [0.0, 0.0, -55.0, 0, 0, 0]))
        cmds.append(c)
        vx.append(ctrl.signals()["cmd_vx"])
    return v0, cmds, np.array(vx)


def test_emergency_brake_ramps_at_the_emergency_deceleration(gait_model):
    opts = WalkerDmpOptions(emergency_decel=3.0)
    ctrl = WalkerController(
        "dmp", model=gait_model, robot_model=MODEL, safety=CONST, dmp_options=opts
    )
    v0, cmds, vx = _walk_then_stumble(ctrl)
    assert v0 > 0.1
    dt = 0.01
    n_ramp = math.ceil(v0 / (opts.emergency_decel * dt))
    # the command is never above the brake ramp, and reaches zero when the ramp does
    ramp = np.maximum(0.0, v0 - opts.emergency_decel * dt * np.arange(1, vx.size + 1))
    assert np.all(np.abs(vx) <= ramp + 1e-12)
    assert np.all(vx[n_ramp:] == 0.0)
    assert np.all(np.abs(np.diff(np.concatenate(([v0], vx)))) <= opts.emergency_decel * dt + 1e-9)
    assert all(c.emergency for c in cmds)  # protective stop requested while latched
    for c in cmds:
        assert np.all(np.isfinite(c.wheel_rates)) and np.all(c.arm_rates == 0.0)
    assert ctrl.signals()["brake"] == 1.0 and ctrl.signals()["dmp_delta2"] == 1.0
    # the DMP kept its own state: its barrier holds m < m_L
    assert ctrl.dmp.m < ctrl.dmp.m_limit


def test_barrier_only_is_slower_than_the_brake(gait_model):
    opts = WalkerDmpOptions(emergency_brake=False)
    # the paper-literal variant: the DMP's own emergency rule and barrier, no fall patterns
    ctrl = WalkerController(
        "dmp", model=gait_model, robot_model=MODEL, safety=NO_FALLS, dmp_options=opts
    )
    v0, cmds, vx = _walk_then_stumble(ctrl, n_stumble=60)
    n_ramp = math.ceil(v0 / 0.03)
    assert abs(vx[n_ramp]) > 0.01  # the barrier alone has not stopped the command yet
    assert not any(c.emergency for c in cmds)
    assert np.all(np.isfinite(vx)) and np.all(np.abs(vx) <= ctrl.limits.v_forward)


def test_brake_stays_latched_until_reset(gait_model):
    """Issue 13: the emergency latches (no self-release once the load looks normal); an explicit
    reset releases the brake and the DMP restarts from rest."""
    ctrl = WalkerController("dmp", model=gait_model, robot_model=MODEL, safety=CONST)
    _walk_then_stumble(ctrl, n_stumble=50)
    for k in range(600):  # back to a normal load: stays latched
        c = ctrl.step(0.01, make_state(3.5 + 0.01 * k, [0.0, 0.0, -10.0, 0, 0, 0]))
        assert c.emergency and np.all(c.wheel_rates == 0.0)
    assert ctrl.signals()["dmp_delta2"] == 1.0
    ctrl.request_reset()
    c = ctrl.step(0.01, make_state(9.5, [0.0, 0.0, -10.0, 0, 0, 0]))
    assert ctrl.signals()["dmp_delta2"] == 0.0
    assert not c.emergency and ctrl.signals()["brake"] == 0.0
    assert any(e[1] == "dmp:released" for e in ctrl.events)
    assert any(e[1] == "safety:reset" for e in ctrl.events)


def test_anchor_on_release_stops_the_command(gait_model):
    ends = {}
    for anchor in (False, True):
        opts = WalkerDmpOptions(anchor_on_release=anchor)
        # no fall patterns: letting go while moving would be a load-loss emergency (issue 13)
        ctrl = WalkerController(
            "dmp", model=gait_model, robot_model=MODEL, safety=NO_FALLS, dmp_options=opts
        )
        run_const(ctrl, [0.0, 0.0, -10.0, 0, 0, 0], n=300)
        ctrl.step(0.01, make_state(3.0, [0.0, 0.0, 0.0, 0, 0, 0]))  # lets go: Delta1 = 0
        sig = ctrl.signals()
        assert sig["dmp_delta1"] == 0.0
        # the DMP's own command (the final command then decelerates at the declared limit)
        ends[anchor] = (sig["dmp_m_dot"], sig["dmp_g"] - sig["dmp_m"])
    assert ends[True] == (0.0, 0.0)  # re-anchored: g = m, n = 0
    assert ends[False][0] > 0.05 and ends[False][1] > 0.0  # paper: closes g - m


def test_velocity_path_adds_xdot_f(gait_model):
    # constant push, no lean: the VAC's xdot_f goes straight into the command
    opts = WalkerDmpOptions(xf_path="velocity")
    ctrl = WalkerController(
        "dmp", model=gait_model, robot_model=MODEL, safety=CONST, dmp_options=opts
    )
    run_const(ctrl, [20.0, 0.0, -5.0, 0, 0, 0], n=50)
    sig = ctrl.signals()
    assert sig["vac_vx"] > 0.0
    assert sig["cmd_vx"] == pytest.approx(sig["dmp_m_dot"] + sig["vac_vx"], abs=1e-12)


def test_dmp_options_validate():
    with pytest.raises(ParameterError, match="emergency_decel"):
        WalkerDmpOptions(emergency_decel=0.0)
    with pytest.raises(ParameterError, match="xf_path"):
        WalkerDmpOptions(xf_path="spring")
    with pytest.raises(ParameterError, match="anchor_on_release"):
        WalkerDmpOptions(anchor_on_release=1)
