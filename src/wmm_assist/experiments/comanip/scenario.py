"""The co-manipulation lab: the scene per object mass, the two simulated people, one
demonstration and one reproduction (Sec 7.3)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...backends.sim.robot import SimRobot
from ...backends.sim.runner import Contact, Simulation
from ...backends.sim.servo import ServoConfig
from ...core.constants import GRAVITY
from ...io.recording import Recording
from ...robot.model import WmmModel
from ...robot.presets import COMANIP_ARM_Q, q_full
from ...sim.people.cocarrier import CoCarrier, CoCarrierParams
from ...sim.people.comanip_plan import ComanipTaskParams, TaskPlan, tool_motion_bounds
from ...sim.people.demonstrator import Demonstrator, DemonstratorParams
from ...sim.scene import ObjectConfig, Scene, SceneConfig
from ...skills.comanip import ComanipController, ComanipModel, ReproductionParams
from .config import ComanipConfig

#: The arm is driven by joint speeds from the whole-body inverse kinematics: a joint held at
#: its torque limit does not wind up a reference to spring back to (docs/equations.md, "The
#: simulated joint servo").
COMANIP_SERVO = ServoConfig.velocity()


@dataclass
class _Rig:
    scene: Scene
    robot: SimRobot


def _rig(config: ComanipConfig, mass: float) -> _Rig:
    obj = ObjectConfig(mass=mass, length=config.object_length)
    scene = Scene(SceneConfig(end_effector="attachment", carried_object=obj))
    return _Rig(scene, SimRobot(scene, servo=COMANIP_SERVO))


def start_configuration(config: ComanipConfig, model: WmmModel) -> tuple[np.ndarray, dict]:
    """The start q (10,): the force-capability optimum of robot/capability.py, or the preset."""
    q0 = q_full(COMANIP_ARM_Q)
    if config.start == "initial" or config.opt_duration <= 0:
        return q0, {"start": "initial (COMANIP_ARM_Q)"}
    from ...robot.capability import (
        CapabilityParams,
        ForceCapability,
        NullSpaceCapabilityController,
        optimise_configuration,
    )

    cap = ForceCapability(model, CapabilityParams(k_n=config.opt_k_n))
    res = optimise_configuration(
        NullSpaceCapabilityController(cap), q0, duration=config.opt_duration, dt=0.02
    )
    info = {
        "start": "optimised (robot/capability.py)",
        "sigma_initial": float(res.sigma[0]),
        "sigma_final": float(res.sigma[-1]),
        "weighted_torque_1kg_initial_Nm": float(res.weighted_torque[0]),
        "weighted_torque_1kg_final_Nm": float(res.weighted_torque[-1]),
        "q0": [float(v) for v in res.q_final],
    }
    return res.q_final, info


def _people(config: ComanipConfig, mass: float, share: float, task: ComanipTaskParams, *,
            follow: bool, plan: TaskPlan | None = None, release: bool = False):  # fmt: skip
    """The demonstrator and the co-carrier; ``release``: with the config's grip loss."""
    rel = {}
    if release:
        rel = {"release_time": config.cocarrier_release_time,
               "release_travel": config.cocarrier_release_travel}  # fmt: skip
    demo = Demonstrator(
        DemonstratorParams(
            stiffness=config.demonstrator_stiffness, damping=config.demonstrator_damping,
            object_mass=mass, weight_share=share, support="always",
            force_noise=config.force_noise, task=task,
        )
    )  # fmt: skip
    co = CoCarrier(
        CoCarrierParams(
            stiffness=config.cocarrier_stiffness, damping=config.cocarrier_damping,
            object_mass=mass, weight_share=1.0 - share, support="always",
            delay=config.cocarrier_delay, force_noise=config.force_noise, task=task,
            follow_axes=(True, True, False) if follow else (False, False, False), **rel,
        ),
        plan=plan,
    )  # fmt: skip
    return demo, co


def demonstrate(config: ComanipConfig, rig: _Rig, model: WmmModel, q0, mass: float,
                share: float, seed: int) -> tuple[Recording, TaskPlan]:  # fmt: skip
    """One simulated demonstration; returns the recording and the plan (ground truth)."""
    demo, co = _people(config, mass, share, config.task(), follow=False)
    sim = Simulation(rig.robot, [Contact("demonstrator", demo, "tool"),
                                 Contact("cocarrier", co, "object_far_end")])  # fmt: skip
    ctl = ComanipController(model)
    demo.reset(seed)
    duration = demo.plan_.duration + config.demo_tail
    rec = sim.run(ctl, duration, q0, seed=seed,
                  metadata={"source": "sim", "phase": "demonstration", "mass": mass,
                            "weight_share": share,
                            # the payload's static force on the F/T sensor (the robot end's
                            # weight share): what `learn comanip` compensates
                            "payload_static_load_N": [0.0, 0.0, -share * mass * GRAVITY]})  # fmt: skip
    log_step_truth(rec, demo.plan_)
    return rec, demo.plan_


def log_step_truth(rec: Recording, plan: TaskPlan) -> Recording:
    """Store the segmentation's ground truth in ``rec.metadata["step_truth_s"]``: per step
    ``[onset, offset]`` of the tool's motion (s) from the simulator's true tool velocity and
    the plan (:func:`~wmm_assist.sim.people.comanip_plan.tool_motion_bounds`); returns ``rec``."""
    v = rec.stack(["tool_vx", "tool_vy", "tool_vz"])
    truth = tool_motion_bounds(plan, rec["t"], v)
    rec.metadata["step_truth_s"] = {s: [float(a), float(b)] for s, (a, b) in truth.items()}
    return rec


def reproduce(config: ComanipConfig, rig: _Rig, model: WmmModel, q0, skill: ComanipModel,
              mass: float, share: float, seed: int) -> tuple[Recording, ComanipController]:  # fmt: skip
    """Reproduction: robot + co-carrier (following in x, y, on their plan in z; letting go
    when the config says so)."""
    task = config.task(pause=config.repro_pause, start_rest=config.repro_start_rest)
    _, co = _people(config, mass, share, task, follow=True, plan=TaskPlan.nominal(task),
                    release=True)  # fmt: skip
    sim = Simulation(rig.robot, [Contact("cocarrier", co, "object_far_end")])
    ctl = ComanipController(model, config.control(), skill=skill,
                            reproduction=ReproductionParams(targets=config.targets))  # fmt: skip
    done_at = [math.inf]

    def stop(state) -> bool:
        if ctl.mode in ("done", "stop", "grip_rest") and math.isinf(done_at[0]):
            done_at[0] = state.t
        return state.t > done_at[0] + 1.5

    rec = sim.run(ctl, config.repro_duration, q0, seed=seed, stop_when=stop,
                  metadata={"source": "sim", "phase": "reproduction", "mass": mass})  # fmt: skip
    return rec, ctl
