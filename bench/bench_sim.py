"""Simulator benchmark: ``sim_rtf``, the real-time factor (unit "x") of the walker scene with the
simulated user and a walker controller (guarded VAC + eq 2) in the loop.

Peer: MuJoCo alone stepping the same scene (no people, no controller, no logging) in the same run.
"""

from __future__ import annotations

import time

import mujoco

from harness import Case
from wmm_assist.backends.sim.robot import SimRobot
from wmm_assist.backends.sim.runner import Contact, Simulation
from wmm_assist.robot import presets
from wmm_assist.sim.people.walker_user import WalkerUser
from wmm_assist.sim.scene import Scene, SceneConfig
from wmm_assist.skills.walker import WalkerController

SIM_SECONDS = 10.0


def _ours() -> list[float]:
    scene = Scene(SceneConfig(end_effector="walker"))
    contact = Contact("user", WalkerUser(), "tool", ("handle_left", "handle_right"))
    sim = Simulation(SimRobot(scene), [contact])
    out = []
    for seed in range(3):
        t0 = time.perf_counter()
        sim.run(
            WalkerController("vac"), SIM_SECONDS, presets.q_full(presets.WALKER_ARM_Q), seed=seed
        )
        out.append(SIM_SECONDS / (time.perf_counter() - t0))
    return out


def _mujoco_alone() -> float:
    scene = Scene(SceneConfig(end_effector="walker"))
    m, d = scene.model, scene.data
    d.qpos[3:10] = presets.WALKER_ARM_Q
    d.ctrl[3:10] = presets.WALKER_ARM_Q
    n = int(SIM_SECONDS / m.opt.timestep)
    t0 = time.perf_counter()
    for _ in range(n // 4):
        mujoco.mj_step(m, d, nstep=4)
    return SIM_SECONDS / (time.perf_counter() - t0)


def cases() -> list[Case]:
    return [
        Case(
            "sim_rtf",
            fn=lambda: None,
            unit="x",
            measure=_ours,
            peer="mujoco mj_step alone (same scene)",
            peer_measure=lambda: [_mujoco_alone() for _ in range(3)],
        )
    ]
