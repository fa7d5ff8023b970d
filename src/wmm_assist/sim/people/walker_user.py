"""A simulated older walker user who holds the smart walker's handles (Secs 3 and 7.2).

The user walks along a planar heading ``h`` (unit, world xy). Their body position is
``p_u = o + s h`` (``o``: where they stood at the first step, ``s``: progress, m). They want to
walk at the gait-modulated intended speed

    v_int(t) = w p v_bar (1 + a sin(2 pi t / T))

(``w`` in [0, 1]: walking/stopped, ``p``: pace factor, both first-order smoothed), and they hold
the handle-bar centre ``x_h`` through arms modelled as a spring-damper of rest length ``d_rest``:
with the gap ``g = h . (x_h - o) - s`` and the lateral offset ``e = n . (x_h - o)``,

    f_par = k (d_rest - g) + c (v_u - h . v_h)        (push forward > 0)
    f_lat = -k e - c n . v_h                          (keep the walker on their line)
    f_xy  = sat_{push_max}(f_par h + f_lat n)         (norm saturation)

They slow down when the walker resists: the push they would feel walking at ``v_int`` gives

    v_u = v_int (1 - clip((f_probe - f_comfort) / (f_stop - f_comfort), 0, 1)),

so they stop when the walker stops. Invariants: the body never enters the walker
(``g >= d_min``), and if the walker runs away (``g > d_max``) they let go (force 0, event
``"released"``) and, with ``regrab``, walk after it and take hold again at ``g <= d_rest``.
They lean on the handles: ``f_z = -clip(L(t) + w A sin(2 pi t / T + phi), 0, f_z_max)`` (a
stumble presses down harder for a while). Yaw torque (``tau_z`` in the log) is
``yaw_torque``, 0 by default. A :class:`~wmm_assist.sim.people.timeline.Timeline` scripts events
(``stop``, ``go``, ``pace``, ``lean``, ``stumble``, ``release``, ``grab``, ``regrip``: the reset
gesture of a latched stop, docs/safety.md: stop walking, let go for ``pause`` s, take hold
again and stand still until a ``go``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import in_range, nonnegative, positive
from .person import PersonOutput, as_point_state, check_time, saturate_norm, seed_streams
from .person import unit_vector as _unit
from .plausible import plausible
from .timeline import WALKER_EVENTS, Event, Timeline


@dataclass(frozen=True)
class WalkerUserParams:
    """Parameters of :class:`WalkerUser` (SI units).

    Attributes
    ----------
    mean_speed : float
        ``v_bar``, mean intended walking speed, m/s (Sec 7.2: 0.1741).
    gait_period : float
        ``T``, gait cycle period, s (Sec 7.2: 2.25).
    speed_amplitude : float
        ``a`` in [0, 1): relative speed modulation over the gait.
    heading : tuple of 2 floats
        Walking direction in the world xy plane (normalised here).
    arm_stiffness, arm_damping : float
        Arm spring ``k`` (N/m) and damper ``c`` (N s/m).
    push_max : float
        Saturation of the horizontal force norm, N.
    comfort_force, stop_force : float
        Push (N) above which the user slows down, and at which they no longer advance.
        ``comfort_force < stop_force <= push_max``.
    min_reach, rest_reach, max_reach : float
        ``d_min < d_rest < d_max``: arm compression limit, comfortable reach, arm's reach, m.
    lean_load, lean_amplitude : float
        Mean vertical support load (N) and its gait oscillation amplitude (N).
    lean_phase : float or None
        Phase of the load oscillation, rad; ``None`` draws it from the seed.
    gait_phase : float
        Where in the gait cycle the user is at t = 0, as a fraction of the cycle in [0, 1)
        (0: the intended speed is at its mean and rising).
    vertical_max : float
        Saturation of the downward force, N (must exceed every scripted load).
    yaw_torque : float
        Constant yaw torque on the handles, N m (reported as ``tau_z``).
    speed_time_constant : float
        Time constant of starting, stopping and pace changes, s (0: immediate).
    approach_speed : float
        Speed at which a user who wants to hold, but is not holding, walks to the handles, m/s.
    regrab : bool
        After a runaway release, take hold again on reaching ``rest_reach``.
    start_walking : bool
        Whether the user starts walking at t = 0 (else stands until a ``go`` event).
    speed_jitter, period_jitter : float
        Relative, uniform per-reset variation of ``v_bar`` and ``T`` (0: exact).
    force_noise : float
        Standard deviation of white noise added to each force component, N.
    """

    mean_speed: float = 0.1741
    gait_period: float = 2.25
    speed_amplitude: float = 0.3
    heading: tuple[float, float] = (1.0, 0.0)
    arm_stiffness: float = 300.0
    arm_damping: float = 30.0
    push_max: float = 60.0
    comfort_force: float = 25.0
    stop_force: float = 45.0
    min_reach: float = 0.15
    rest_reach: float = 0.35
    max_reach: float = 0.55
    lean_load: float = 10.0
    lean_amplitude: float = 3.0
    lean_phase: float | None = None
    gait_phase: float = 0.0
    vertical_max: float = 100.0
    yaw_torque: float = 0.0
    speed_time_constant: float = 0.3
    approach_speed: float = 0.15
    regrab: bool = True
    start_walking: bool = True
    speed_jitter: float = 0.0
    period_jitter: float = 0.0
    force_noise: float = 0.0

    def __post_init__(self):
        positive("mean_speed", self.mean_speed)
        positive("gait_period", self.gait_period)
        in_range("speed_amplitude", self.speed_amplitude, 0.0, 1.0, high_open=True)
        _unit("heading", self.heading, 2)
        positive("arm_stiffness", self.arm_stiffness)
        nonnegative("arm_damping", self.arm_damping)
        positive("push_max", self.push_max)
        nonnegative("comfort_force", self.comfort_force)
        in_range("stop_force", self.stop_force, self.comfort_force, self.push_max, low_open=True)
        positive("min_reach", self.min_reach)
        in_range("rest_reach", self.rest_reach, self.min_reach, math.inf, low_open=True)
        in_range("max_reach", self.max_reach, self.rest_reach, math.inf, low_open=True)
        nonnegative("lean_load", self.lean_load)
        nonnegative("lean_amplitude", self.lean_amplitude)
        if self.lean_phase is not None:
            in_range("lean_phase", self.lean_phase, -1e3, 1e3)
        in_range("gait_phase", self.gait_phase, 0.0, 1.0, high_open=True)
        in_range("vertical_max", self.vertical_max, self.lean_load + self.lean_amplitude, math.inf)
        in_range("yaw_torque", self.yaw_torque, -1e3, 1e3)
        nonnegative("speed_time_constant", self.speed_time_constant)
        positive("approach_speed", self.approach_speed)
        for name in ("regrab", "start_walking"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(name, getattr(self, name), "true or false")
        in_range("speed_jitter", self.speed_jitter, 0.0, 0.5)
        in_range("period_jitter", self.period_jitter, 0.0, 0.5)
        nonnegative("force_noise", self.force_noise)
        self._check_plausible()

    def _check_plausible(self) -> None:
        """Refuse values no person has (ranges and sources: :mod:`.plausible`)."""
        plausible("mean_speed", self.mean_speed)
        plausible("gait_period", self.gait_period)
        plausible("arm_stiffness", self.arm_stiffness)
        plausible("arm_damping", self.arm_damping)
        plausible("push_max", self.push_max)
        for name in ("comfort_force", "stop_force", "vertical_max"):
            plausible(name, getattr(self, name), "hand_force")
        for name in ("min_reach", "rest_reach", "max_reach"):
            plausible(name, getattr(self, name), "reach")
        plausible("lean_load", self.lean_load, "support_load")
        plausible("lean_amplitude", self.lean_amplitude, "support_swing")
        plausible("yaw_torque", self.yaw_torque, "hand_torque")
        plausible("speed_time_constant", self.speed_time_constant, "time_constant")
        plausible("approach_speed", self.approach_speed, "speed")
        plausible("force_noise", self.force_noise)


class WalkerUser:
    """The walker user: ``reset(seed)``, then ``step(t, dt, handle_state) -> (force, log)``.

    Parameters
    ----------
    params : WalkerUserParams
    timeline : Timeline or iterable of events (see :class:`Timeline`), optional

    Notes
    -----
    ``handle_state`` is the handle-bar centre's world position (3,) and velocity (3,). The
    force (3,) is what the user applies to the walker, world frame, N; z up, so leaning gives
    ``f_z < 0``. Scripted loads above ``vertical_max`` are clipped to it.
    """

    def __init__(self, params: WalkerUserParams | None = None, timeline: Any = ()):
        self.params = params if params is not None else WalkerUserParams()
        if isinstance(timeline, Timeline):
            if timeline.spec is not WALKER_EVENTS:
                timeline = Timeline(timeline.events)
            self.timeline = timeline
        elif isinstance(timeline, Iterable):
            self.timeline = Timeline(timeline)
        else:
            raise ParameterError("timeline", timeline, "a Timeline or a list of events")
        p = self.params
        self._h = _unit("heading", p.heading, 2)
        self._n = np.array([-self._h[1], self._h[0]])
        self.reset(0)

    # --- public --------------------------------------------------------------------------

    def reset(self, seed: int | np.random.Generator = 0) -> None:
        """Restart the user (standing, not yet placed) with the randomisation of ``seed``."""
        p = self.params
        rng_gait, rng_noise = seed_streams(seed, 2)
        self.mean_speed_ = p.mean_speed * (1.0 + rng_gait.uniform(-1, 1) * p.speed_jitter)
        self.gait_period_ = p.gait_period * (1.0 + rng_gait.uniform(-1, 1) * p.period_jitter)
        phase = rng_gait.uniform(0.0, 2.0 * math.pi)
        self.lean_phase_ = phase if p.lean_phase is None else float(p.lean_phase)
        self._noise = rng_noise
        self._origin: np.ndarray | None = None
        self._s = 0.0
        self._idx = 0
        self._holding = True
        self._want_hold = True
        self._w = 0.0
        self._w_target = 1.0 if p.start_walking else 0.0
        self._pace = 1.0
        self._pace_target = 1.0
        self._lean = (0.0, p.lean_load, p.lean_load, 0.0)  # t0, from, to, duration
        self._stumble: tuple[float, float, float, float, bool] | None = None
        self._regrab_at = math.inf

    @property
    def holding(self) -> bool:
        """Whether the user holds the handles now."""
        return self._holding

    def position(self) -> np.ndarray:
        """The user's body position (world, z = 0), shape (3,), m; NaN before the first step."""
        if self._origin is None:
            return np.full(3, np.nan)
        xy = self._origin + self._s * self._h
        return np.array([xy[0], xy[1], 0.0])

    def step(self, t: float, dt: float, robot_state) -> PersonOutput:
        """Force on the handles for ``[t, t + dt)``; advances the user to ``t + dt``.

        Parameters
        ----------
        t, dt : float
            Time and step, s.
        robot_state : PointState, (position, velocity) or mapping
            Handle-bar centre, world frame, shapes (3,), m and m/s.

        Returns
        -------
        PersonOutput
            ``force`` (3,) N on the walker; ``log`` with ``v_intended``, ``v_user`` (m/s),
            ``p_user`` (3,), ``gap`` (m), ``holding``, ``events`` (tuple of names), ``load``
            (base lean load, N), ``walking`` (w), ``stumbling``, ``saturated``, ``tau_z`` (N m).
        """
        t, dt = check_time(t, dt)
        st = as_point_state(robot_state)
        p = self.params
        h, n = self._h, self._n
        if self._origin is None:
            self._origin = st.position[:2] - p.rest_reach * h
            self._s = 0.0
        rel = st.position[:2] - self._origin
        s_h = float(h @ rel)
        lat = float(n @ rel)
        v_par = float(h @ st.velocity[:2])
        v_lat = float(n @ st.velocity[:2])

        events: list[str] = []
        fired, self._idx = self.timeline.due(self._idx, t)
        for ev in fired:
            self._apply(ev, t)
            events.append(ev.name)

        # the body cannot be inside the walker (the walker pushed the user back)
        if s_h - self._s < p.min_reach:
            self._s = s_h - p.min_reach
        gap = s_h - self._s
        stumbling, halted = self._stumbling(t)

        omega_t = 2.0 * math.pi * (t / self.gait_period_ + p.gait_phase)
        v_int = (
            self._w * self._pace * self.mean_speed_ * (1.0 + p.speed_amplitude * math.sin(omega_t))
        )

        if not math.isinf(self._regrab_at) and t >= self._regrab_at:
            # the re-grip: take hold again where they stand
            self._regrab_at = math.inf
            self._want_hold = True
            if gap <= p.max_reach:
                self._holding = True
                events.append("grabbed")
        if self._holding and gap > p.max_reach:
            self._holding = False
            events.append("released")
            self._want_hold = self._want_hold and p.regrab
        if not self._holding and self._want_hold and gap <= p.rest_reach:
            self._holding = True
            events.append("grabbed")

        force = np.zeros(3)
        saturated = False
        tau_z = 0.0
        if self._holding:
            k, c = p.arm_stiffness, p.arm_damping
            spring = k * (p.rest_reach - gap)
            f_probe = spring + c * (v_int - v_par)
            slow = (f_probe - p.comfort_force) / (p.stop_force - p.comfort_force)
            v_u = v_int * (1.0 - min(max(slow, 0.0), 1.0))
            f_par = spring + c * (v_u - v_par)
            f_lat = -k * lat - c * v_lat
            f_xy = f_par * h + f_lat * n
            noise = self._noise.normal(0.0, p.force_noise, 3) if p.force_noise > 0 else None
            if noise is not None:
                f_xy = f_xy + noise[:2]
            f_xy, saturated = saturate_norm(f_xy, p.push_max)
            load = self._load(t) + self._w * p.lean_amplitude * math.sin(omega_t + self.lean_phase_)
            load = max(load, self._stumble_force(t))
            if noise is not None:
                load += noise[2]
            fz = min(max(load, 0.0), p.vertical_max)
            saturated = saturated or load > p.vertical_max
            force[:2] = f_xy
            force[2] = -fz
            tau_z = p.yaw_torque
        else:
            v_u = v_int
            if self._want_hold and gap > p.rest_reach:
                v_u = max(v_int, p.approach_speed)

        log = {
            "v_intended": v_int,
            "v_user": v_u,
            "p_user": self.position(),
            "gap": gap,
            "holding": self._holding,
            "events": tuple(events),
            "load": self._load(t),
            "walking": self._w,
            "stumbling": stumbling,
            "saturated": saturated,
            "tau_z": tau_z,
        }

        # advance the body to t + dt, never into the walker's predicted position
        s_next = self._s + v_u * dt
        self._s = min(s_next, s_h + v_par * dt - p.min_reach)
        tau = p.speed_time_constant
        alpha = 1.0 if tau == 0.0 else 1.0 - math.exp(-dt / tau)
        w_target = 0.0 if halted else self._w_target
        self._w += alpha * (w_target - self._w)
        self._pace += alpha * (self._pace_target - self._pace)
        return PersonOutput(force, log)

    # --- internals -----------------------------------------------------------------------

    def _apply(self, ev: Event, t: float) -> None:
        prm = ev.params
        if ev.name == "stop":
            self._w_target = 0.0
        elif ev.name == "go":
            self._w_target = 1.0
        elif ev.name == "pace":
            self._pace_target = float(prm["factor"])
        elif ev.name == "lean":
            self._lean = (t, self._load(t), float(prm["load"]), float(prm["duration"]))
        elif ev.name == "stumble":
            self._stumble = (
                t,
                float(prm["force"]),
                float(prm["duration"]),
                float(prm["rise"]),
                bool(prm["halt"]),
            )
        elif ev.name == "release":
            self._holding = False
            self._want_hold = False
        elif ev.name == "regrip":
            self._w_target = 0.0
            self._holding = False
            self._want_hold = False
            self._regrab_at = t + float(prm["pause"])
        elif ev.name == "grab":
            self._want_hold = True

    def _load(self, t: float) -> float:
        t0, a, b, dur = self._lean
        if dur <= 0.0:
            return b if t >= t0 else a
        return a + (b - a) * min(max((t - t0) / dur, 0.0), 1.0)

    def _stumble_force(self, t: float) -> float:
        if self._stumble is None:
            return 0.0
        t0, force, dur, rise, _ = self._stumble
        tau = t - t0
        if tau < 0.0 or tau >= dur + rise:
            return 0.0
        if rise <= 0.0:
            return force
        return force * min(1.0, tau / rise, (dur + rise - tau) / rise)

    def _stumbling(self, t: float) -> tuple[bool, bool]:
        if self._stumble is None:
            return False, False
        t0, _, dur, rise, halt = self._stumble
        active = t0 <= t < t0 + dur + rise
        return active, active and halt
