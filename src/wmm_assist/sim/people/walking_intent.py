"""The intent side of :class:`~wmm_assist.sim.people.walking_person.WalkingPerson`: its scripted
events (stop, go, pace, speed, lean, stumble, release, grab, turn, regrip) and the profiles they
drive (heading, support load, stumble, effort reaction). A mixin: the state lives in the person.
"""

from __future__ import annotations

import math

from .minjerk import min_jerk_unit
from .timeline import Event


class WalkingIntent:
    """Events and intent profiles of a walking person (mixed into ``WalkingPerson``)."""

    def _apply(self, ev: Event, t: float, events: list[str]) -> None:
        prm = ev.params
        events.append(ev.name)
        if ev.name == "stop":
            self._w_target = 0.0
        elif ev.name == "go":
            self._w_target = 1.0
        elif ev.name == "pace":
            self._pace_target = float(prm["factor"])
        elif ev.name == "speed":
            self._pace_target = float(prm["value"]) / self.mean_speed_
        elif ev.name == "lean":
            self._lean = (t, self._load(t), float(prm["load"]), float(prm["duration"]))
        elif ev.name == "stumble":
            self._stumble = (
                t,
                float(prm["force"]),
                float(prm["duration"]),
                float(prm["rise"]),
                bool(prm["halt"]),
                float(prm["push"]),
            )
        elif ev.name == "release":
            self._holding = False
            self._want_hold = False
            if not prm["walk"]:
                self._w_target = 0.0
        elif ev.name == "grab":
            self._want_hold = True
        elif ev.name == "turn":
            psi, _ = self._heading(t)
            self._turn = (t, psi, math.radians(float(prm["angle"])), float(prm["duration"]))
        elif ev.name == "regrip":
            hold = prm["hold"] if prm["hold"] is not None else self.params.regrip_hold
            self._regrip = (t, float(prm["off"]), float(hold), bool(prm["go"]))
            self._holding = False
            self._want_hold = False
            self._w_target = 0.0

    def _regrip_update(self, t: float, events: list[str]) -> bool:
        """Run a re-grip; returns whether the person now holds still after taking hold."""
        if self._regrip is None:
            return False
        t0, off, hold, go = self._regrip
        if t < t0 + off:
            return False
        if not self._holding:
            self._holding = True
            self._want_hold = True
            self._reach = self._regrip_reach()
            events.append("regrip_grabbed")
        if t < t0 + off + hold:
            return True
        events.append("regrip_held")
        self._regrip = None
        if go:
            self._w_target = 1.0
        return False

    def _regrip_reach(self) -> float:
        """The arms' rest length when taking hold again: where the handles are now."""
        p = self.params
        reach = self._last_gap if self._last_gap is not None else p.rest_reach
        return min(max(reach, p.min_reach), p.max_reach)

    def _heading(self, t: float) -> tuple[float, float]:
        if self._turn is None:
            return self._psi0, 0.0
        t0, psi_a, dpsi, dur = self._turn
        s, ds, _ = (float(v) for v in min_jerk_unit((t - t0) / dur))
        return psi_a + dpsi * s, dpsi * ds / dur

    def _intent_scale(self) -> float:
        p = self.params
        slow = (self._push_filt - p.comfort_force) / (p.stop_force - p.comfort_force)
        return 1.0 - min(max(slow, 0.0), 1.0)

    def _load(self, t: float) -> float:
        t0, a, b, dur = self._lean
        if dur <= 0.0:
            return b if t >= t0 else a
        return a + (b - a) * min(max((t - t0) / dur, 0.0), 1.0)

    def _stumble_profile(self, t: float) -> float:
        if self._stumble is None:
            return 0.0
        t0, _, dur, rise, _, _ = self._stumble
        tau = t - t0
        if tau < 0.0 or tau >= dur + rise:
            return 0.0
        if rise <= 0.0:
            return 1.0
        return min(1.0, tau / rise, (dur + rise - tau) / rise)

    def _stumble_force(self, t: float) -> float:
        return 0.0 if self._stumble is None else self._stumble[1] * self._stumble_profile(t)

    def _stumbling(self, t: float) -> tuple[bool, bool, float]:
        if self._stumble is None:
            return False, False, 0.0
        t0, _, dur, rise, halt, push = self._stumble
        active = t0 <= t < t0 + dur + rise
        return active, active and halt, push * self._stumble_profile(t)
