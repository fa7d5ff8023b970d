"""The simulated walker lab of Figs 6-11: one scene, robot and kinematic model, reused per run.

All runs use the MuJoCo walker scene, the walker arm pose ``WALKER_ARM_Q`` with the base at the
origin, heading +x, and one :class:`~wmm_assist.sim.people.walker_user.WalkerUser` holding both
handles. Speeds and positions are the base's, along world x (the walking direction).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from ..backends.sim.robot import SimRobot
from ..backends.sim.runner import Contact, Simulation
from ..io.recording import Recording
from ..robot import presets
from ..robot.model import WmmModel
from ..sim.people.walker_user import WalkerUser, WalkerUserParams
from ..sim.scene import Scene, SceneConfig
from ..skills.walker import WalkerController


class WalkerLab:
    """The walker scene, robot and kinematic model, built once and reused for every run."""

    def __init__(self):
        self.scene = Scene(SceneConfig(end_effector="walker"))
        self.robot = SimRobot(self.scene)
        self.model = WmmModel(end_effector="walker")
        self.q0 = presets.q_full(presets.WALKER_ARM_Q)

    def controller(self, mode: str, **kwargs) -> WalkerController:
        """A :class:`WalkerController` sharing this lab's kinematic model."""
        return WalkerController(mode, robot_model=self.model, **kwargs)

    def run(
        self,
        controller: WalkerController,
        user: WalkerUserParams,
        timeline: Sequence = (),
        *,
        duration: float,
        seed: int,
        distance: float | None = None,
        progress: Callable[[float], None] | None = None,
        metadata: dict | None = None,
    ) -> Recording:
        """Simulate ``duration`` s (or until the base travelled ``distance`` m along x)."""
        sim = Simulation(
            self.robot,
            [Contact("user", WalkerUser(user, timeline), "tool", ("handle_left", "handle_right"))],
        )
        stop = None
        if distance is not None:
            x0 = float(self.q0[0])

            def stop(state, _x0=x0, _d=float(distance)):
                return float(state.q[0]) - _x0 >= _d

        return sim.run(
            controller,
            duration,
            self.q0,
            seed=seed,
            progress=progress,
            stop_when=stop,
            metadata=metadata,
        )


def sub_progress(progress, lo: float, hi: float, message: str):
    """Map a run's fraction in [0, 1] onto ``[lo, hi]`` of an experiment's progress."""
    if progress is None:
        return None

    def cb(frac: float) -> None:
        progress(lo + (hi - lo) * float(frac), message)

    return cb
