"""Lock step over loopback DDS: ``wmm-assist sim serve --lockstep`` (the served simulator waits
for each command and publishes ``/clock``) and ``wmm-assist robot walker|comanip
--use-sim-time`` (the loop answers each clock tick once) in two processes.

Then the two-process walk is the in-process walk's computation (up to the tare's residual and
the sensor noise drawn before the user grips): its effort metrics are compared with the walker
lab's own loop. Every DDS participant is on 127.0.0.1 only (``--loopback``: multicast off,
127.0.0.1 the only peer), each test on a domain id no other test of this run uses; every wait
and subprocess is bounded. No wall-clock time is asserted, only simulated times and logs.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("cyclonedds", exc_type=ImportError)  # absent, or its libddsc fails

from wmm_assist.experiments.walker_metrics import effort  # noqa: E402
from wmm_assist.io.recording import Recording  # noqa: E402

TIMEOUT = 240.0  # s, the bound on every subprocess (never reached when things work)
GRIP = 4.0  # s of simulated time before the walker user grips: the controller tares before
BIAS_FZ = 20.0  # N, the served F/T sensor's bias (sensor frame f_z): the tare must remove it
SEED = 10  # the walker-dmp experiment's personalisation seed
COMPARED = ("force_mean", "power_peak", "work_positive", "distance")


def _wmm(*args: str, log: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "wmm_assist", *args],
        stdout=subprocess.DEVNULL,
        stderr=open(log, "w"),  # noqa: SIM115 (closed with the process)
        env=dict(os.environ),
    )


def _finish(proc: subprocess.Popen, timeout: float = TIMEOUT) -> int:
    try:
        proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(10)
        pytest.fail(f"{proc.args[3:5]} did not end within {timeout} s")
    return proc.returncode


def _kill(*procs: subprocess.Popen) -> None:
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait(10)


def _run_pair(tmp: Path, domain: int, scenario: str, task: str, model: Path, *,
              serve_s: float, run_s: float, grip: float | None) -> dict:  # fmt: skip
    """``sim serve --lockstep`` and ``robot <task> --use-sim-time``; their outputs."""
    cfg = tmp / "serve.toml"
    cfg.write_text(f"[scenario]\nsensor_bias = [0.0, 0.0, {BIAS_FZ}, 0.0, 0.0, 0.0]\n")
    grip_args = ["--grip-at", str(grip)] if grip is not None else []
    server = _wmm(
        "sim", "serve", "--config", str(cfg), "--scenario", scenario, "--lockstep",
        "--duration", str(serve_s), "--seed", str(SEED), *grip_args,
        "--out", str(tmp / "served"), "--loopback", "--domain-id", str(domain),
        log=tmp / "serve.err",
    )  # fmt: skip
    robot = _wmm(
        "robot", task, "--model", str(model), "--out", str(tmp / "ctl"), "--use-sim-time",
        "--duration", str(run_s), "--loopback", "--domain-id", str(domain),
        log=tmp / "robot.err",
    )  # fmt: skip
    try:
        assert _finish(robot) == 0, (tmp / "robot.err").read_text()
        # without a controller the served simulator creeps (a tick per lockstep_wait_s): end it
        if server.poll() is None:
            server.send_signal(signal.SIGINT)
        assert _finish(server) in (0, 130), (tmp / "serve.err").read_text()
    finally:
        _kill(robot, server)
    return {
        "serve": json.loads((tmp / "served" / "serve.json").read_text()),
        "runtime": json.loads((tmp / "ctl" / "runtime.json").read_text()),
        "tare": json.loads((tmp / "ctl" / "tare.json").read_text()),
        "log": Recording.load(tmp / "ctl" / "log.parquet"),
        "served": Recording.load(tmp / "served" / "served.parquet"),
    }


def _in_process_walk(model: Path, walk: float) -> dict:
    """The same walk in the walker lab's own loop: the user from t = 0, the same seed."""
    from wmm_assist.experiments.walker_dmp.config import DmpConfig
    from wmm_assist.experiments.walker_lab import WalkerLab
    from wmm_assist.learning.dmp.gait_model import GaitModel

    cfg = DmpConfig()
    lab = WalkerLab()
    ctrl = lab.controller(
        "dmp", vac_params=cfg.vac, model=GaitModel.load(model), dmp_params=cfg.dmp,
        dmp_options=cfg.options,
    )  # fmt: skip
    return effort(lab.run(ctrl, cfg.user, duration=walk, seed=SEED))


def _as_in_process(rec, t0: float, duration: float, period: float = 0.01) -> dict:
    """The controller log's ticks ``t0 .. t0 + duration - period`` as the in-process recording
    pairs them: a row holds a tick's controller signals and the state *after* its period (the
    runtime's log pairs them with the state the tick read)."""
    t = np.asarray(rec["t"])
    i = np.flatnonzero((t >= t0 - 1e-9) & (t <= t0 + duration - period + 1e-9))
    i = i[i + 1 < t.size]
    out = {k: np.asarray(rec[k])[i + 1] for k in ("t", "base_x", "base_vx")}
    out["ctrl_fx_base"] = np.asarray(rec["ctrl_fx_base"])[i]
    return out


