"""Cooperative DMP (paper eqs 15-19) run as the Algorithm 2 controller, one axis (x).

State: position ``m`` (m), ``n`` (m; ``tau m_dot = n + A``), moving attractor ``g`` (m) and the
gait clock ``s`` (s since the current gait started, restarted every ``T_demo``). Per tick:

- contact = ``f_z <= -f_z_contact`` or ``f_x >= f_x_in``; normal load = ``f_z >= -f_z_lim`` and
  ``f_x <= f_x_lim``; ``Delta1 = contact and normal and no emergency`` (Steps 2-6).
- emergency (Steps 7-8) = ``f_z < -f_z_lim`` or ``f_x > f_x_lim`` or a non-finite input. It
  latches: ``Delta2 = 1``, ``g`` frozen, ``m_L = max(g, m) + delta_g`` fixed at the trigger.
  With ``release="rest"`` it clears once the load is normal and the walker is at rest
  (``|m_dot| <= v_rest``), re-anchoring ``g = m`` and ``n = 0`` so nothing moves on release; with
  ``release="reset"`` only :meth:`CooperativeDmp.reset` clears it.
- ``g_dot = m_dot_ave + xdot_f`` while ``Delta1 = 1`` (eq 17), else 0.
- ``tau n_dot = alpha_n (beta_n (g - m) - n) + Delta1 f(kappa) + Delta2 delta A_dot`` (eq 15),
  ``tau m_dot = n + Delta2 A`` (eq 16), ``A = -1 / (eta (m_L - m)^3)`` (eq 18).

Gait phase synchronisation (opt-out, :class:`PhaseSyncParams`, ``CoopDmpParams.phase_sync``):
the user's own gait clock is not the DMP's. While ``Delta1 = 1`` the gait clock ``s`` advances at
``1 + u`` (not 1), ``|u| <= max_rate``, where ``u`` is proportional to the covariance, over the last
gait period, of the measured push ``f_x`` with the cloned gait's velocity ripple
``v_r(s) = m_dot_demo(s) - m_dot_ave``. With the user's arms acting as a spring (force ~ the
integral of the speed difference), that covariance is proportional to ``sin(phi_user -
phi_clone)`` and is minus the gradient of the mean squared gait-band force with respect to a
shift of the clock: the clock runs faster while the user is ahead in their gait and slower while
behind. Only the rate of the clock changes, so the forcing term (and the command) stays
continuous.

Numerics: the ``A_dot`` term is removed by integrating ``p = n - (delta / tau) A`` (then
``tau p_dot = alpha_n (beta_n (g - m) - n) + Delta1 f`` exactly), and each sub-step is a backward
Euler step of the (p, m) system, which reduces to one quartic in the gap ``d = m_L - m`` solved by
Newton's method from above (monotone, so ``d`` stays > 0). ``d`` is kept >= ``d_min`` and the
velocity is saturated at ``v_max``; the command is never NaN or inf.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import nonnegative, positive
from .gait_model import GaitModel
from .sliding_fit import SlidingHarmonicFit

RELEASES = ("rest", "reset")


@dataclass(frozen=True)
class PhaseSyncParams:
    """Synchronisation of the cloned gait with the user's gait (module docstring).

    Parameters
    ----------
    enabled : bool
        ``False``: the gait clock runs at rate 1 from contact (the paper's Algorithm 2 as
        printed).
    gain : float
        Clock-rate offset per unit of the normalised force-ripple correlation ``rho``
        (``u = gain * rho``, before the limit).
    max_rate : float
        Largest relative change of the clock rate, ``|u| <= max_rate`` (0 < max_rate < 1).
    force_floor : float
        Floor (N) of the push's gait-component amplitude in the normalisation of ``rho``
        (``rho = (A, B) . r / (|r| max(|(A, B)|, force_floor))``, ``r`` the learned ripple's
        fundamental): below it the correction is proportional to the component, so a
        synchronised walker is left alone; at
        acquisition a gait component below it leaves the clock where it is (phase unobservable).
    window : float
        Length of the correlation window, in gait periods ``T_demo`` (the correction starts once
        the window is full).
    acquire : bool
        Start each walk with the forcing term off; when the first window is full, move the
        clock once by the phase error read off the push's gait component
        (``atan2(in-phase, -quadrature)``, exact for a spring-like arm), then fade the forcing
        term in over ``fade`` periods. The clock moves while the forcing term is off, so the
        command does not jump.
    fade : float
        Fade-in of the forcing term after the acquisition, in gait periods (> 0).
    """

    enabled: bool = True
    gain: float = 0.3
    max_rate: float = 0.3
    force_floor: float = 3.0
    window: float = 1.0
    acquire: bool = True
    fade: float = 3.0

    def __post_init__(self):
        for name in ("enabled", "acquire"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(name, getattr(self, name), "True or False")
        for name in ("gain", "force_floor", "window", "fade"):
            positive(name, getattr(self, name))
        if not (0.0 < self.max_rate < 1.0):
            raise ParameterError("max_rate", self.max_rate, "in (0, 1)")

    @classmethod
    def off(cls) -> PhaseSyncParams:
        """No synchronisation (the paper-literal gait clock)."""
        return cls(enabled=False)


@dataclass(frozen=True)
class CoopDmpParams:
    """Parameters of the cooperative DMP controller (Table 1 and Sec. 7.2 defaults).

    Parameters
    ----------
    eta : float
        Barrier scale ``eta`` of eq 18 (s/m^4 when ``tau = 1``, so that ``A`` is in m/s).
    delta : float
        Gain ``delta`` of ``A_dot`` in eq 15.
    delta_g : float
        Margin ``delta_g`` (m) of the limit ``m_L = g + delta_g``.
    f_z_contact : float
        Downward load (N) that counts as contact (``f_z <= -f_z_contact``).
    f_x_in : float
        Push (N) that counts as contact (``f_x >= f_x_in``).
    f_z_lim, f_x_lim : float
        Emergency thresholds (N): ``f_z < -f_z_lim`` or ``f_x > f_x_lim``.
    v_max : float
        Saturation of the commanded velocity (m/s).
    lead_attractor : bool
        When contact starts (Delta1 rises) and the gait was learned with the moving attractor,
        place g at ``m + m_dot_ave tau / beta_n``, the lead it has in steady walking and in the
        learned gait (``g_demo``); otherwise the walker starts a full lag behind the user.
    release : {"rest", "reset"}
        How a latched emergency clears (module docstring).
    v_rest : float
        Speed (m/s) below which the walker counts as at rest for ``release="rest"``.
    max_substep : float
        Longest integration sub-step (s).
    d_min : float
        Smallest gap ``m_L - m`` kept (m), the guard that keeps ``A`` finite.
    phase_sync : PhaseSyncParams
        Synchronisation of the gait clock with the user's gait (default on;
        ``PhaseSyncParams.off()`` for the paper-literal clock).
    """

    eta: float = 1e4
    delta: float = 3.0
    delta_g: float = 0.01
    f_z_contact: float = 2.0
    f_x_in: float = 5.0
    f_z_lim: float = 40.0
    f_x_lim: float = 40.0
    v_max: float = 1.0
    lead_attractor: bool = True
    release: str = "rest"
    v_rest: float = 0.005
    max_substep: float = 0.01
    d_min: float = 1e-9
    phase_sync: PhaseSyncParams = field(default_factory=PhaseSyncParams)

    def __post_init__(self):
        if not isinstance(self.phase_sync, PhaseSyncParams):
            raise ParameterError("phase_sync", self.phase_sync, "a PhaseSyncParams")
        for name in ("eta", "delta_g", "f_z_lim", "f_x_lim", "v_max", "max_substep", "d_min"):
            positive(name, getattr(self, name))
        for name in ("delta", "f_z_contact", "f_x_in", "v_rest"):
            nonnegative(name, getattr(self, name))
        if self.f_z_contact >= self.f_z_lim:
            raise ParameterError("f_z_contact", self.f_z_contact, f"< f_z_lim={self.f_z_lim}")
        if self.d_min >= self.delta_g:
            raise ParameterError("d_min", self.d_min, f"< delta_g={self.delta_g}")
        if self.release not in RELEASES:
            raise ParameterError("release", self.release, f"one of {list(RELEASES)}")


class CoopDmpOutput(NamedTuple):
    """One tick of the controller.

    Attributes
    ----------
    m : float
        Walker position along x (m), world frame.
    m_dot : float
        Commanded walker velocity along x (m/s), ``|m_dot| <= v_max``.
    g : float
        Moving attractor (m).
    kappa : float
        Phase used for the forcing term this tick.
    delta1, delta2 : int
        Switches of Algorithm 2 (0 or 1); ``delta2 = 1`` while an emergency is latched.
    barrier : float
        ``A`` (m/s when ``tau = 1``), 0 outside an emergency.
    m_limit : float
        ``m_L`` (m), NaN outside an emergency.
    reason : str
        ``""``, ``"force"`` (emergency by force thresholds) or ``"invalid input"``.
    gait_s : float
        Gait clock ``s`` (s since the cloned gait started) used this tick.
    sync_rate : float
        Clock-rate offset ``u`` of the phase synchronisation this tick (0 when off).
    """

    m: float
    m_dot: float
    g: float
    kappa: float
    delta1: int
    delta2: int
    barrier: float
    m_limit: float
    reason: str
    gait_s: float = math.nan
    sync_rate: float = 0.0


class CooperativeDmp:
    """Algorithm 2 as a controller: ``reset(m0)``, then ``step(dt, xdot_f, f_x, f_z)`` per tick.

    Parameters
    ----------
    model : GaitModel
        The learned gait (weights, basis, ``T_demo``, ``m_dot_ave``) and its DMP parameters.
    params : CoopDmpParams
    """

    def __init__(self, model: GaitModel, params: CoopDmpParams | None = None):
        self.model = model
        self.params = params or CoopDmpParams()
        dp = model.params
        self._tau = dp.tau
        self._a = dp.alpha_n
        self._ab = dp.alpha_n * dp.beta_n
        self._period = model.t_demo
        self._v_ave = model.m_dot_ave
        # lead of the attractor over the walker at a gait start (moving attractor only)
        self._lead = (
            model.m_dot_ave * dp.tau / dp.beta_n
            if model.attractor == "moving" and self.params.lead_attractor
            else 0.0
        )
        self._time_basis = dp.basis_space == "time"
        self._sigmoid = dp.phase == "sigmoid"
        self._alpha_k = dp.alpha_kappa
        self._slope = dp.alpha_kappa / dp.delta_t
        self._dur = model.duration
        self._knorm = 1.0 + math.exp(-self._slope * self._dur)
        self._basis = tuple(
            zip(
                model.centres.tolist(),
                (0.5 / model.widths**2).tolist(),
                model.weights.tolist(),
                strict=True,
            )
        )
        # fundamental of the learned gait's velocity ripple, v_r(s) = c1 cos(w s) + s1 sin(w s)
        self._omega = 2.0 * math.pi / self._period
        md = np.asarray(model.m_demo, dtype=float)
        if md.size >= 3:
            tg = np.linspace(0.0, self._period, md.size)
            vd = np.gradient(md, tg)
            wt = np.full(md.size, tg[1] - tg[0])
            wt[[0, -1]] *= 0.5
            norm = 2.0 / float(wt.sum())
            self._rip_c = norm * float(np.sum(wt * vd * np.cos(self._omega * tg)))
            self._rip_s = norm * float(np.sum(wt * vd * np.sin(self._omega * tg)))
        else:
            self._rip_c = self._rip_s = 0.0
        self.reset(0.0)

    def reset(self, m0: float = 0.0) -> None:
        """Start at rest at ``m0`` (m): ``g = m0``, switches off, emergency cleared."""
        m0 = float(m0)
        if not math.isfinite(m0):
            raise ParameterError("m0", m0, "a finite number")
        self.m = m0
        self.n = 0.0
        self.g = m0
        self.s = 0.0
        self.m_dot = 0.0
        self.delta1 = 0
        self.latched = False
        self.m_limit = math.nan
        self.reason = ""
        self._sync_clear()

    def _sync_clear(self) -> None:
        ps = self.params.phase_sync
        self._fit = SlidingHarmonicFit(ps.window * self._period)
        self._acquired = False
        self.sync_rate = 0.0
        self.fade = 0.0 if (ps.enabled and ps.acquire) else 1.0

    def _sync_update(self, dt: float, f_x: float) -> float:
        """Add one sample of the push ``f_x`` at the current gait clock and return ``u``.

        Over the last ``window`` gait periods ``f_x`` is fitted (least squares) by a quadratic
        in time (the slow part: the walk's mean push and the slow user-walker oscillation) plus
        ``A cos(w s) + B sin(w s)`` on the DMP's clock ``s`` (``sliding_fit``, O(1) per tick);
        ``rho`` is the component of ``(A, B)`` along the learned gait's velocity ripple divided
        by ``max(|(A, B)|, force_floor)``, and ``u = clip(gain rho, +-max_rate)``.
        """
        ps = self.params.phase_sync
        fit = self._fit
        fit.add(dt, f_x, self._omega * self.s)
        if not fit.full:
            return 0.0
        if ps.acquire and self._acquired:
            self.fade = min(1.0, self.fade + dt / (ps.fade * self._period))
        amp = fit.harmonic()
        if amp is None:
            return 0.0
        amp_c, amp_s = amp
        rn = math.hypot(self._rip_c, self._rip_s)
        if not (rn > 0.0 and math.isfinite(amp_c) and math.isfinite(amp_s)):
            return 0.0
        inphase = (amp_c * self._rip_c + amp_s * self._rip_s) / rn
        if ps.acquire and not self._acquired:
            # forcing still off: move the clock once by the phase error and start the fade-in;
            # a gait component weaker than force_floor leaves the phase unobservable: no move
            quad = (amp_s * self._rip_c - amp_c * self._rip_s) / rn
            err = math.atan2(inphase, -quad)
            if math.isfinite(err) and math.hypot(amp_c, amp_s) >= ps.force_floor:
                self.s = (self.s + err / self._omega) % self._period
            self._acquired = True
            return 0.0
        rho = inphase / max(math.hypot(amp_c, amp_s), ps.force_floor)
        u = ps.gain * rho
        lim = ps.max_rate
        u = lim if u > lim else (-lim if u < -lim else u)
        return u if math.isfinite(u) else 0.0

    def forcing(self, s: float) -> tuple[float, float]:
        """``(f, kappa)`` of eq 13 at time ``s`` (s) since the gait started."""
        r = s / self._tau
        if self._sigmoid:
            u = self._slope * (r - self._dur)
            kappa = self._knorm / (1.0 + math.exp(u if u < 700.0 else 700.0))
        else:
            kappa = math.exp(-self._alpha_k * r)
        x = r if self._time_basis else kappa
        num = 0.0
        den = 0.0
        exp = math.exp
        for c, h, w in self._basis:
            z = x - c
            psi = exp(-h * z * z)
            num += w * psi
            den += psi
        if den <= 1e-300:  # far outside every Gaussian: hold the nearest weight
            w = min(self._basis, key=lambda b: abs(x - b[0]))[2]
            return w * kappa, kappa
        return kappa * num / den, kappa

    def step(self, dt: float, xdot_f: float, f_x: float, f_z: float) -> CoopDmpOutput:
        """Advance one control tick.

        Parameters
        ----------
        dt : float
            Tick length (s), > 0.
        xdot_f : float
            Velocity from the variable admittance controller (m/s), eq 4.
        f_x, f_z : float
            Forces the user applies to the walker (N), z up (leaning gives ``f_z < 0``).
        """
        if not (dt > 0.0 and dt < math.inf):
            raise ParameterError("dt", dt, "a finite number > 0")
        p = self.params
        finite = math.isfinite(xdot_f) and math.isfinite(f_x) and math.isfinite(f_z)
        if finite:
            normal = f_z >= -p.f_z_lim and f_x <= p.f_x_lim
            contact = f_z <= -p.f_z_contact or f_x >= p.f_x_in
        else:
            normal = contact = False
            xdot_f = 0.0
        if not normal and not self.latched:
            self.latched = True
            # max(g, m): if the walker is ahead of g the limit still lies in front of it
            self.m_limit = (self.g if self.g > self.m else self.m) + p.delta_g
            self.reason = "force" if finite else "invalid input"
        elif self.latched and normal and p.release == "rest" and abs(self.m_dot) <= p.v_rest:
            self.latched = False
            self.m_limit = math.nan
            self.reason = ""
            self.g = self.m
            self.n = 0.0
        delta1 = 1 if (contact and normal and not self.latched) else 0
        s_used = self.s
        if delta1:
            if not self.delta1:
                self.s = s_used = 0.0
                self._sync_clear()
                if self._lead > 0.0 and self.g < self.m + self._lead:
                    # the gait was learned against g_demo = m_dot_ave (s + tau / beta_n): start
                    # each gait with the attractor that lead, as in steady walking
                    self.g = self.m + self._lead
            f, kappa = self.forcing(self.s)
            f *= self.fade
            g_dot = self._v_ave + xdot_f
            v = p.v_max
            g_dot = v if g_dot > v else (-v if g_dot < -v else g_dot)
        else:
            f = 0.0
            kappa = self.forcing(self.s)[1]
            g_dot = 0.0
        self.delta1 = delta1
        m0 = self.m
        k = max(1, math.ceil(dt / p.max_substep - 1e-9))
        h = dt / k
        for _ in range(k):
            self.g += g_dot * h
            if self.latched:
                self._substep_barrier(h)
            else:
                self._substep_free(h, f)
        m_dot = (self.m - m0) / dt
        if not (math.isfinite(self.m) and math.isfinite(self.n) and math.isfinite(self.g)):
            # unreachable by construction; a last guard so a command is never NaN
            self.m, self.n, self.g, m_dot = m0, 0.0, m0, 0.0
            self.latched, self.reason = True, "numerical guard"
            self.m_limit = m0 + p.delta_g
        self.m_dot = m_dot
        u = 0.0
        if delta1 and self.params.phase_sync.enabled:
            u = self._sync_update(dt, f_x)
        elif not delta1 and self._fit.covered > 0.0:
            self._sync_clear()
        self.sync_rate = u
        if delta1:
            self.s += dt * (1.0 + u)
            if self.s >= self._period:
                self.s %= self._period
        barrier = 0.0
        if self.latched:
            d = self.m_limit - self.m
            barrier = -1.0 / (p.eta * d * d * d)
        return CoopDmpOutput(
            self.m,
            m_dot,
            self.g,
            kappa,
            delta1,
            1 if self.latched else 0,
            barrier,
            self.m_limit,
            self.reason,
            s_used,
            u,
        )

    def _substep_free(self, h: float, f: float) -> None:
        """Backward Euler of eqs 15-16 without the barrier (linear, closed form)."""
        c1 = h / self._tau
        den = 1.0 + c1 * self._a
        ab = self._ab
        m = self.m
        m_new = (m + c1 * (self.n + c1 * (ab * self.g + f)) / den) / (1.0 + c1 * c1 * ab / den)
        v = (m_new - m) / h
        vmax = self.params.v_max
        if v > vmax or v < -vmax:
            m_new = m + h * (vmax if v > 0 else -vmax)
        self.n = (self.n + c1 * (ab * (self.g - m_new) + f)) / den
        self.m = m_new

    def _substep_barrier(self, h: float) -> None:
        """Backward Euler of the (p, m) system with the barrier; never crosses ``m_L``."""
        pr = self.params
        tau = self._tau
        c1 = h / tau
        a_n = self._a
        ab = self._ab
        den = 1.0 + c1 * a_n
        dtau = pr.delta / tau
        m_l = self.m_limit
        m = self.m
        d0 = m_l - m
        pvar = self.n + dtau / (pr.eta * d0 * d0 * d0)  # p = n - (delta/tau) A(m)
        a = 1.0 + c1 * c1 * ab / den
        b = m + c1 * (pvar + c1 * ab * self.g) / den
        kk = c1 * ((1.0 + dtau) - c1 * a_n * dtau / den)
        e = kk / pr.eta
        cc = a * m_l - b
        # root of a d^4 - cc d^3 - e = 0 with d > max(cc/a, 0); Newton from above is monotone
        d = max(cc / a, 0.0) + (e / a) ** 0.25
        for _ in range(60):
            d2 = d * d
            chi = a * d2 * d2 - cc * d2 * d - e
            dchi = 4.0 * a * d2 * d - 3.0 * cc * d2
            if dchi <= 0.0:
                break
            step = chi / dchi
            d -= step
            if step <= 1e-15 * d:
                break
        m_new = m_l - d
        v = (m_new - m) / h
        vmax = pr.v_max
        if v > vmax or v < -vmax:
            m_new = m + h * (vmax if v > 0 else -vmax)
        if m_new > m_l - pr.d_min:
            m_new = m_l - pr.d_min
        d = m_l - m_new
        a_new = -1.0 / (pr.eta * d * d * d)
        p_new = (pvar + c1 * (ab * (self.g - m_new) - a_n * dtau * a_new)) / den
        self.n = p_new + dtau * a_new
        self.m = m_new
