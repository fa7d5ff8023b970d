"""The fixed-rate loop against a fake robot on a fake clock (deterministic): due times without
drift, deadline misses and skipped ticks counted, the stop after N consecutive misses with the
zero command held; and SIGINT to a real-time run in a subprocess."""

import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from test_runtime_fakes import Const, FakeClock, FakeRobot
from wmm_assist.core.errors import ParameterError
from wmm_assist.io import load_recording
from wmm_assist.runtime import run_realtime

P = 0.01  # 100 Hz


def run(costs=None, n_miss=10, duration=1.0, **kw):
    clock = FakeClock(50.0)
    robot = FakeRobot(clock)
    ctrl = Const(clock=clock, costs=costs)
    out = run_realtime(
        robot,
        ctrl,
        rate_hz=1 / P,
        duration=duration,
        max_consecutive_misses=n_miss,
        clock=clock,
        sleep=clock.sleep,
        handle_signals=False,
        message=None,
        **kw,
    )
    return out, robot, clock


def test_fixed_rate_without_drift():
    out, robot, _ = run(costs=lambda k: 0.3 * P)
    assert out.ticks == 100 and out.misses == 0 and out.reason == "duration"
    due = 50.0 + np.arange(100) * P
    np.testing.assert_allclose(robot.reads, due, rtol=0, atol=1e-9)  # start + k * period
    assert out.jitter_max < 1e-9 and out.exec_p50 == pytest.approx(0.3 * P)
    assert out.exit_code == 0


def test_one_overrun_is_one_miss_and_the_next_tick_runs_late():
    out, robot, _ = run(costs=lambda k: 1.5 * P if k == 5 else 0.0)
    assert out.misses == 1 and out.skipped == 0 and out.ticks == 100
    assert robot.reads[6] == pytest.approx(50.0 + 6.5 * P)  # late, not skipped
    assert robot.reads[7] == pytest.approx(50.0 + 7 * P)  # back on the grid: no drift
    assert out.jitter_max == pytest.approx(0.5 * P)
    assert [e[1] for e in out.events] == ["runtime:deadline_miss"]


def test_a_long_overrun_skips_ticks_and_counts_them():
    out, robot, _ = run(costs=lambda k: 3.2 * P if k == 5 else 0.0)
    # tick 5 ends at 8.2 P: ticks 6 and 7 can no longer run in time and are skipped
    assert out.misses == 3 and out.skipped == 2 and out.max_consecutive_misses == 3
    assert out.ticks == 98
    assert robot.reads[6] == pytest.approx(50.0 + 8.2 * P)
    names = [e[1] for e in out.events]
    assert names == ["runtime:deadline_miss", "runtime:deadline_skipped"]


@pytest.mark.parametrize("n_miss,stops", [(3, True), (4, False)])
def test_n_consecutive_misses_stop_the_robot(n_miss, stops):
    out, robot, _ = run(costs=lambda k: 3.2 * P if k == 5 else 0.0, n_miss=n_miss, hold_s=0.05)
    assert (out.reason == "deadline_misses") is stops
    if stops:
        assert out.exit_code == 3 and out.ticks == 6
        assert "runtime:stop" in [e[1] for e in out.events]
        zeros = [c for c in robot.sent if not c.wheel_rates.any() and not c.arm_rates.any()]
        assert len(zeros) >= 5 and all(c.emergency for c in zeros)  # held 0.05 s at 100 Hz
        assert robot.sent[-1] is zeros[-1]
        assert robot.sent[-1].emergency
    else:
        assert out.ticks == 98 and robot.sent[-2].wheel_rates[0] == 1.0
        last = robot.sent[-1]  # a normal end: one zero command, no emergency
        assert not last.wheel_rates.any() and not last.arm_rates.any() and not last.emergency


def test_slow_controller_misses_in_a_row_and_stops():
    # from tick 10 on every tick takes 1.1 periods: each one misses its deadline (and the loop
    # falls behind by 0.1 period a tick, too little to skip one before the stop)
    out, _, _ = run(costs=lambda k: 1.1 * P if k >= 10 else 0.0, n_miss=5, hold_s=0.0)
    assert out.reason == "deadline_misses" and out.max_consecutive_misses == 5
    assert out.misses == 5 and out.ticks == 15 and out.skipped == 0


