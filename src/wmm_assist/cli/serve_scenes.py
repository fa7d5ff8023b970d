"""The scenes ``wmm-assist sim serve`` serves: the robot, its start and the people's hooks.

- ``walker``: the walker lab (walker scene, ``WALKER_ARM_Q``) and the walker experiment's user,
  who grips at ``grip_at_s`` and walks from then on as the in-process user walks from t = 0;
- ``comanip``: the co-manipulation experiment's reproduction scene (attachment end effector, the
  carried object of ``mass`` kg, the force-capability start of
  :func:`~wmm_assist.experiments.comanip.scenario.start_configuration`) and its co-carrier
  (following in x, y, on the nominal plan in z). The arm first settles at the start (
  :data:`SETTLE_S` of zero commands, so the served time starts there) and until the hand-over
  the object rests on a
  support (its whole weight carried at its centre of mass, so the wrist sensor sees only the
  attachment: the controller tares hands off); the co-carrier takes its end, and their plan's
  clock starts, at the first tick at or after ``grip_at_s`` on which the tool moves (speed above
  :data:`HANDOVER_SPEED`), as the in-process reproduction starts robot and co-carrier together;
- ``idle``: the walker robot and nobody.

People are stepped at 100 Hz (their force held in between), as in the in-process simulation.
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.people.person import PointState

#: tool speed (m/s) that counts as "the robot started moving" for the comanip hand-over
HANDOVER_SPEED = 0.005
PEOPLE_PERIOD = 0.01
#: simulated s the comanip arm settles (zero commands, the object on its support) before serving
SETTLE_S = 1.5


class WalkerHook:
    """The walker user, gripping at ``grip_at`` (people at 100 Hz, force held in between)."""

    def __init__(self, user_params, seed: int, grip_at: float):
        from ..sim.people.walker_user import WalkerUser

        self.person = WalkerUser(user_params)
        self.person.reset(seed + 1000)
        self.grip_at = float(grip_at)
        self.next = self.grip_at
        self.force = np.zeros(3)
        self.holding = 0.0

    def __call__(self, robot, t: float, dt: float) -> None:
        if t < self.grip_at - 1e-9:
            return
        if t >= self.next - 1e-9:
            pos, vel = robot.point_state("tool")
            out = self.person.step(t - self.grip_at, PEOPLE_PERIOD, PointState(pos, vel))
            self.force = np.asarray(out.force, dtype=float)
            self.holding = float(bool(out.log.get("holding", True)))
            self.next += PEOPLE_PERIOD
        half = self.force / 2.0
        robot.apply_force("handle_left", half)
        robot.apply_force("handle_right", half)


class ComanipHook:
    """The support until the hand-over, then the co-carrier at the object's far end."""

    def __init__(self, cocarrier, robot, grip_at: float):
        self.person = cocarrier
        self.grip_at = float(grip_at)
        m = robot.model
        self._body = m.body("object").id
        self._weight = float(m.body_mass[self._body]) * float(-m.opt.gravity[2])
        self.started_at = math.nan
        self.next = math.inf
        self.force = np.zeros(3)
        self.holding = 0.0

    def __call__(self, robot, t: float, dt: float) -> None:
        if math.isnan(self.started_at):
            _, v = robot.point_state("tool")
            if t >= self.grip_at - 1e-9 and float(np.linalg.norm(v)) > HANDOVER_SPEED:
                self.started_at, self.next, self.holding = t, t, 1.0
            else:  # on the support: its weight carried at its centre of mass
                robot.data.xfrc_applied[self._body, 2] += self._weight
                return
        if t >= self.next - 1e-9:
            pos, vel = robot.point_state("object_far_end")
            out = self.person.step(t - self.started_at, PEOPLE_PERIOD, PointState(pos, vel))
            self.force = np.asarray(out.force, dtype=float)
            self.next += PEOPLE_PERIOD
        robot.apply_force("object_far_end", self.force)


def build(scenario):
    """(SimRobot reset at the scenario's start, contact hook or None) for a ServeScenario."""
    from ..backends.sim.robot import SimRobot
    from ..core.types import Command
    from ..sim.sensor import SensorConfig, SimulatedFTSensor

    bias = SensorConfig(bias=scenario.sensor_bias)
    if scenario.name == "comanip":
        from ..experiments.comanip.config import ComanipConfig
        from ..experiments.comanip.scenario import (
            COMANIP_SERVO,
            _people,
            _rig,
            start_configuration,
        )
        from ..robot.model import WmmModel
        from ..sim.people.comanip_plan import TaskPlan

        cfg = ComanipConfig()
        mass = float(scenario.mass if scenario.mass is not None else cfg.masses[0])
        near = min(range(len(cfg.masses)), key=lambda i: abs(cfg.masses[i] - mass))
        share = float(cfg.weight_shares[near])
        q0, _ = start_configuration(cfg, WmmModel(end_effector="attachment"))
        scene = _rig(cfg, mass).scene
        robot = SimRobot(
            scene, SimulatedFTSensor(bias, scene.config.spec.sensor), servo=COMANIP_SERVO
        )
        robot.reset(q0, seed=scenario.seed)
        task = cfg.task(pause=cfg.repro_pause, start_rest=cfg.repro_start_rest)
        _, co = _people(cfg, mass, share, task, follow=True, plan=TaskPlan.nominal(task))
        co.reset(scenario.seed + 1000)
        hook = ComanipHook(co, robot, math.inf)
        stop = Command.stop()
        for _ in range(round(SETTLE_S / PEOPLE_PERIOD)):  # the servo takes the arm's weight
            robot.send(stop)
            robot.clear_forces()
            hook(robot, robot.t, PEOPLE_PERIOD)
            robot.advance(
                float(robot.model.opt.timestep), round(PEOPLE_PERIOD / robot.model.opt.timestep)
            )
        hook.grip_at = max(robot.t, scenario.grip_time)
        return robot, hook
    from ..robot import presets
    from ..sim.scene import Scene, SceneConfig

    scene = Scene(SceneConfig(end_effector="walker"))
    robot = SimRobot(scene, SimulatedFTSensor(bias, scene.config.spec.sensor))
    robot.reset(presets.q_full(presets.WALKER_ARM_Q), seed=scenario.seed)
    if scenario.name == "walker":
        return robot, WalkerHook(scenario.user, scenario.seed, scenario.grip_time)
    return robot, None
