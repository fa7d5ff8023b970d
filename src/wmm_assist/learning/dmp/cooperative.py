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
- a caller with a safety layer passes its decisions (``step(..., contact=, emergency=)``, the
  walker passes :mod:`wmm_assist.safety`'s hands-on detection and latched emergency); they
  replace the two force rules above, which a hung bag or a tare error can satisfy.
- ``g_dot = m_dot_ave + xdot_f`` while ``Delta1 = 1`` (eq 17), else 0.
- ``tau n_dot = alpha_n (beta_n (g - m) - n) + Delta1 f(kappa) + Delta2 delta A_dot`` (eq 15),
  ``tau m_dot = n + Delta2 A`` (eq 16), ``A = -1 / (eta (m_L - m)^3)`` (eq 18).

The forcing term is the DMP's (:class:`~.dmp.ForcingTerm`, eq 13, on the canonical system of
eq 19 or 12, :mod:`.canonical`), the gait clock can be synchronised with the user's gait
(:mod:`.phase_sync`, ``CoopDmpParams.phase_sync``), and outside an emergency each sub-step is the
DMP's own transformation-system step (:class:`~.transformation.TransformationSystem`, eqs 10-11).

Numerics: the ``A_dot`` term is removed by integrating ``p = n - (delta / tau) A`` (then
``tau p_dot = alpha_n (beta_n (g - m) - n) + Delta1 f`` exactly), and each sub-step is a backward
Euler step of the (p, m) system: with ``A = 0`` the transformation system's step; with the
barrier the position solve becomes one quartic in the gap ``d = m_L - m``, solved by Newton's
method from above (monotone, so ``d`` stays > 0), and the velocity update is the transformation
system's with the ``A`` terms added. ``d`` is kept >= ``d_min`` and the
velocity is saturated at ``v_max``; the command is never NaN or inf.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

from ...core.errors import ParameterError
from ...core.validation import nonnegative, positive
from .gait_model import GaitModel
from .phase_sync import PhaseSync, PhaseSyncParams
from .transformation import TransformationSystem

__all__ = ["RELEASES", "CoopDmpOutput", "CoopDmpParams", "CooperativeDmp", "PhaseSyncParams"]

RELEASES = ("rest", "reset")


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

    Attributes
    ----------
    m, n, g : float
        Position (m), scaled velocity (m) and moving attractor (m) of eqs 15-17.
    s : float
        Gait clock (s since the current gait started).
    sync : PhaseSync
        State of the gait phase synchronisation.
    """

    def __init__(self, model: GaitModel, params: CoopDmpParams | None = None):
        self.model = model
        self.params = params or CoopDmpParams()
        dp = model.params
        self._system = TransformationSystem(dp.tau, dp.alpha_n, dp.beta_n)
        self._forcing = model.forcing_term
        self._period = model.t_demo
        self._v_ave = model.m_dot_ave
        # lead of the attractor over the walker at a gait start (moving attractor only)
        self._lead = (
            model.m_dot_ave * dp.tau / dp.beta_n
            if model.attractor == "moving" and self.params.lead_attractor
            else 0.0
        )
        self.sync = PhaseSync(self.params.phase_sync, model.t_demo, model.m_demo)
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
        self.sync.clear()

    @property
    def fade(self) -> float:
        """Factor in [0, 1] on the forcing term (the phase synchronisation's fade-in)."""
        return self.sync.fade

    @property
    def sync_rate(self) -> float:
        """Clock-rate offset ``u`` of the last tick (0 when the synchronisation is off)."""
        return self.sync.rate

    def forcing(self, s: float) -> tuple[float, float]:
        """``(f, kappa)`` of eq 13 at time ``s`` (s) since the gait started."""
        return self._forcing.at(s)

    def step(
        self,
        dt: float,
        xdot_f: float,
        f_x: float,
        f_z: float,
        *,
        contact: bool | None = None,
        emergency: bool | None = None,
    ) -> CoopDmpOutput:
        """Advance one control tick.

        Parameters
        ----------
        dt : float
            Tick length (s), > 0.
        xdot_f : float
            Velocity from the variable admittance controller (m/s), eq 4.
        f_x, f_z : float
            Forces the user applies to the walker (N), z up (leaning gives ``f_z < 0``).
        contact, emergency : bool, optional
            Decisions taken elsewhere (the safety layer's hands-on detection and latched
            emergency, :mod:`wmm_assist.safety`): when given they replace this controller's own
            force rules for contact (``f_z <= -f_z_contact or f_x >= f_x_in``) and for the
            emergency (``f_z < -f_z_lim or f_x > f_x_lim``). Non-finite inputs are an emergency
            either way.
        """
        if not (dt > 0.0 and dt < math.inf):
            raise ParameterError("dt", dt, "a finite number > 0")
        p = self.params
        finite = math.isfinite(xdot_f) and math.isfinite(f_x) and math.isfinite(f_z)
        if finite:
            if emergency is None:
                normal = f_z >= -p.f_z_lim and f_x <= p.f_x_lim
            else:
                normal = not emergency
            if contact is None:
                contact = f_z <= -p.f_z_contact or f_x >= p.f_x_in
            else:
                contact = bool(contact)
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
        sync = self.sync
        if delta1:
            if not self.delta1:
                self.s = s_used = 0.0
                sync.clear()
                if self._lead > 0.0 and self.g < self.m + self._lead:
                    # the gait was learned against g_demo = m_dot_ave (s + tau / beta_n): start
                    # each gait with the attractor that lead, as in steady walking
                    self.g = self.m + self._lead
            f, kappa = self._forcing.at(self.s)
            f *= sync.fade
            g_dot = self._v_ave + xdot_f
            v = p.v_max
            g_dot = v if g_dot > v else (-v if g_dot < -v else g_dot)
        else:
            f = 0.0
            kappa = self._forcing.kappa_at(self.s)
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
        if delta1 and sync.params.enabled:
            u, self.s = sync.update(dt, f_x, self.s)
        elif not delta1 and sync.covered > 0.0:
            sync.clear()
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
        """Backward Euler of eqs 15-16 without the barrier: the transformation system's step,
        limited to ``v_max``."""
        self.m, self.n = self._system.step(h, self.m, self.n, self.g, f, self.params.v_max)

    def _substep_barrier(self, h: float) -> None:
        """Backward Euler of the (p, m) system with the barrier; never crosses ``m_L``."""
        pr = self.params
        system = self._system
        tau = system.tau
        a_n = system.alpha_n
        ab = system.ab
        c1, den = system.coefficients(h)
        dtau = pr.delta / tau
        m_l = self.m_limit
        m = self.m
        d0 = m_l - m
        pvar = self.n + dtau / (pr.eta * d0 * d0 * d0)  # p = n - (delta/tau) A(m)
        # the position solve with A: tau m_dot = p + (1 + delta / tau) A at the new state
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
        # the velocity update with the A_dot term of eq 15 in p form: -alpha_n (delta / tau) A
        p_new = system.velocity(c1, den, pvar, self.g, m_new, -(a_n * dtau * a_new))
        self.n = p_new + dtau * a_new
        self.m = m_new