def test_log_rows_and_runtime_columns(tmp_path):
    out, robot, _ = run(costs=lambda k: 1.5 * P if k == 5 else 0.0, log=tmp_path / "rt.parquet")
    rec = load_recording(tmp_path / "rt.parquet")
    assert out.log_path == tmp_path / "rt.parquet"
    assert len(rec) == 100
    np.testing.assert_allclose(rec["t"], robot.reads)
    np.testing.assert_array_equal(rec["ctrl_k"], np.arange(1, 101))
    assert rec["rt_missed"].sum() == 1 and rec["rt_missed"][5] == 1
    assert rec["rt_jitter_s"][6] == pytest.approx(0.5 * P)
    assert (rec["wheel_FL"] == 1.0).all()
    assert [e[1] for e in rec.events] == ["runtime:deadline_miss"]
    assert rec.metadata["runtime"] == {"reason": "duration", "ticks": 100}


def test_controller_faults_do_not_stop_the_loop():
    class Flaky(Const):
        def step(self, dt, state):
            out = super().step(dt, state)
            if self.k % 10 == 0:
                raise ValueError("bad tick")
            return out

    clock = FakeClock(0.0)
    robot = FakeRobot(clock)
    out = run_realtime(
        robot, Flaky(), 100.0, 0.5, clock=clock, sleep=clock.sleep, handle_signals=False,
        message=None,
    )  # fmt: skip
    assert out.ticks == 50 and out.faults == {"controller_exception": 5}
    assert len(robot.sent) == 51  # every tick, and the final zero command


def test_parameters_validated():
    robot = FakeRobot()
    with pytest.raises(ParameterError, match="rate_hz"):
        run_realtime(robot, Const(), rate_hz=0.0, duration=1.0, handle_signals=False)
    with pytest.raises(ParameterError, match="max_consecutive_misses"):
        run_realtime(robot, Const(), duration=1.0, max_consecutive_misses=0)
    with pytest.raises(ParameterError, match="duration"):
        run_realtime(robot, Const(), duration=-1.0)


CHILD = textwrap.dedent(
    """
    import sys, time
    import numpy as np
    from wmm_assist.core.types import Command
    from wmm_assist.runtime import run_realtime
    sys.path.insert(0, sys.argv[2])
    from test_runtime_fakes import FakeRobot

    class Go:
        k = 0
        def step(self, dt, state):
            self.k += 1
            if self.k == 30:
                print("ready", flush=True)
            return Command(np.full(4, 2.0), np.full(7, 0.1))

    robot = FakeRobot(time.perf_counter)
    out = run_realtime(robot, Go(), rate_hz=200.0, duration=60.0, log=sys.argv[1], hold_s=0.1)
    last = robot.sent[-1]
    n_zero = sum(1 for c in robot.sent if not c.wheel_rates.any())
    print("last", last.wheel_rates.tolist(), last.arm_rates.tolist(), last.emergency, n_zero,
          out.ticks, flush=True)
    sys.exit(out.exit_code)
    """
)


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_sends_zero_keeps_log_and_prints_one_line(tmp_path, sig, code):
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    path = tmp_path / "rt.parquet"
    tests_dir = os.path.dirname(__file__)
    proc = subprocess.Popen(
        [sys.executable, str(script), str(path), tests_dir],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and signal.Signals(sig).name in lines[0] and str(path) in lines[0]
    last = stdout.strip().splitlines()[-1].split(" ", 1)[1]
    wheels, rest = last.split("] ", 1)
    assert wheels == "[0.0, 0.0, 0.0, 0.0"
    arm, rest = rest.split("] ", 1)
    assert arm == "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0"
    emergency, n_zero, ticks = rest.split()
    assert emergency == "True" and int(n_zero) >= 1
    rec = load_recording(path)  # closed: an ordinary recording
    assert len(rec) == int(ticks) >= 30
    assert (rec["wheel_FL"] == 2.0).all()
    assert rec.metadata["runtime"]["reason"] == signal.Signals(sig).name
