"""The user leads: the walker's forward speed from an online estimate of the user's speed
(issue 15; Algorithm 2's personalisation, generalised).

Along the walking direction (x, base frame), per tick with the push ``f`` (N, > 0 forward)::

    Lambda_a u' + Upsilon_a u = f                  assist admittance (exact first-order update)
    v_hat' = k_i (f - f_ref)   (k_i * yield_factor while f < 0),  v_hat in [0, v_max]
    v      = v_hat + sigma r + u,   sigma = v_hat / v_ave,  |sigma r| <= ripple_max v_hat

``v_hat`` is the estimate of the user's speed: it rises while the user pushes harder than the
light ``f_ref`` the walker leaves them and falls while they push less, faster when they pull
back (the feed-forward yields; it never goes below 0, so it never drives backwards). ``r`` is the
cooperative DMP's gait ripple (its ``m_dot - m_dot_ave``, phase-synchronised with the user,
:mod:`.cooperative`), scaled with the estimated speed; off by default (``ripple_gain = 0``): it
is learned from the walker's speed in the VAC-driven learning walks, which lags the user's own
stride, and replayed against a stiff arm it pulls (docs/equations.md, "The gait ripple").
In steady walking the mean push settles at ``f_ref`` whatever the user's speed, and after a
change of intent the estimate follows with the time constant ``1 / (k_i Upsilon_a)``.

Anti-windup: the walker's command is limited downstream (the safety layer's acceleration limit
and forward speed limit). While the last command sent (``sent``, m/s) fell short of the
follower's last output by more than ``windup_tol`` the estimate is not raised, and while it
exceeded it, not lowered (conditional integration): otherwise the push that builds up while
the walker accelerates at its limit winds ``v_hat`` up, the walker overshoots the user and
pulls, and the cycle repeats (a limit cycle at about 1 Hz, seen with stiff arms and heavy
support loads; docs/equations.md, "Walker loop stability (issue 15)"). The speed limit is
treated alike (since 0.8.1; 0.7.0 compared with the output capped at ``v_max``, so the estimate
rose to the cap): a fast walker's pushes in the quick half of each stride, which the walker at
its limit cannot follow, no longer lift ``v_hat`` to the limit, where the walker led them in the
slow half and pulled (docs/equations.md, "The speed limit and fast walkers").

Stability: ``f -> v`` is ``Y_a(s) + k_i / s`` (a damper-mass admittance beside a pure mass
``1 / k_i``), positive real; with the delays, the holds and the population's arms and bodies the
margins are those of :mod:`wmm_assist.skills.walker.stability` (tests: phase margin >= 45 deg
over the prior's grid). The defaults are chosen there (docs/equations.md, "Walker loop
stability (issue 15)").

The gait period is re-estimated from the DMP's synchronised clock (:attr:`period`): the mean
clock rate over the last gait, ``T_hat = T_demo / mean(1 + u)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...core.errors import ParameterError
from ...core.validation import nonnegative, positive

__all__ = ["FollowerParams", "SpeedFollower"]


@dataclass(frozen=True)
class FollowerParams:
    """Parameters of :class:`SpeedFollower` (module docstring; SI units).

    inertia, damping : Lambda_a (N s^2/m), Upsilon_a (N s/m) of the assist admittance.
    adapt_gain : k_i (m/s per N s). force_ref : f_ref (N, >= 0). yield_factor : >= 1.
    ripple_max : bound on the ripple relative to ``v_hat`` (>= 0). ripple_gain : scale of the
    DMP's ripple (>= 0; 0, the default, switches it off; 1 replays it as learned). v_max :
    largest ``v_hat`` (m/s; the walker controller lowers it to its forward speed limit).
    lateral_inertia, lateral_damping : the sideways admittance (N s^2/m, N s/m);
    yaw_inertia, yaw_damping : the yaw admittance (N m s^2/rad, N m s/rad). In turns the walker
    follows the user's sideways and yaw intent through these (constant admittances, faster than
    the paper's VAC, so a turn does not build up the side force; margins in
    :mod:`wmm_assist.skills.walker.stability`).
    sync_lead : the phase synchronisation's reference lead for this path (deg, in [0, 90];
    :class:`~wmm_assist.learning.dmp.phase_sync.PhaseSyncParams` ``reference_lead``).
    windup_tol : m/s (> 0; ``inf`` turns the anti-windup off): how far the command sent may
    differ from the follower's output before the estimate stops integrating that way.
    """

    inertia: float = 2.0
    damping: float = 70.0
    adapt_gain: float = 0.015
    force_ref: float = 2.0
    yield_factor: float = 2.5
    ripple_max: float = 0.5
    ripple_gain: float = 0.0
    v_max: float = 1.0
    lateral_inertia: float = 2.0
    lateral_damping: float = 70.0
    yaw_inertia: float = 1.0
    yaw_damping: float = 6.0
    sync_lead: float = 45.0
    windup_tol: float = 0.1

    def __post_init__(self):
        for name in ("inertia", "damping", "v_max", "lateral_inertia", "lateral_damping",
                     "yaw_inertia", "yaw_damping"):  # fmt: skip
            positive(name, getattr(self, name))
        for name in ("adapt_gain", "force_ref", "ripple_max", "ripple_gain"):
            nonnegative(name, getattr(self, name))
        if not self.windup_tol > 0.0:
            raise ParameterError("windup_tol", self.windup_tol, "a number > 0 (m/s; inf: off)")
        if not (0.0 <= self.sync_lead <= 90.0):
            raise ParameterError("sync_lead", self.sync_lead, "in [0, 90] deg")
        if not (self.yield_factor >= 1.0 and math.isfinite(self.yield_factor)):
            raise ParameterError("yield_factor", self.yield_factor, "a finite number >= 1")

    @property
    def adapt_time(self) -> float:
        """Time constant (s) of the speed estimate against a damping-like user."""
        return math.inf if self.adapt_gain == 0 else 1.0 / (self.adapt_gain * self.damping)


class SpeedFollower:
    """``reset()``, ``step(dt, f, ripple, v_ave) -> v`` (m/s), ``release()`` on letting go."""

    def __init__(self, params: FollowerParams | None = None, period: float = math.nan):
        self.params = params or FollowerParams()
        if not isinstance(self.params, FollowerParams):
            raise ParameterError("params", params, "a FollowerParams")
        self._t_demo = float(period)
        self._dt = math.nan
        self._a = 0.0
        self.reset()

    def reset(self) -> None:
        """At rest: no speed estimate, admittance at rest."""
        self.u = 0.0
        self.v_hat = 0.0
        self.v = 0.0
        self._rate_sum = 0.0
        self._rate_time = 0.0
        self.period = self._t_demo

    def release(self) -> None:
        """The user let go: forget the speed estimate (the walker must not travel on)."""
        self.v_hat = 0.0

    def observe_clock(self, dt: float, rate: float) -> None:
        """Accumulate the DMP clock's rate ``1 + u`` (the period estimate, module docstring)."""
        if not (math.isfinite(rate) and rate > 0.0 and math.isfinite(self._t_demo)):
            return
        self._rate_sum += rate * dt
        self._rate_time += dt
        if self._rate_time >= self._t_demo:
            self.period = self._t_demo * self._rate_time / self._rate_sum
            self._rate_sum = self._rate_time = 0.0

    def step(self, dt: float, f: float, ripple: float = 0.0, v_ave: float = math.nan,
             sent: float = math.nan) -> float:  # fmt: skip
        """One tick: push ``f`` (N), the DMP's ripple ``ripple`` (m/s) at its learned speed
        ``v_ave`` (m/s), ``sent`` the forward command sent last tick (m/s; NaN: unknown, no
        anti-windup). Non-finite inputs count as no push and no ripple."""
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ParameterError("dt", dt, "a finite number > 0")
        p = self.params
        if dt != self._dt:
            self._a = math.exp(-dt * p.damping / p.inertia)
            self._dt = dt
        if not math.isfinite(f):
            f = 0.0
        self.u = self._a * self.u + (1.0 - self._a) * f / p.damping
        k = p.adapt_gain * (p.yield_factor if f < 0.0 else 1.0)
        step = dt * k * (f - p.force_ref)
        # > 0: the walker was held below the last output (NaN: unknown)
        short = self.v - sent
        if (short > p.windup_tol and step > 0.0) or (short < -p.windup_tol and step < 0.0):
            step = 0.0  # conditional integration (module docstring)
        self.v_hat = min(max(self.v_hat + step, 0.0), p.v_max)
        r = 0.0
        if p.ripple_gain > 0.0 and math.isfinite(ripple) and math.isfinite(v_ave) and v_ave > 0:
            r = p.ripple_gain * ripple * self.v_hat / v_ave
            lim = p.ripple_max * self.v_hat
            r = min(max(r, -lim), lim)
        self.v = self.v_hat + r + self.u
        return self.v
