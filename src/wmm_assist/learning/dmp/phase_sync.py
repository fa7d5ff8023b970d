"""Gait phase synchronisation of the cooperative DMP's cloned gait (not in the paper).

The user's own gait clock is not the DMP's. While the cooperative DMP clones the gait
(``Delta1 = 1``) its gait clock ``s`` advances at ``1 + u`` (not 1), ``|u| <= max_rate``, where
``u`` is proportional to the covariance, over the last gait period, of the measured push ``f_x``
(N) with the cloned gait's velocity ripple ``v_r(s) = m_dot_demo(s) - m_dot_ave`` (m/s). With the
user's arms acting as a spring (force ~ the integral of the speed difference), that covariance is
proportional to ``sin(phi_user - phi_clone)`` and is minus the gradient of the mean squared
gait-band force with respect to a shift of the clock: the clock runs faster while the user is
ahead in their gait and slower while behind. Only the rate of the clock changes, so the forcing
term (and the command) stays continuous.

:class:`PhaseSyncParams` are the settings; :class:`PhaseSync` is the state (the sliding fit of
:mod:`.sliding_fit`, the acquisition and the forcing term's fade-in) that the cooperative DMP
updates once per tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import positive
from .sliding_fit import SlidingHarmonicFit

__all__ = ["PhaseSync", "PhaseSyncParams"]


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
    reference_lead : float
        Phase lead (deg, in [0, 90]) of the reference the push is correlated with, relative to
        the ripple: 0 for a spring-like coupling (push ~ the integral of the speed difference,
        the default), 90 for a damper-like one (push ~ the speed difference: the walker's
        assist admittance of issue 15's follow path), between for a mix. The minimum of the
        mean squared gait-band push is where the push is uncorrelated with this reference.
    """

    enabled: bool = True
    gain: float = 0.3
    max_rate: float = 0.3
    force_floor: float = 3.0
    window: float = 1.0
    acquire: bool = True
    fade: float = 3.0
    reference_lead: float = 0.0

    def __post_init__(self):
        for name in ("enabled", "acquire"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(name, getattr(self, name), "True or False")
        for name in ("gain", "force_floor", "window", "fade"):
            positive(name, getattr(self, name))
        if not (0.0 < self.max_rate < 1.0):
            raise ParameterError("max_rate", self.max_rate, "in (0, 1)")
        if not (0.0 <= self.reference_lead <= 90.0):
            raise ParameterError("reference_lead", self.reference_lead, "in [0, 90] deg")

    @classmethod
    def off(cls) -> PhaseSyncParams:
        """No synchronisation (the paper-literal gait clock)."""
        return cls(enabled=False)


class PhaseSync:
    """State of the phase synchronisation for one learned gait.

    Parameters
    ----------
    params : PhaseSyncParams
    period : float
        The learned gait period ``T_demo`` (s), > 0; the clock runs in ``[0, period)``.
    m_demo : array, shape (P,)
        The learned gait's position (m) on ``linspace(0, period, P)``; its velocity's
        fundamental is the ripple the push is correlated with.

    Attributes
    ----------
    omega : float
        Gait angular frequency ``2 pi / period`` (rad/s).
    ripple : tuple of float
        ``(c, s)`` of the ripple's fundamental, ``v_r(t) ~ c cos(omega t) + s sin(omega t)``
        (m/s).
    rate : float
        Clock-rate offset ``u`` of the last update (0 after :meth:`clear`).
    fade : float
        Factor in [0, 1] on the forcing term (0 until acquired when ``acquire`` is on).
    """

    def __init__(self, params: PhaseSyncParams, period: float, m_demo):
        if not isinstance(params, PhaseSyncParams):
            raise ParameterError("params", params, "a PhaseSyncParams")
        self.params = params
        self.period = positive("period", period)
        self.omega = 2.0 * math.pi / self.period
        md = np.asarray(m_demo, dtype=float)
        if md.size >= 3:
            tg = np.linspace(0.0, self.period, md.size)
            vd = np.gradient(md, tg)
            wt = np.full(md.size, tg[1] - tg[0])
            wt[[0, -1]] *= 0.5
            norm = 2.0 / float(wt.sum())
            rip_c = norm * float(np.sum(wt * vd * np.cos(self.omega * tg)))
            rip_s = norm * float(np.sum(wt * vd * np.sin(self.omega * tg)))
        else:
            rip_c = rip_s = 0.0
        self.ripple = (rip_c, rip_s)
        # the detector's reference: the ripple advanced by reference_lead
        th = math.radians(params.reference_lead)
        ct, st = math.cos(th), math.sin(th)
        self._ref = (rip_c * ct + rip_s * st, rip_s * ct - rip_c * st)
        self._rn = math.hypot(rip_c, rip_s)
        self._fit = SlidingHarmonicFit(params.window * self.period)
        self.clear()

    @property
    def covered(self) -> float:
        """Seconds of samples in the correlation window."""
        return self._fit.covered

    def clear(self) -> None:
        """Start over (a new walk): empty window, not acquired, ``rate = 0``, fade reset."""
        ps = self.params
        self._fit.clear()
        self._acquired = False
        self.rate = 0.0
        self.fade = 0.0 if (ps.enabled and ps.acquire) else 1.0

    def update(self, dt: float, f_x: float, s: float) -> tuple[float, float]:
        """Add the push ``f_x`` (N) sampled ``dt`` s after the last one at gait clock ``s`` (s).

        Returns ``(u, s)``: the clock-rate offset and the clock, moved once at the acquisition.
        Over the last ``window`` gait periods ``f_x`` is fitted (least squares) by a quadratic
        in time (the slow part: the walk's mean push and the slow user-walker oscillation) plus
        ``A cos(w s) + B sin(w s)`` on the DMP's clock ``s`` (O(1) per tick); ``rho`` is the
        component of ``(A, B)`` along the learned gait's velocity ripple divided by
        ``max(|(A, B)|, force_floor)``, and ``u = clip(gain rho, +-max_rate)``.
        """
        u, s = self._update(dt, f_x, s)
        self.rate = u
        return u, s

    def _update(self, dt: float, f_x: float, s: float) -> tuple[float, float]:
        ps = self.params
        fit = self._fit
        fit.add(dt, f_x, self.omega * s)
        if not fit.full:
            return 0.0, s
        if ps.acquire and self._acquired:
            self.fade = min(1.0, self.fade + dt / (ps.fade * self.period))
        amp = fit.harmonic()
        if amp is None:
            return 0.0, s
        amp_c, amp_s = amp
        rip_c, rip_s = self._ref
        rn = self._rn
        if not (rn > 0.0 and math.isfinite(amp_c) and math.isfinite(amp_s)):
            return 0.0, s
        inphase = (amp_c * rip_c + amp_s * rip_s) / rn
        if ps.acquire and not self._acquired:
            # forcing still off: move the clock once by the phase error and start the fade-in;
            # a gait component weaker than force_floor leaves the phase unobservable: no move
            quad = (amp_s * rip_c - amp_c * rip_s) / rn
            err = math.atan2(inphase, -quad)
            if math.isfinite(err) and math.hypot(amp_c, amp_s) >= ps.force_floor:
                s = (s + err / self.omega) % self.period
            self._acquired = True
            return 0.0, s
        rho = inphase / max(math.hypot(amp_c, amp_s), ps.force_floor)
        u = ps.gain * rho
        lim = ps.max_rate
        u = lim if u > lim else (-lim if u < -lim else u)
        return (u if math.isfinite(u) else 0.0), s