def _window(rec, t0: float, t1: float) -> dict:
    t = np.asarray(rec["t"])
    m = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    return {k: np.asarray(rec[k])[m] for k in ("t", "base_x", "base_vx", "ctrl_fx_base")}


# -- the lock-step protocol, in one process -----------------------------------------------------
def test_lockstep_serves_one_tick_per_command_and_stamps_sim_time(domain):
    """A served idle robot in a thread and a sim-time Ros2Robot: the robot's time is /clock, each
    answered tick advances exactly one period, stamps are simulated time (epoch 0); without
    answers the watchdog (wall clock) zeroes the command and the simulator goes on."""
    from wmm_assist.backends.ros2 import Ros2Config, Ros2Robot, ServeConfig, serve_sim
    from wmm_assist.backends.sim.robot import SimRobot
    from wmm_assist.core.types import Command
    from wmm_assist.robot import presets
    from wmm_assist.sim.scene import Scene, SceneConfig

    cfg = Ros2Config(domain_id=domain)
    sim = SimRobot(Scene(SceneConfig(end_effector="walker")))
    sim.reset(presets.q_full(presets.WALKER_ARM_Q))
    stop = threading.Event()
    out = {}
    serve = ServeConfig(lockstep=True, lockstep_start_s=30.0, lockstep_wait_s=0.05, duration_s=5.0)
    thread = threading.Thread(
        target=lambda: out.setdefault("stats", serve_sim(sim, cfg, serve, stop=stop)), daemon=True
    )
    thread.start()
    robot = Ros2Robot(cfg, use_sim_time=True, tick_timeout_s=5.0)
    try:
        assert robot.wait_until_ready(30.0), robot.matched()
        times = []
        for _ in range(20):
            assert robot.wait_for_tick(10.0)
            state = robot.read()
            times.append(state.t)
            assert robot.stamps()["joint_states"] == pytest.approx(state.t, abs=1e-9)
            robot.send(Command(np.full(4, 1.0), np.zeros(7)))
        # one tick per answer: 10 ms apart, from 0 (stamps are simulated time)
        np.testing.assert_allclose(np.diff(times), 0.01, atol=1e-9)
        assert times[0] == pytest.approx(0.0, abs=1e-9)
        # a second command in one tick waits for the next tick: still one answer per tick
        assert robot.wait_for_tick(10.0)
        t_a = robot.t
        robot.send(Command.stop())
        robot.send(Command.stop())
        assert robot.t == pytest.approx(t_a + 0.01, abs=1e-9)
        # no answer: the simulator waits at most lockstep_wait_s, then goes on (stopped by the
        # watchdog)
        assert robot.wait_for_tick(10.0)
        t_b = robot.t
        assert wait_until_time(robot, t_b + 0.05, 30.0)  # 5 ticks it gave up on
    finally:
        robot.close(stop=False)
        stop.set()
        thread.join(30.0)
    stats = out["stats"]
    assert stats.epoch == 0.0
    assert stats.lockstep_timeouts >= 1
    assert stats.published["clock"] >= 20
    assert stats.watchdog_trips["base_command"] >= 1


def wait_until_time(robot, t: float, timeout: float) -> bool:
    from wmm_assist.backends.ros2.transport import wait_until

    return wait_until(lambda: (robot.poll() or True) and robot.sim_time >= t - 1e-9, timeout)


# -- the walker experiment's personalisation walk in two processes ------------------------------
@pytest.mark.slow
def test_lockstep_two_process_walk_matches_the_in_process_walk(tmp_path, learned_gait_file, domain):
    """The walker-dmp personalisation walk (3.2 m at about 0.174 m/s, 18.5 s) over DDS in lock
    step: mean |f_x|, peak power, positive work and distance within 5 % of the in-process walk."""
    walk = 18.5
    out = _run_pair(tmp_path, domain, "walker", "walker", learned_gait_file,
                    serve_s=GRIP + walk + 5.0, run_s=GRIP + walk, grip=GRIP)  # fmt: skip
    ref = _in_process_walk(learned_gait_file, walk)
    rec, rt = out["log"], out["runtime"]
    assert out["serve"]["epoch"] == 0.0 and out["serve"]["lockstep"] is True
    assert rec["t"][-1] >= GRIP + walk - 0.011, "the controller stopped before the walk ended"
    e = effort(_as_in_process(rec, GRIP, walk))
    e_rt = effort(_window(rec, GRIP, GRIP + walk))  # the runtime log's own pairing
    rel = {k: (e[k] - ref[k]) / ref[k] for k in COMPARED}
    print("\nlock-step two-process vs in-process walk of", walk, "s (runtime log's pairing):")
    for k in (*COMPARED, "force_peak", "speed_mean"):
        print(
            f"  {k:14s} {e[k]:9.4f} vs {ref[k]:9.4f}  ({(e[k] - ref[k]) / ref[k]:+.3%}) "
            f"({(e_rt[k] - ref[k]) / ref[k]:+.3%})"
        )
    print(f"  {rt['ticks']} ticks, {rt['misses']} misses; serve {out['serve']}")
    np.testing.assert_allclose(out["tare"]["bias"], [0, 0, BIAS_FZ, 0, 0, 0], atol=0.1)
    assert rt["faults"] == {} and rt["reason"] == "duration" and rt["misses"] == 0
    # every tick answered in time while the user walked: no watchdog trip, no give-up
    s = out["served"]
    t, trips = np.asarray(s["t"]), np.asarray(s["wd_base_trips"])
    walking = (t >= GRIP) & (t <= GRIP + walk)
    assert trips[walking].min() == trips[walking].max()
    # the served log's ticks are 10 ms apart: one advance per answered tick
    np.testing.assert_allclose(np.diff(t[walking]), 0.01, atol=1e-9)
    for k in COMPARED:
        assert abs(rel[k]) <= 0.05, (k, rel[k])


