"""The co-carrier: the older user holding the object's other end (Secs 3 and 7.3).

They know the task (the same lift/carry/lower plan as the demonstrator, reacting ``delay`` s
later) and move their end with a spring-damper hand toward ``start + displacement(t - delay)``,
supporting their share of the object's weight. On any axis listed in ``follow_axes`` they
instead follow the object compliantly: their hand target ``x_f`` trails the end point with a
first-order lag, ``x_f' = (x - x_f) / lag``, and the force there is
``k_f (x_f - x) + c (x_f' - v)`` (a light drag against the motion). All axes on the plan suits
the demonstration phase; following in x and y and planning in z suits the reproduction phase,
where the robot leads the carry and the user lifts and lowers their end::

    f = sat_{f_max}( s(t) share m g e_z + k (x_ref - x) + c (v_ref - v) )   (plan axes)

Waiting for the carry (``wait_speed``): a co-carrier who follows the object horizontally does
not start their planned lower while it still moves horizontally faster than ``wait_speed``
(m/s, default 0.005): their plan's clock stops at the lower's start until the carry has come to
rest, as a partner who sees the object still travelling would wait (``wait_speed = inf``: the
plan's own timing, whatever the robot does). Keeping the load (``keep_fraction``): during
their lower, the same co-carrier does not lower their hand away from the object: while their
upward force falls below their share of the weight (their hand is ahead of the object, which
the robot still holds up), their plan's clock slows, to a stop at ``keep_fraction`` of the
share, so that they lower with the object as a partner who feels it get lighter does (0: never;
docs/people.md). On the plan axes alone (the demonstrations) the plan runs on its own clock.

Grip loss (the co-carrier lets go): from the first step at which ``t >= release_time`` or
their grip has travelled ``release_travel`` m horizontally from where it started, the hand
force is zero for the rest of the run (their share of the weight falls onto the robot's
tool). The step logs the event ``release`` once (the runner records ``cocarrier:release``)
and, when a release is configured, the column ``released`` (0/1). Both default to ``inf``
(never).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...core.constants import GRAVITY
from ...core.errors import ParameterError
from ...core.validation import nonnegative, positive
from .comanip_plan import ComanipTaskParams, TaskPlan
from .person import PersonOutput, as_point_state, check_time, saturate_norm
from .plausible import plausible, plausible_hand
from .task_hand import TaskHand, check_hand_params


@dataclass(frozen=True)
class CoCarrierParams:
    """Parameters of :class:`CoCarrier` (SI units).

    Attributes
    ----------
    stiffness, damping : float
        Hand spring (N/m) and damper (N s/m) toward the plan reference.
    force_max : float
        Saturation of the force norm, N.
    object_mass : float
        Object mass, kg.
    weight_share : float
        Fraction of the object's weight the co-carrier supports, [0, 1].
    gravity : float
        m/s^2.
    support : {"task", "always"}
        As in :class:`~wmm_assist.sim.people.demonstrator.DemonstratorParams`.
    support_ramp : float
        s.
    delay : float
        Reaction delay behind the plan, s.
    follow_axes : tuple of 3 bools
        World axes (x, y, z) on which the co-carrier follows instead of leading.
    follow_lag, follow_stiffness : float
        Lag of the follower's hand target (s, > 0) and its spring (N/m).
    force_noise : float
        Std of white noise on each force component, N.
    task : ComanipTaskParams
    release_time : float
        s from the run's start at which the co-carrier lets go (``inf``: never).
    release_travel : float
        m; they let go once their grip is this far (horizontally) from its start (``inf``:
        never). The first of the two triggers.
    wait_speed : float
        m/s (> 0, ``inf``: never wait); see the module docstring.
    keep_fraction : float
        [0, 1); see the module docstring.
    """

    stiffness: float = 300.0
    damping: float = 30.0
    force_max: float = 100.0
    object_mass: float = 1.0
    weight_share: float = 0.5
    gravity: float = GRAVITY
    support: str = "task"
    support_ramp: float = 0.3
    delay: float = 0.1
    follow_axes: tuple[bool, bool, bool] = (False, False, False)
    follow_lag: float = 0.2
    follow_stiffness: float = 100.0
    force_noise: float = 0.0
    task: ComanipTaskParams = field(default_factory=ComanipTaskParams)
    release_time: float = math.inf
    release_travel: float = math.inf
    wait_speed: float = 0.005
    keep_fraction: float = 0.5

    def __post_init__(self):
        check_hand_params(self)
        plausible_hand(self)  # ranges and sources: .plausible
        nonnegative("delay", self.delay)
        fa = self.follow_axes
        if not (isinstance(fa, tuple) and len(fa) == 3 and all(isinstance(b, bool) for b in fa)):
            raise ParameterError("follow_axes", fa, "a tuple of 3 bools (x, y, z)")
        positive("follow_lag", self.follow_lag)
        if not (isinstance(self.wait_speed, int | float) and self.wait_speed > 0):
            raise ParameterError("wait_speed", self.wait_speed, "a number > 0 (m/s; inf: never)")
        nonnegative("follow_stiffness", self.follow_stiffness)
        if not (isinstance(self.keep_fraction, int | float) and 0 <= self.keep_fraction < 1):
            raise ParameterError("keep_fraction", self.keep_fraction, "a number in [0, 1)")
        plausible("delay", self.delay, "reaction_delay")
        plausible("follow_lag", self.follow_lag, "time_constant")
        plausible("follow_stiffness", self.follow_stiffness, "drag_stiffness")
        for name in ("release_time", "release_travel"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not v > 0:
                raise ParameterError(name, v, "a number > 0 (inf: never)")

    @property
    def releases(self) -> bool:
        """True when a grip loss is configured."""
        return math.isfinite(self.release_time) or math.isfinite(self.release_travel)


class CoCarrier(TaskHand):
    """The co-carrier: ``reset(seed)``, then ``step(t, dt, end_state) -> (force, log)``.

    Reset with the demonstrator's seed to share its plan (or pass the same ``plan``).

    Parameters
    ----------
    params : CoCarrierParams
    plan : TaskPlan, optional
    """

    _noise_stream = 2

    def __init__(self, params: CoCarrierParams | None = None, plan: TaskPlan | None = None):
        params = params if params is not None else CoCarrierParams()
        if not isinstance(params, CoCarrierParams):
            raise ParameterError("params", params, "a CoCarrierParams")
        self._follow = np.array(params.follow_axes, dtype=bool)
        super().__init__(params, plan)

    def reset(self, seed: int | np.random.Generator = 0, start=None) -> None:
        super().reset(seed, start)
        self._trail: np.ndarray | None = None
        self.released_at = math.nan  # time the co-carrier let go (s), NaN while holding
        self._hold = 0.0  # s the plan's clock has waited (the carry's end, the object)
        self._lowering = False
        self._rate = 1.0  # the plan clock's rate while keeping the load

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The planned world reference at ``t`` (delayed by ``delay``), each (3,)."""
        return super().reference(self._plan_t(t))

    def phase(self, t: float) -> str:
        """The co-carrier's own phase at ``t`` (delayed plan)."""
        return self.plan_.phase(self._plan_t(t))

    def support_force(self, t: float) -> float:
        return super().support_force(self._plan_t(t))

    def _plan_t(self, t: float) -> float:
        """The co-carrier's plan time at ``t``: delayed, and stopped while waiting."""
        return t - self.params.delay - self._hold

    def _wait(self, t: float, v: np.ndarray) -> None:
        """Stop the plan's clock at the lower's start while the object moves horizontally."""
        if self._lowering or not (self._follow[0] and self._follow[1]):
            return
        if self.plan_.phase(self._plan_t(t)) != "lower":
            return
        if math.hypot(v[0], v[1]) > self.params.wait_speed:  # pin the clock at the start
            t0 = self.plan_.step_bounds("lower")[0]
            self._hold = max(self._hold, t - self.params.delay - t0)
        else:
            self._lowering = True

    def _keep(self, t: float, dt: float, lift: float, share: float) -> None:
        """Slow the plan's clock while lowering ahead of the object: its rate for the next
        step falls from 1 at an upward force ``lift`` of the full ``share`` (N) to 0 at
        ``keep_fraction`` of it, and the hand's planned speed with it."""
        rate, k = 1.0, self.params.keep_fraction
        if (k > 0.0 and self._lowering and not self._follow[2] and share > 0.0
                and self.plan_.phase(self._plan_t(t)) == "lower"):  # fmt: skip
            rate = min(max((lift / share - k) / (1.0 - k), 0.0), 1.0)
        self._hold += (1.0 - self._rate) * dt
        self._rate = rate

    def step(self, t: float, dt: float, robot_state) -> PersonOutput:
        """Force on the object's far end for ``[t, t + dt)``.

        Parameters
        ----------
        t, dt : float
            s.
        robot_state : PointState, (position, velocity) or mapping
            The object's far end (the co-carrier's grip), world frame, (3,), m and m/s.

        Returns
        -------
        PersonOutput
            ``force`` (3,) N; ``log`` with ``phase``, ``p_ref`` (3,), ``v_ref`` (3,),
            ``support`` (N), ``saturated``; ``released`` (0/1) when a release is
            configured, and ``events`` ``("release",)`` on the step they let go.
        """
        t, dt = check_time(t, dt)
        st = as_point_state(robot_state)
        p = self.params
        x, v = st.position, st.velocity
        if self.start_ is None:
            self.start_ = x.copy()
        if self._trail is None:
            self._trail = x.copy()
        self._wait(t, v)
        p_ref, v_ref, _ = self.reference(t)
        if self._rate < 1.0:  # waiting for the object: the hand slows with the clock
            v_ref = np.array([v_ref[0], v_ref[1], self._rate * v_ref[2]])
        if p.releases:
            released = self._released(t, x)
            if released is not None:
                return released
        f = p.stiffness * (p_ref - x) + p.damping * (v_ref - v)
        trail_rate = (x - self._trail) / p.follow_lag
        f_follow = p.follow_stiffness * (self._trail - x) + p.damping * (trail_rate - v)
        f = np.where(self._follow, f_follow, f)
        p_ref = np.where(self._follow, self._trail, p_ref)
        v_ref = np.where(self._follow, trail_rate, v_ref)
        support = self.support_force(t)
        self._keep(t, dt, f[2] + support, support)
        f = f + self._noise_vec()
        f[2] += support
        force, saturated = saturate_norm(f, p.force_max)
        log = {
            "phase": self.phase(t),
            "p_ref": p_ref,
            "v_ref": v_ref,
            "support": support,
            "saturated": saturated,
        }
        if p.releases:
            log["released"] = 0.0
        # the follower's hand target trails the end point (exact first-order update)
        self._trail = self._trail + (1.0 - math.exp(-dt / p.follow_lag)) * (x - self._trail)
        return PersonOutput(force, log)

    def _released(self, t: float, x: np.ndarray) -> PersonOutput | None:
        """The output after the co-carrier let go (None while they hold)."""
        p = self.params
        first = False
        if math.isnan(self.released_at):
            travel = float(np.hypot(*(x[:2] - self.start_[:2])))
            if t < p.release_time - 1e-12 and travel < p.release_travel:
                return None
            self.released_at, first = t, True
        log = {"phase": self.phase(t), "p_ref": x.copy(), "v_ref": np.zeros(3), "support": 0.0,
               "saturated": False, "released": 1.0}  # fmt: skip
        if first:
            log["events"] = ("release",)
        return PersonOutput(np.zeros(3), log)


__all__ = ["CoCarrier", "CoCarrierParams"]
