"""The cooperative-DMP mode's steps of :class:`~.controller.WalkerController` (Algorithm 2 with
the safety layer's decisions, the follow path, the stopped walker, the DMP's events and signals)."""

from __future__ import annotations

import math

from ...safety.base import Action, MonitorFault


class DmpModeSteps:
    """Mixed into :class:`~.controller.WalkerController`: the methods of its ``dmp`` mode."""

    def _dmp_step(self, dt: float, t: float, q, vx: float, obs) -> float:
        dmp = self.dmp
        if self._dmp_anchor:
            dmp.reset(self.progress(q))
            self._dmp_anchor = False
            if self._last_delta2:
                self.events.append((t, "dmp:released", "safety reset"))
            self._last_delta2 = 0
            self._last_delta1 = 0
        opt = self.dmp_options
        if self.follower is not None:
            return self._follow_step(dt, t, obs)
        feed = opt.xf_path == "velocity"
        w = obs.wrench
        own_falls = not self.safety.params.falls_check
        # soft resume: after a reset the attractor's speed (eq 17) rises with the soft start,
        # g_dot = k_g m_dot_ave + k_f xdot_f: the learned gait speed within one second (the walker
        # walks off with the user, no long lag), the user's part over the whole soft start (the
        # push that built up while the walker stood still must not wind the attractor up)
        k_f, k_g = self._soft_coupling(t)
        x_in = 0.0 if feed else vx
        if k_f < 1.0 or k_g < 1.0:
            x_in = k_f * x_in - (1.0 - k_g) * dmp.model.m_dot_ave
        out = dmp.step(
            dt,
            x_in,
            w[0],
            w[2],
            contact=bool(obs.hands_on),
            emergency=None if own_falls else False,
        )
        self._dmp_events(t, out)
        if opt.anchor_on_release and self._last_delta1 and not out.delta1 and not out.delta2:
            # contact lost (not an emergency): re-anchor as on emergency release, g = m, n = 0
            dmp.g = dmp.m
            dmp.n = 0.0
            out = out._replace(g=dmp.m, m_dot=0.0)
        self._last_delta1 = out.delta1
        self._dmp_signals(out)
        v = out.m_dot if math.isfinite(out.m_dot) else 0.0
        if feed and out.delta1:
            v += vx  # "velocity" reading: the user's part added to the DMP's command
        return v

    def _soft_coupling(self, t: float) -> tuple[float, float]:
        """``(k_f, k_g)``: 1 in normal running; after a reset ``k_f`` rises linearly from 0 to
        1 over the soft-start time and ``k_g`` over its first second."""
        lim = self.safety.supervisor.limiter
        if t >= lim.soft_until:
            return 1.0, 1.0
        T = self.safety.params.limits.soft_time
        since = T - (lim.soft_until - t)
        return min(1.0, max(0.0, since / T)), min(1.0, max(0.0, since / min(1.0, T)))

    def _follow_step(self, dt: float, t: float, obs) -> float:
        """``xf_path="follow"``: the DMP runs at its learned speed (``g_dot = m_dot_ave``) as
        the phase-synchronised gait-ripple generator; the follower gives the command."""
        dmp, fol, sig = self.dmp, self.follower, self._sig
        w = obs.wrench
        own_falls = not self.safety.params.falls_check
        out = dmp.step(
            dt, 0.0, w[0], w[2], contact=bool(obs.hands_on),
            emergency=None if own_falls else False,
        )  # fmt: skip
        self._dmp_events(t, out)
        if self._last_delta1 and not out.delta1:
            fol.release()  # contact lost: the walker must not travel on
        self._last_delta1 = out.delta1
        self._dmp_signals(out)
        v_ave = dmp.model.m_dot_ave
        ripple = out.m_dot - v_ave if out.delta1 and math.isfinite(out.m_dot) else 0.0
        f = w[0] if (obs.hands_on and out.delta1) else 0.0
        v = fol.step(dt, f, ripple, v_ave, self.safety.supervisor.limiter.prev[0])
        if out.delta1:
            fol.observe_clock(dt, 1.0 + out.sync_rate)
        if out.delta2:
            v = 0.0
        sig["follow_v_hat"], sig["follow_u"], sig["follow_period"] = fol.v_hat, fol.u, fol.period
        return v

    def _dmp_stopped(self, dt: float, t: float, q, ok_q: bool) -> None:
        """While the safety layer is stopped: the DMP holds its emergency (Delta2 = 1, eq 18
        barrier) if the stop is an emergency; it restarts from the measured position on reset."""
        dmp = self.dmp
        if dmp is None:
            return
        if self.follower is not None:
            self.follower.reset()  # a stop forgets the speed: the resume starts from rest
        sig = self._sig
        if self.safety.supervisor.latch.emergency and ok_q and not self._dmp_anchor:
            out = dmp.step(dt, 0.0, 0.0, 0.0, contact=False, emergency=True)
            self._dmp_events(t, out)
            self._dmp_signals(out)
            return
        self._dmp_anchor = True
        self._last_delta1 = 0
        sig["dmp_m"] = self.progress(q) if ok_q else math.nan
        sig["dmp_delta1"] = 0.0
        sig["dmp_delta2"] = 1.0 if self.safety.supervisor.latch.emergency else 0.0
        sig["dmp_barrier"] = 0.0

    def _dmp_events(self, t: float, out) -> None:
        if out.delta2 != self._last_delta2:
            name = "dmp:emergency" if out.delta2 else "dmp:released"
            self.events.append((t, name, out.reason))
            self._last_delta2 = out.delta2
            if out.delta2 and self.dmp_options.emergency_brake and self.safety.running:
                # the DMP's own rule fired (fall patterns off): the same latched brake
                fault = MonitorFault("dmp_emergency", "cooperative_dmp", t, Action.EMERGENCY,
                                     out.reason or "Delta2")  # fmt: skip
                self.safety.supervisor.trip(fault)

    def _dmp_signals(self, out) -> None:
        sig = self._sig
        sig["dmp_m"] = out.m
        sig["dmp_m_dot"] = out.m_dot
        sig["dmp_g"] = out.g
        sig["dmp_kappa"] = out.kappa
        sig["dmp_delta1"] = float(out.delta1)
        sig["dmp_delta2"] = float(out.delta2)
        sig["dmp_barrier"] = out.barrier
        sig["dmp_gait_s"] = out.gait_s
        sig["dmp_sync_rate"] = out.sync_rate
