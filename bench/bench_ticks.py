"""Whole control ticks: what one ``controller.step(dt, state)`` costs, as the real-time loop runs it.

- ``walker_tick``: one :class:`~wmm_assist.skills.walker.WalkerController` tick in ``dmp`` mode
  with its safety layer (the guard: sample checks, VAC, stop ramp; the cooperative DMP;
  eq 2 on the Jacobian), on the states of a 25 s in-process walk of the walker-dmp experiment's
  user (recorded once, replayed in order so every tick is a real one). Goal <= 30 us median.
- ``comanip_tick``: one :class:`~wmm_assist.skills.comanip.ComanipController` reproduction tick
  (GMR for the carry, the virtual springs f_est of lift and lower, the eq-3 admittance, the
  orientation hold, the null-space pseudo-inverse of eq 6 with the force-capability gradient
  of eq 9), on the states of a kinematic closed loop (the commanded rates integrated on the
  model) through lift, carry and lower of a skill learned from three synthetic demonstrations
  (the replay starts over when the skill is done). Goal <= 150 us median.

Both replay pre-recorded states into a freshly reset controller, so the controller follows the
recorded run exactly (deterministic) and the time is the step alone, not the robot's read().
"""

from __future__ import annotations

import numpy as np

from harness import Case
from wmm_assist.core.types import Command, RobotState, WrenchSample

DT = 0.01
N_TICKS = 2100  # the harness's 2000 repeats and its 20 warm-up calls


class _Recorder:
    """Wraps a controller; keeps every state it is stepped on."""

    def __init__(self, ctrl):
        self.ctrl = ctrl
        self.states: list[RobotState] = []

    def reset(self):
        self.ctrl.reset()

    def step(self, dt, state):
        self.states.append(state)
        return self.ctrl.step(dt, state)

    def signals(self):
        return self.ctrl.signals()


def _walker_states():
    from wmm_assist.experiments.walker_dmp.config import DmpConfig
    from wmm_assist.experiments.walker_dmp.run import learn
    from wmm_assist.experiments.walker_lab import WalkerLab

    cfg = DmpConfig()
    lab = WalkerLab()
    _, model = learn(cfg, lab)

    def make():
        return lab.controller(
            "dmp", vac_params=cfg.vac, model=model, dmp_params=cfg.dmp, dmp_options=cfg.options
        )

    rec = _Recorder(make())
    lab.run(rec, cfg.user, duration=N_TICKS * DT + 1.0, seed=cfg.seed)
    return make, rec.states


def _replay(make, states):
    ctrl = make()
    ctrl.reset()
    it = {"k": 0}
    step = ctrl.step

    def fn():
        k = it["k"]
        if k >= len(states):  # past the recording: start over from a reset controller
            ctrl.reset()
            k = 0
        it["k"] = k + 1
        return step(DT, states[k])

    return fn


def _plan_recording(seed: int):
    """A synthetic demonstration (the tool follows a sampled task plan; the demonstrator force
    of an anticipating demonstrator), as tests/test_tasks_comanip.py makes them."""
    from wmm_assist.io.recording import Recording
    from wmm_assist.sim.people.comanip_plan import ComanipTaskParams, TaskPlan

    rng = np.random.default_rng(seed)
    plan = TaskPlan.sample(ComanipTaskParams(), rng)
    t = np.arange(0.0, plan.duration + 1.0, DT)
    ref = [plan.reference(tt) for tt in t]
    p = np.array([r[0] for r in ref]) + np.array([0.95, 0.0, 0.70])
    v = np.array([r[1] for r in ref]) + 0.002 * rng.standard_normal((t.size, 3))
    a = np.array([r[2] for r in ref])
    f = np.array([100.0, 100.0, 200.0]) * a + np.array([200.0, 200.0, 400.0]) * v
    f[:, 2] += 0.5 * 9.81
    cols = {"t": t}
    for i, ax in enumerate("xyz"):
        cols[f"tool_{ax}"] = p[:, i]
        cols[f"tool_v{ax}"] = v[:, i]
        cols[f"demonstrator_f{ax}"] = f[:, i]
        cols[f"f{ax}"] = f[:, i] - (9.81 if ax == "z" else 0.0)
    return Recording(cols)


def _kinematic_state(model, t, q, q_dot, force) -> RobotState:
    tool_pos, tool_rot = model.fk(q, "tool")
    _, sensor_rot = model.fk(q, "ft_sensor")
    tool_vel = model.jacobian_q(q, "tool") @ q_dot
    w = np.concatenate((force, np.zeros(3)))
    return RobotState(
        t, q.copy(), q_dot.copy(), np.zeros(4), np.zeros(7),
        WrenchSample(t, np.concatenate((sensor_rot.T @ w[:3], sensor_rot.T @ w[3:]))), w,
        sensor_rot, tool_pos, tool_rot, tool_vel,
    )  # fmt: skip


def _comanip_states():
    from wmm_assist.robot.model import WmmModel
    from wmm_assist.robot.presets import COMANIP_ARM_Q, q_full
    from wmm_assist.skills.comanip import (
        ComanipController,
        ControlParams,
        ReproductionParams,
        learn_from_recordings,
    )

    skill = learn_from_recordings([_plan_recording(s) for s in range(3)])
    model = WmmModel(end_effector="attachment")

    def make():
        return ComanipController(
            model, ControlParams(), skill=skill, reproduction=ReproductionParams()
        )

    ctrl = make()
    q = q_full(COMANIP_ARM_Q)
    q_dot = np.zeros(10)
    states = []
    rng = np.random.default_rng(0)
    for k in range(N_TICKS):
        # the co-carrier's pull along the motion plus sensor-level noise
        v_tool = model.jacobian_q(q, "tool")[:3] @ q_dot
        force = 200.0 * v_tool + 0.2 * rng.standard_normal(3)
        s = _kinematic_state(model, k * DT, q, q_dot, force)
        states.append(s)
        cmd: Command = ctrl.step(DT, s)
        v = np.concatenate((cmd.wheel_rates, cmd.arm_rates))
        q_dot = model.q_dot(q, v)
        q = q + q_dot * DT
        if ctrl.mode in ("done", "stop"):  # the replay starts over from here
            break
    return make, states, ctrl.reached_


def cases() -> list[Case]:
    walker_make, walker_states = _walker_states()
    comanip_make, comanip_states, _ = _comanip_states()
    return [
        Case("walker_tick", _replay(walker_make, walker_states)),
        Case("comanip_tick", _replay(comanip_make, comanip_states)),
    ]
