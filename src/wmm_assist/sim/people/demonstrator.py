"""The demonstrator who guides the robot's tool through lift, carry and lower (Sec 7.3).

In the demonstration phase the robot is admittance-controlled (Sec 7.3: Lambda =
diag(100, 100, 200) N s^2/m, Upsilon = diag(200, 200, 400) N s/m, Gamma = 0), so it moves only
as far as it is pushed. The demonstrator holds the tool attachment (which carries one end of the
object) and applies, world frame,

    f = sat_{f_max}( s(t) share m g e_z                       (weight support)
                     + gain (Lambda a_ref + Upsilon v_ref)     (anticipated admittance)
                     + k (x_ref - x) + c (v_ref - v) )         (spring-damper hand)

toward the plan's minimum-jerk reference ``x_ref = start + displacement(t)``. With Gamma = 0
the robot needs ``Upsilon v`` to move at ``v`` (e.g. 400 N s/m * 0.1 m/s = 40 N up during the
lift) on top of the weight share, which is why the default saturation is a generous 150 N.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...core.constants import GRAVITY
from ...core.errors import ParameterError
from ...core.validation import finite_array, in_range
from .comanip_plan import PHASES, ComanipTaskParams, TaskPlan
from .person import PersonOutput, as_point_state, check_time, saturate_norm
from .plausible import plausible_hand
from .task_hand import TaskHand, check_hand_params


@dataclass(frozen=True)
class DemonstratorParams:
    """Parameters of :class:`Demonstrator` (SI units).

    Attributes
    ----------
    stiffness, damping : float
        Hand spring ``k`` (N/m) and damper ``c`` (N s/m) toward the reference.
    force_max : float
        Saturation of the force norm, N.
    object_mass : float
        Mass of the carried object, kg.
    weight_share : float
        Fraction of the object's weight the demonstrator supports (the robot's end), [0, 1].
    gravity : float
        m/s^2.
    support : {"task", "always"}
        "task": support rises at the lift start and falls after the lower (object on a table);
        "always": full support throughout (object held in the air from t = 0).
    support_ramp : float
        Rise/fall time of the "task" support, s.
    assumed_inertia, assumed_damping : tuple of 3 floats
        The robot admittance the demonstrator anticipates (``Lambda``, ``Upsilon`` diagonals).
    feedforward_gain : float
        How much of that anticipation is applied, [0, 2] (0: spring-damper only).
    force_noise : float
        Std of white noise on each force component, N.
    task : ComanipTaskParams
        The task and its per-demonstration variation.
    """

    stiffness: float = 400.0
    damping: float = 40.0
    force_max: float = 150.0
    object_mass: float = 1.0
    weight_share: float = 0.5
    gravity: float = GRAVITY
    support: str = "task"
    support_ramp: float = 0.3
    assumed_inertia: tuple[float, float, float] = (100.0, 100.0, 200.0)
    assumed_damping: tuple[float, float, float] = (200.0, 200.0, 400.0)
    feedforward_gain: float = 1.0
    force_noise: float = 0.0
    task: ComanipTaskParams = field(default_factory=ComanipTaskParams)

    def __post_init__(self):
        check_hand_params(self)
        plausible_hand(self)  # ranges and sources: .plausible
        for name in ("assumed_inertia", "assumed_damping"):
            arr = finite_array(name, getattr(self, name), (3,))
            if np.any(arr < 0):
                raise ParameterError(name, getattr(self, name), "three numbers >= 0")
        in_range("feedforward_gain", self.feedforward_gain, 0.0, 2.0)


class Demonstrator(TaskHand):
    """The demonstrator: ``reset(seed)``, then ``step(t, dt, tool_state) -> (force, log)``.

    Parameters
    ----------
    params : DemonstratorParams
    plan : TaskPlan, optional
        Use this plan at every reset instead of drawing one from the seed.

    Attributes
    ----------
    plan_ : TaskPlan
        This demonstration's plan (ground truth: reference and phase labels).
    start_ : array, shape (3,) or None
        World position of the tool attachment at t = 0, m.
    """

    _noise_stream = 1

    def __init__(self, params: DemonstratorParams | None = None, plan: TaskPlan | None = None):
        params = params if params is not None else DemonstratorParams()
        if not isinstance(params, DemonstratorParams):
            raise ParameterError("params", params, "a DemonstratorParams")
        self._lam = np.asarray(params.assumed_inertia, dtype=float)
        self._ups = np.asarray(params.assumed_damping, dtype=float)
        super().__init__(params, plan)

    def step(self, t: float, dt: float, robot_state) -> PersonOutput:
        """Force on the tool attachment for ``[t, t + dt)``.

        Parameters
        ----------
        t, dt : float
            Time since the demonstration began and step, s.
        robot_state : PointState, (position, velocity) or mapping
            Tool attachment point, world frame, shapes (3,), m and m/s.

        Returns
        -------
        PersonOutput
            ``force`` (3,) N; ``log`` with ``phase``, ``phase_code`` (the index of ``phase`` in
            :data:`~.comanip_plan.PHASES`, the segmentation's ground truth), ``p_ref`` (3,), ``v_ref`` (3,),
            ``support`` (N), ``f_hand`` (3,) (spring-damper part, N), ``saturated``.
        """
        t, dt = check_time(t, dt)
        st = as_point_state(robot_state)
        p = self.params
        if self.start_ is None:
            self.start_ = st.position.copy()
        p_ref, v_ref, a_ref = self.reference(t)
        support = self.support_force(t)
        f_hand = p.stiffness * (p_ref - st.position) + p.damping * (v_ref - st.velocity)
        f_ff = p.feedforward_gain * (self._lam * a_ref + self._ups * v_ref)
        raw = f_hand + f_ff + self._noise_vec()
        raw[2] += support
        force, saturated = saturate_norm(raw, p.force_max)
        phase = self.plan_.phase(t)
        log = {
            "phase": phase,
            # ground truth of the step segmentation: the plan's phase code (PHASES index:
            # 0 rest, 1 lift, 2 carry, 3 lower), logged as the ``demonstrator_phase_code`` column
            "phase_code": float(PHASES.index(phase)),
            "p_ref": p_ref,
            "v_ref": v_ref,
            "support": support,
            "f_hand": f_hand,
            "saturated": saturated,
        }
        return PersonOutput(force, log)


__all__ = ["Demonstrator", "DemonstratorParams"]