# -- robot comanip against the served co-manipulation scene ------------------------------------
@pytest.fixture(scope="module")
def comanip_model(tmp_path_factory):
    """A learned co-manipulation skill: the comanip experiment's quick run (1 kg, 2 demos)."""
    from wmm_assist.experiments.comanip.config import ComanipConfig
    from wmm_assist.experiments.comanip.run import run

    out = tmp_path_factory.mktemp("comanip")
    run(ComanipConfig(), out, quick=True)
    return out / "comanip_model_1kg.npz"


@pytest.mark.slow
def test_robot_comanip_lifts_with_the_served_cocarrier(tmp_path, comanip_model, domain):
    """``robot comanip`` against ``sim serve --scenario comanip`` in lock step: the tare hands
    off (the object on its support), the co-carrier takes the object when the robot moves, and
    the learned lift raises the object to its 0.16 m target, the carry and the lower follow
    (each within 10 % of its target) with no fault; the robot's end carries its weight share
    after the hand-over."""
    from wmm_assist.experiments.comanip.config import ComanipConfig

    cfg = ComanipConfig()
    run_s = 18.0  # the lift, the carry and the lower
    out = _run_pair(tmp_path, domain, "comanip", "comanip", comanip_model,
                    serve_s=run_s + 5.0, run_s=run_s, grip=None)  # fmt: skip
    rec, rt, serve = out["log"], out["runtime"], out["serve"]
    events = [(t, name, d) for t, name, d in rec.events]
    names = [name for _, name, _ in events]
    lift_end = [(t, d) for t, name, d in events if name == "comanip:lift_end"]
    t_h = serve["handover_s"]
    t = np.asarray(rec["t"])
    z = np.asarray(rec["tool_z"])
    fz = np.asarray(rec["fz"])
    z0 = float(z[0])
    print(
        f"\ncomanip over DDS: tare bias {np.round(out['tare']['bias'], 3).tolist()}, hand-over "
        f"at {t_h} s, events {events[:6]}, tool rise {z.max() - z0:.4f} m, "
        f"{rt['ticks']} ticks, faults {rt['faults']}"
    )
    # the tare saw only the attachment (the object on its support): the served bias back
    np.testing.assert_allclose(out["tare"]["bias"], [0, 0, BIAS_FZ, 0, 0, 0], atol=0.15)
    assert rt["faults"] == {} and rt["reason"] == "duration"
    assert "comanip:stop" not in names and not any("fault" in n for n in names)
    # the hand-over came when the robot started its lift, after the tare
    assert t_h is not None and t[0] <= t_h <= t[0] + 1.0
    # the lift ended by reaching its target, and the object rose by it (within 10 %)
    assert lift_end and lift_end[0][1] == "reached", events
    i_end = int(np.searchsorted(t, lift_end[0][0]))
    rise = float(z[i_end] - z0)
    assert rise == pytest.approx(cfg.targets[0], rel=0.1)
    # the carry and the lower follow, each to its target (within 10 %)
    ends = {name: (tt, d) for tt, name, d in events if name.endswith("_end")}
    assert ends["comanip:carry_end"][1] == "reached" and "comanip:lower_end" in ends, events
    x, y = np.asarray(rec["tool_x"]), np.asarray(rec["tool_y"])
    i_c = int(np.searchsorted(t, ends["comanip:carry_end"][0]))
    i_l = int(np.searchsorted(t, ends["comanip:lower_end"][0]))
    carry = (float(x[i_c] - x[i_end]), float(y[i_c] - y[i_end]))
    lower = float(z[i_c] - z[i_l])
    print(f"  lift {rise:.4f} m, carry {carry[0]:.4f}, {carry[1]:.4f} m, lower {lower:.4f} m "
          f"({ends['comanip:lower_end'][1]})")  # fmt: skip
    assert carry == pytest.approx(cfg.targets[1:3], rel=0.1)
    assert lower == pytest.approx(cfg.targets[3], rel=0.1)
    # after the hand-over the robot's end carries (about) its share of the weight: f_z < 0
    share_w = cfg.weight_shares[0] * cfg.masses[0] * 9.81
    after = (t > t_h + 0.5) & (t < lift_end[0][0])
    assert np.median(fz[after]) == pytest.approx(-share_w, rel=0.5)
