"""A walker user as a person: a body with mass that walks by its own propulsion, arms as
spring-dampers to the handles, a support load, variability, and a reaction to the walker.

API (the same ``reset(seed)`` / ``step(t, dt, state) -> PersonOutput`` as every simulated
person, so it plugs into ``backends/sim/runner.Simulation`` as a ``Contact``)::

    person = WalkingPerson(WalkingPersonParams(...), timeline=[{"t": 20, "event": "turn"}])
    # one contact at the handle-bar centre (as WalkerUser; no yaw torque):
    Contact("user", person, "tool", ("handle_left", "handle_right"))
    # or one contact per hand (forces differ: f_y and a yaw torque tau_z, needed for turns):
    [Contact(f"user_{side}", hand, f"handle_{side}") for side, hand in person.hands().items()]

With hands, the "left" hand's ``reset(seed)`` resets the person (the right one's is ignored),
and the body advances once both hands were stepped for a time ``t``.

Model (planar, world frame; details and sources in docs/people.md). Body position ``b``,
velocity ``u``, heading ``psi`` (the intent's, turned by ``turn`` events), ``e = e(psi)``:

    v_int = w p v_bar_walk s_k D(t) r (1 + a sin(2 pi phi))          intended speed
    v_tgt = v_int e - (n . (b - x_c)) / T_c n                        centred behind the bar
    F_p   = sat_{F_max}( m/tau_p (v_tgt - u) + m/(tau_p T_i) I + f_act e )   propulsion,
                                                                     I' = v_tgt - u
    m u'  = F_p - f_xy                                               arms push the body back
    f_i   = sat( k/2 (a_i - x_i) + c/2 (a_i' - v_i) + noise )        hand i on handle i
    a_i   = b + R(psi) (d, y_i),   y_left = +hand_offset              the shoulder-side anchor
    f_act = g_lag max(v_int - e.v_h, 0) - g_lead max(e.v_h - v_int, 0)    active reaction
    f_z   = -clip(L D_L(t) + w A sin(2 pi phi + phi_L), 0, f_z,max)      support load

``phi``: gait phase of :class:`~wmm_assist.sim.people.gait_variability.StrideClock` (stride
``k`` with its own period and speed factor ``s_k``); ``D``, ``D_L``: fatigue drifts; ``r`` in
[0, 1]: effort reaction (the filtered push above ``comfort_force`` lowers the intent, to 0 at
``stop_force``). A walker that lags compresses the arms and the propulsion's correction and
``g_lag`` push harder; one that runs ahead stretches them and pulls the body, the propulsion
brakes and ``g_lead`` brakes harder (``f_act`` acts through the legs, so the arms feel it).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from ...core.errors import ParameterError
from .gait_variability import StrideClock
from .person import PersonOutput, as_point_state, check_time, seed_streams
from .timeline import Timeline
from .walking_intent import WalkingIntent
from .walking_params import WALKING_EVENTS, WalkingPersonParams

SIDES = ("left", "right")
_FILTER_TIME = 0.5  # s, low-pass of the felt push (effort reaction)
_REACH_RELAX = 1.0  # s, the arms' rest length returns to rest_reach after a re-grip


class WalkingPerson(WalkingIntent):
    """The walking person: ``reset(seed)``, ``step(t, dt, handle_centre_state)``, ``hands()``.

    Parameters
    ----------
    params : WalkingPersonParams
    timeline : Timeline or iterable of events (spec :data:`WALKING_EVENTS`), optional
    """

    def __init__(self, params: WalkingPersonParams | None = None, timeline: Any = ()):
        self.params = params if params is not None else WalkingPersonParams()
        if not isinstance(self.params, WalkingPersonParams):
            raise ParameterError("params", params, "a WalkingPersonParams")
        if isinstance(timeline, Timeline):
            timeline = timeline.events
        if not isinstance(timeline, Iterable):
            raise ParameterError("timeline", timeline, "a Timeline or a list of events")
        self.timeline = Timeline(timeline, WALKING_EVENTS)
        self._hands: dict[str, _Hand] | None = None
        self.reset(0)

    # --- public --------------------------------------------------------------------------

    def hands(self) -> dict[str, _Hand]:
        """The two hands as people of their own (``{"left": ..., "right": ...}``)."""
        if self._hands is None:
            self._hands = {s: _Hand(self, s) for s in SIDES}
        return self._hands

    def reset(self, seed: int | np.random.Generator = 0) -> None:
        """Restart (standing, placed at the first step) with the randomisation of ``seed``.

        The seed draws this walk's mean speed and period (``trial_*_cv``), its strides and the
        force noise: walks with different seeds differ as repeated walks of one person do.
        """
        p = self.params
        rng_trial, rng_noise, rng_gait = seed_streams(seed, 3)
        zs, zt = np.clip(rng_trial.standard_normal(2), -3.0, 3.0)
        self.mean_speed_ = p.mean_speed * (1.0 + p.trial_speed_cv * float(zs))
        self.gait_period_ = p.gait_period * (1.0 + p.trial_period_cv * float(zt))
        phase = float(rng_trial.uniform(0.0, 2.0 * math.pi))
        self.support_phase_ = phase if p.support_phase is None else float(p.support_phase)
        self.clock = StrideClock(
            self.gait_period_,
            p.stride_period_cv,
            p.stride_speed_cv,
            p.stride_correlation,
            rng_gait,
            p.gait_phase,
        )
        self._noise = rng_noise
        self._b: tuple[float, float] | None = None  # body, velocity, integral: floats (x, y)
        self._u = (0.0, 0.0)
        self._integral = (0.0, 0.0)
        self._psi0 = math.atan2(p.heading[1], p.heading[0])
        self._turn: tuple[float, float, float, float] | None = None  # t0, psi_from, dpsi, dur
        self._idx = 0
        self._holding = True
        self._want_hold = True
        self._w = 0.0
        self._w_target = 1.0 if p.start_walking else 0.0
        self._pace = 1.0
        self._pace_target = 1.0
        self._lean = (0.0, p.support_load, p.support_load, 0.0)
        self._stumble: tuple[float, float, float, float, bool, float] | None = None
        self._push_filt = 0.0
        self._reach = p.rest_reach
        self._regrip: tuple[float, float, float, bool] | None = None  # t0, off, hold, go
        self._t0: float | None = None
        self._tick: dict | None = None
        self._last_gap: float | None = None
        self._propulsion = 0.0

    @property
    def holding(self) -> bool:
        """Whether the person holds the handles now."""
        return self._holding

    def position(self) -> np.ndarray:
        """Body position (world, z = 0), shape (3,), m; NaN before the first step."""
        if self._b is None:
            return np.full(3, np.nan)
        return np.array((self._b[0], self._b[1], 0.0))

    def velocity(self) -> np.ndarray:
        """Body velocity (world, planar), shape (2,), m/s."""
        return np.array(self._u)

    def step(self, t: float, dt: float, robot_state) -> PersonOutput:
        """Force on the handle-bar centre for ``[t, t + dt)``; advances the body to ``t + dt``.

        Parameters
        ----------
        t, dt : float
            s.
        robot_state : PointState, (position, velocity) or mapping
            Handle-bar centre, world frame, (3,), m and m/s.

        Returns
        -------
        PersonOutput
            ``force`` (3,) N on the walker (z up: leaning gives f_z < 0); ``log`` with
            ``v_intended``, ``v_user`` (m/s, along the heading), ``p_user`` (3,), ``gap`` (m),
            ``heading`` (rad), ``holding``, ``walking``, ``stumbling``, ``regrip`` (holding
            still after a re-grip), ``intent_scale``, ``propulsion`` (N, along the heading, of the
            previous step), ``load`` (N),
            ``gait_phase``, ``gait_cycle``, ``saturated``, ``events``.
        """
        t, dt = check_time(t, dt)
        st = as_point_state(robot_state)
        tick = self._begin(t, dt, st.position[:2], None)
        x, v = st.position[:2], st.velocity[:2]
        f_xy, sat = self._hand_force(tick, x, v, (0.0, 0.0), 1.0)
        tick["centre"] = (x, v)
        force = np.array([f_xy[0], f_xy[1], -tick["fz"]])
        tick["forces"]["centre"] = force
        log = self._log(tick, sat)
        self._finish(tick)
        return PersonOutput(force, log)

    # --- one people step -----------------------------------------------------------------

    def _begin(self, t: float, dt: float, x_first: np.ndarray, side: str | None) -> dict:
        p = self.params
        if self._b is None:
            e0 = np.array([math.cos(self._psi0), math.sin(self._psi0)])
            n0 = np.array([-e0[1], e0[0]])
            centre = x_first - (0.0 if side is None else _y(side, p)) * n0
            self._b = tuple((centre - p.rest_reach * e0).tolist())
            self._t0 = t
        events: list[str] = []
        fired, self._idx = self.timeline.due(self._idx, t)
        for ev in fired:
            self._apply(ev, t, events)
        psi, dpsi = self._heading(t)
        e = (math.cos(psi), math.sin(psi))
        stumbling, halted, lunge = self._stumbling(t)
        regrip_still = self._regrip_update(t, events)
        minutes = max(t - (self._t0 or 0.0), 0.0) / 60.0
        drift_v = max(1.0 - p.fatigue_speed_per_min * minutes, 0.5)
        drift_l = 1.0 + p.fatigue_load_per_min * minutes
        ck = self.clock
        gait = math.sin(2.0 * math.pi * ck.phase)
        scale = self._intent_scale()
        v_int = (self._w * self._pace * self.mean_speed_ * ck.speed_factor * drift_v * scale) * (
            1.0 + p.speed_amplitude * gait
        )
        load = self._load(t) * drift_l + self._w * p.support_swing * math.sin(
            2.0 * math.pi * ck.phase + self.support_phase_
        )
        load = max(load, self._stumble_force(t))
        saturated_z = load > p.vertical_max
        fz = min(max(load, 0.0), p.vertical_max) if self._holding else 0.0
        tick = {
            "t": t,
            "dt": dt,
            "psi": psi,
            "dpsi": dpsi,
            "e2": e,
            "v_int": v_int,
            "scale": scale,
            "fz": fz,
            "sat_z": saturated_z,
            "lunge": lunge,
            "stumbling": stumbling,
            "halted": halted,
            "regrip": regrip_still,
            "events": events,
            "forces": {},
            "handles": {},
            "centre": None,
        }
        self._tick = tick
        return tick

    def _hand_force(self, tick, x, v, offset_n, share: float):
        """Horizontal force (f_x, f_y) of ``share`` of the arms at handle point ``x``, ``v``."""
        p = self.params
        if not self._holding:
            return (0.0, 0.0), False
        ex, ey = tick["e2"]
        ox, oy = offset_n
        rx, ry = self._reach * ex + ox, self._reach * ey + oy  # anchor relative to the body
        bx, by = self._b
        ux, uy = self._u
        xx, xy = x.tolist()
        vx, vy = v.tolist()
        dpsi = tick["dpsi"]
        k, c = share * p.arm_stiffness, share * p.arm_damping
        extra = share * tick["lunge"]
        fx = k * (bx + rx - xx) + c * (ux - dpsi * ry - vx) + extra * ex
        fy = k * (by + ry - xy) + c * (uy + dpsi * rx - vy) + extra * ey
        if p.force_noise > 0.0:
            nx, ny = self._noise.normal(0.0, p.force_noise * math.sqrt(share), 2).tolist()
            fx += nx
            fy += ny
        lim = share * p.push_max
        norm = math.hypot(fx, fy)
        if norm > lim:
            return (fx * lim / norm, fy * lim / norm), True
        return (fx, fy), False

    def _finish(self, tick: dict) -> None:
        """Advance the body, the gait and the intent to ``t + dt`` with the forces of ``tick``."""
        p = self.params
        dt = tick["dt"]
        ex, ey = tick["e2"]
        fxs = fys = 0.0
        for f in tick["forces"].values():
            fxs += float(f[0])
            fys += float(f[1])
        if tick["centre"] is None:  # hands: the handle-bar centre from the two handles
            hs = list(tick["handles"].values())
            xx = sum(float(h[0][0]) for h in hs) / len(hs)
            xy = sum(float(h[0][1]) for h in hs) / len(hs)
            vx = sum(float(h[1][0]) for h in hs) / len(hs)
            vy = sum(float(h[1][1]) for h in hs) / len(hs)
            if len(hs) == 1:
                y = _y(next(iter(tick["handles"])), p)
                xx, xy = xx + y * ey, xy - y * ex
        else:
            (xx, xy), (vx, vy) = tick["centre"][0].tolist(), tick["centre"][1].tolist()
        bx, by = self._b
        ux, uy = self._u
        v_int = tick["v_int"]
        v_tgt = v_int
        gap = ex * (xx - bx) + ey * (xy - by)
        if not self._holding and self._want_hold and gap > self._reach:
            v_tgt = max(v_int, p.approach_speed)
        # step sideways back behind the bar centre (first order, centring_time)
        lateral = -ey * (bx - xx) + ex * (by - xy)
        cz = lateral / p.centring_time
        errx = v_tgt * ex + cz * ey - ux
        erry = v_tgt * ey - cz * ex - uy
        gain = p.body_mass / p.propulsion_time
        if p.integral_time > 0.0:
            ix, iy = self._integral
            ix, iy = ix + errx * dt, iy + erry * dt
            lim = p.propulsion_max * p.integral_time / gain
            ni = math.hypot(ix, iy)
            if ni > lim:
                ix, iy = ix * lim / ni, iy * lim / ni
            self._integral = (ix, iy)
            fpx = gain * (errx + ix / p.integral_time)
            fpy = gain * (erry + iy / p.integral_time)
        else:
            fpx, fpy = gain * errx, gain * erry
        # the active reaction: drive harder behind a lagging walker, brake behind a leading one
        v_h = ex * vx + ey * vy
        act = p.lag_gain * max(v_int - v_h, 0.0) - p.lead_gain * max(v_h - v_int, 0.0)
        if self._holding:
            fpx += act * ex
            fpy += act * ey
        nf = math.hypot(fpx, fpy)
        if nf > p.propulsion_max:
            fpx, fpy = fpx * p.propulsion_max / nf, fpy * p.propulsion_max / nf
        self._propulsion = ex * fpx + ey * fpy
        ux += dt * (fpx - fxs) / p.body_mass
        uy += dt * (fpy - fys) / p.body_mass
        bx += dt * ux
        by += dt * uy
        # the body cannot be inside the walker: it is pushed back, at the walker's speed at most
        gap = ex * (xx - bx) + ey * (xy - by)
        self._last_gap = gap
        if gap < p.min_reach:
            bx -= (p.min_reach - gap) * ex
            by -= (p.min_reach - gap) * ey
            ue, vh = ex * ux + ey * uy, ex * vx + ey * vy
            if ue > vh:
                ux -= (ue - vh) * ex
                uy -= (ue - vh) * ey
        self._b = (bx, by)
        self._u = (ux, uy)
        # the felt push (effort) and the smoothed intent
        push = ex * fxs + ey * fys if self._holding else 0.0
        self._push_filt += (1.0 - math.exp(-dt / _FILTER_TIME)) * (push - self._push_filt)
        tau = p.speed_time_constant
        alpha = 1.0 if tau == 0.0 else 1.0 - math.exp(-dt / tau)
        w_target = 0.0 if (tick["halted"] or tick["regrip"]) else self._w_target
        if tick["halted"]:
            alpha = max(alpha, 1.0 - math.exp(-dt / 0.1))
        self._w += alpha * (w_target - self._w)
        self._pace += alpha * (self._pace_target - self._pace)
        if self._w > 0.5 and self._regrip is None:
            self._reach += (1.0 - math.exp(-dt / _REACH_RELAX)) * (p.rest_reach - self._reach)
        self.clock.advance(dt)
        self._tick = None

    def _log(self, tick: dict, saturated: bool) -> dict[str, Any]:
        ex, ey = tick["e2"]
        if tick["centre"] is not None:
            xx, xy = tick["centre"][0][:2].tolist()
        else:  # a hand: the bar centre from its handle (the bar's yaw taken as the heading's)
            side, (x, _) = next(iter(tick["handles"].items()))
            y = _y(side, self.params)
            xx, xy = float(x[0]) + y * ey, float(x[1]) - y * ex
        bx, by = self._b
        ux, uy = self._u
        return {
            "v_intended": tick["v_int"],
            "v_user": ex * ux + ey * uy,
            "p_user": self.position(),
            "gap": ex * (xx - bx) + ey * (xy - by),
            "heading": tick["psi"],
            "holding": self._holding,
            "walking": self._w,
            "stumbling": tick["stumbling"],
            "regrip": tick["regrip"],
            "intent_scale": tick["scale"],
            "propulsion": self._propulsion,
            "load": tick["fz"],
            "gait_phase": self.clock.phase,
            "gait_cycle": self.clock.cycle,
            "saturated": saturated or tick["sat_z"],
            "events": tuple(tick["events"]),
        }

    # --- hands ---------------------------------------------------------------------------

    def _hand_step(self, side: str, t: float, dt: float, robot_state) -> PersonOutput:
        t, dt = check_time(t, dt)
        st = as_point_state(robot_state)
        tick = self._tick
        if tick is not None and (tick["t"] != t or side in tick["handles"]):
            self._finish(tick)  # the other hand was not stepped: advance with what there is
            tick = None
        if tick is None:
            tick = self._begin(t, dt, st.position[:2], side)
        x, v = st.position[:2], st.velocity[:2]
        ex, ey = tick["e2"]
        y = _y(side, self.params)
        offset = (-y * ey, y * ex)
        f_xy, sat = self._hand_force(tick, x, v, offset, 0.5)
        force = np.array([f_xy[0], f_xy[1], -0.5 * tick["fz"]])
        tick["forces"][side] = force
        tick["handles"][side] = (x, v)
        # the left hand logs the person (and the step's events, once); the right only itself
        log = self._log(tick, sat) if side == "left" else {"saturated": sat}
        if len(tick["handles"]) == len(SIDES):
            self._finish(tick)
        return PersonOutput(force, log)


def _y(side: str, p: WalkingPersonParams) -> float:
    """Lateral offset of a hand from the handle-bar centre (left of the heading: +)."""
    return p.hand_offset if side == "left" else -p.hand_offset


class _Hand:
    """One hand of a :class:`WalkingPerson`, a person of its own for a per-handle Contact."""

    def __init__(self, person: WalkingPerson, side: str):
        self.person = person
        self.side = side

    def reset(self, seed: int | np.random.Generator = 0) -> None:
        """The left hand resets the person; the right hand's reset does nothing."""
        if self.side == "left":
            self.person.reset(seed)

    def step(self, t: float, dt: float, robot_state) -> PersonOutput:
        """Force of this hand on its handle for ``[t, t + dt)`` (state: that handle's point)."""
        return self.person._hand_step(self.side, t, dt, robot_state)
