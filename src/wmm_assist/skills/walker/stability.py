"""The coupled human-walker loop along the walking direction, linearised (issue 15).

Pure functions of parameters (no simulation): the loop's frequency response, its margins, and
a time-domain simulation of the same linear loop that checks them.

Loop (force ``f`` > 0 when the user pushes, walker velocity ``v``, body velocity ``u``)::

    user:    f = Z_a (u - v),          Z_a = k / s + c                      arm spring-damper
             (m s + P(s)) u = -f - g v, P = m / tau_p (1 + 1 / (T_i s))     body + propulsion
             =>  f = -Z_h(s) v,   Z_h = Z_a (Z_b + g) / (Z_a + Z_b),  Z_b = m s + P
    walker:  v = B(s) D(s) C(z) f,     B = 1 / (tau_b s + 1)                 base velocity servo
             D = e^{-s d_s} ZOH_c(s) ZOH_p(s)                  sensor delay, control and people holds
             C = Y_a + (1 + r) k_i / s   (``structure="follow"``), or the paper's eq 17 path
                 C = Y_vac (1 + H_dmp / (s tau))-ish (``structure="attractor"``), or Y_vac alone.

``L(jw) = C(jw) D(jw) B(jw) Z_h(jw)`` under negative feedback. ``g >= 0`` is the user's
reaction to the walker's speed (docs/people.md: ``lag_gain``/``lead_gain``), ``r`` the largest
relative gait ripple of the feed-forward (the ripple scales the speed estimate's path).
``Y_a = 1 / (Lambda_a s + Upsilon_a)`` is the assisted mode's admittance, ``k_i`` (m/s per N s)
the gain of the online speed estimate (:mod:`wmm_assist.learning.dmp.follower`).

The human side is passive (a spring-damper in series with a mass driven by a PI velocity
servo, both positive real); ``C = Y_a + k_i / s`` is positive real too (a damper-mass
admittance in parallel with a pure mass ``1 / k_i``), so the loop without delay is passive
(Colgate & Hogan 1988). The margins below add the delays and holds, and are what the tests
check over the population prior's grid (complementary stability: Buerger & Hogan 2007).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import nonnegative, positive

STRUCTURES = ("follow", "attractor", "vac")

__all__ = [
    "STRUCTURES",
    "HumanLoopParams",
    "LoopTiming",
    "WalkerLoopParams",
    "human_impedance",
    "loop_response",
    "loop_margins_at",
    "simulate_loop",
    "prior_grid",
]


@dataclass(frozen=True)
class HumanLoopParams:
    """The user's side of the loop (SI): arm ``k`` (N/m), ``c`` (N s/m), body mass (kg),
    propulsion time ``tau_p`` (s), integral time ``T_i`` (s, 0: none), reaction gain ``g``
    (N s/m)."""

    arm_stiffness: float = 300.0
    arm_damping: float = 30.0
    body_mass: float = 72.0
    propulsion_time: float = 0.5
    integral_time: float = 2.5
    reaction_gain: float = 0.0

    def __post_init__(self):
        for name in ("arm_stiffness", "arm_damping", "body_mass", "propulsion_time"):
            positive(name, getattr(self, name))
        nonnegative("integral_time", self.integral_time)
        nonnegative("reaction_gain", self.reaction_gain)

    @classmethod
    def from_person(cls, person) -> HumanLoopParams:
        """From anything with the walking person's parameter names (``WalkingPersonParams``,
        or the paper's ``WalkerUserParams``: missing body fields keep their defaults)."""
        d = cls()
        get = lambda n, v: float(getattr(person, n, v))  # noqa: E731
        return cls(
            arm_stiffness=get("arm_stiffness", d.arm_stiffness),
            arm_damping=get("arm_damping", d.arm_damping),
            body_mass=get("body_mass", d.body_mass),
            propulsion_time=get("propulsion_time", d.propulsion_time),
            integral_time=get("integral_time", d.integral_time),
            reaction_gain=max(get("lag_gain", 0.0), get("lead_gain", 0.0)),
        )


@dataclass(frozen=True)
class LoopTiming:
    """Delays of the sampled loop: control period ``control_dt`` (s, zero-order hold),
    ``sensor_delay`` (s: the force sample the controller uses is this old; default one control
    period plus the sensor's 2 ms latency), ``people_dt`` (s, the person's force is held over
    it; 0: continuous), ``base_time_constant`` (s, the base's velocity servo, mass / kv)."""

    control_dt: float = 0.01
    sensor_delay: float = 0.012
    people_dt: float = 0.01
    base_time_constant: float = 0.004

    def __post_init__(self):
        positive("control_dt", self.control_dt)
        for name in ("sensor_delay", "people_dt", "base_time_constant"):
            nonnegative(name, getattr(self, name))


@dataclass(frozen=True)
class WalkerLoopParams:
    """The walker's side: ``structure`` (:data:`STRUCTURES`), the admittance ``inertia``
    (Lambda, N s^2/m) and ``damping`` (Upsilon, N s/m: the incremental damping at the operating
    force for the VAC), ``adapt_gain`` k_i (m/s per N s, "follow"), ``ripple`` r (>= 0),
    and for ``"attractor"`` the DMP's ``alpha_n``, ``beta_n``, ``tau``."""

    structure: str = "follow"
    inertia: float = 4.0
    damping: float = 80.0
    adapt_gain: float = 0.01
    ripple: float = 0.5
    alpha_n: float = 4.0
    beta_n: float = 1.0
    tau: float = 1.0

    def __post_init__(self):
        if self.structure not in STRUCTURES:
            raise ParameterError("structure", self.structure, f"one of {list(STRUCTURES)}")
        nonnegative("inertia", self.inertia)
        for name in ("damping", "alpha_n", "beta_n", "tau"):
            positive(name, getattr(self, name))
        nonnegative("adapt_gain", self.adapt_gain)
        nonnegative("ripple", self.ripple)


def human_impedance(h: HumanLoopParams, s: np.ndarray) -> np.ndarray:
    """``Z_h(s)`` (N s/m) of the user at the handle (module docstring), complex, shape of s."""
    s = np.asarray(s, dtype=complex)
    za = h.arm_stiffness / s + h.arm_damping
    p = h.body_mass / h.propulsion_time
    pi = p / (h.integral_time * s) if h.integral_time > 0 else 0.0
    zb = h.body_mass * s + p + pi
    return za * (zb + h.reaction_gain) / (za + zb)


def _zoh(s: np.ndarray, T: float) -> np.ndarray:
    if T <= 0.0:
        return np.ones_like(s)
    return (1.0 - np.exp(-s * T)) / (s * T)


def controller_response(w: WalkerLoopParams, s: np.ndarray) -> np.ndarray:
    """``C(s)``: force (N) -> commanded velocity (m/s), complex."""
    s = np.asarray(s, dtype=complex)
    y = 1.0 / (w.inertia * s + w.damping)
    if w.structure == "vac":
        return y
    if w.structure == "follow":
        return y + (1.0 + w.ripple) * w.adapt_gain / s
    # eq 17: xdot_f -> g (integrator) -> DMP transformation system g -> m -> velocity s m
    w2 = w.alpha_n * w.beta_n / w.tau**2
    dmp = w2 / (s * s + (w.alpha_n / w.tau) * s + w2)
    return y * dmp


def loop_response(
    human: HumanLoopParams, walker: WalkerLoopParams, timing: LoopTiming, omega
) -> np.ndarray:
    """Open-loop ``L(j omega)`` (complex, shape of ``omega``, rad/s)."""
    s = 1j * np.asarray(omega, dtype=float)
    d = np.exp(-s * timing.sensor_delay) * _zoh(s, timing.control_dt) * _zoh(s, timing.people_dt)
    base = 1.0 / (timing.base_time_constant * s + 1.0)
    return controller_response(walker, s) * d * base * human_impedance(human, s)


_OMEGA = np.logspace(-3, math.log10(math.pi / 0.01), 20001)


def loop_margins_at(
    human: HumanLoopParams,
    walker: WalkerLoopParams,
    timing: LoopTiming | None = None,
    omega: np.ndarray | None = None,
) -> dict[str, float]:
    """Margins of the loop: ``crossover_radps`` (the highest |L| = 1 crossing),
    ``phase_margin_deg`` (the smallest over every gain crossing), ``gain_margin_db`` (the
    smallest ``-20 log |L|`` over every phase crossing of -180 deg (mod 360) with |L| < 1; inf if
    none), ``phase_crossover_radps`` and ``delay_margin_s`` (phase margin / crossover).

    Frequencies up to the control Nyquist rate ``pi / control_dt`` (the sampled loop's
    response repeats beyond it).
    """
    timing = timing or LoopTiming()
    if omega is None:
        omega = (
            _OMEGA
            if timing.control_dt == 0.01
            else np.logspace(-3, math.log10(math.pi / timing.control_dt), 20001)
        )
    L = loop_response(human, walker, timing, omega)
    mag = np.abs(L)
    ph = np.degrees(np.unwrap(np.angle(L)))
    out: dict[str, float] = {}
    # the angular distance of L from -1 at every gain crossing (a loop with several crossings,
    # e.g. through the arm-body resonance, is as robust as its closest one)
    cross = np.flatnonzero((mag[:-1] - 1.0) * (mag[1:] - 1.0) <= 0.0)
    if cross.size:
        pms = np.abs((ph[cross] % 360.0) - 180.0)
        k = int(np.argmin(pms))
        out["phase_margin_deg"] = float(pms[k])
        jc = int(cross[k])
        out["crossover_radps"] = float(omega[jc])
        out["delay_margin_s"] = float(math.radians(pms[k]) / omega[jc])
    else:
        out["phase_margin_deg"] = 180.0
        out["crossover_radps"] = math.nan
        out["delay_margin_s"] = math.inf
    # crossings of -180 deg (mod 360) where |L| < 1
    wrapped = (ph + 180.0 + 180.0) % 360.0 - 180.0  # 0 at -180 (mod 360)
    pc = np.flatnonzero(
        (np.sign(wrapped[:-1]) != np.sign(wrapped[1:])) & (np.abs(np.diff(wrapped)) < 180.0)
    )
    gms = [(float(-20.0 * np.log10(mag[j])), float(omega[j])) for j in pc if mag[j] < 1.0]
    if gms:
        gm, wpc = min(gms)
        out["gain_margin_db"] = gm
        out["phase_crossover_radps"] = wpc
    else:
        out["gain_margin_db"] = math.inf
        out["phase_crossover_radps"] = math.nan
    poles = closed_loop_poles(human, walker, timing)
    p = poles[np.argmax(poles.real)]
    out["pole_real"] = float(p.real)
    out["pole_imag"] = float(abs(p.imag))
    out["stable"] = bool(p.real < 0.0)
    return out


def _pade(T: float, order: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Pade approximant of ``exp(-s T)`` (num, den; highest power first)."""
    if T <= 0.0:
        return np.array([1.0]), np.array([1.0])
    n = order
    c = [
        math.factorial(2 * n - j)
        * math.factorial(n)
        / (math.factorial(2 * n) * math.factorial(j) * math.factorial(n - j))
        for j in range(n + 1)
    ]
    num = np.array([c[j] * (-T) ** j for j in range(n + 1)])[::-1]
    den = np.array([c[j] * T**j for j in range(n + 1)])[::-1]
    return num, den


def loop_polynomials(
    human: HumanLoopParams, walker: WalkerLoopParams, timing: LoopTiming
) -> tuple[np.ndarray, np.ndarray]:
    """``L(s) = num / den`` as polynomials (highest power first), the delays and holds as one
    Pade(3) delay of ``sensor_delay + (control_dt + people_dt) / 2``."""
    h, w = human, walker
    k, c, m = h.arm_stiffness, h.arm_damping, h.body_mass
    p = m / h.propulsion_time
    pi = p / h.integral_time if h.integral_time > 0 else 0.0
    zh_num = np.polymul([c, k], [m, p + h.reaction_gain, pi])
    zh_den = np.polymul([1.0, 0.0], [m, p + c, k + pi])
    ya = np.array([w.inertia, w.damping])
    if w.structure == "vac":
        c_num, c_den = np.array([1.0]), ya
    elif w.structure == "follow":
        ki = (1.0 + w.ripple) * w.adapt_gain
        c_num = np.polyadd([1.0, 0.0], ki * ya)
        c_den = np.polymul([1.0, 0.0], ya)
    else:
        w2 = w.alpha_n * w.beta_n / w.tau**2
        c_num = np.array([w2])
        c_den = np.polymul(ya, [1.0, w.alpha_n / w.tau, w2])
    d_num, d_den = _pade(timing.sensor_delay + 0.5 * (timing.control_dt + timing.people_dt))
    b_den = np.array([timing.base_time_constant, 1.0])
    num = np.polymul(np.polymul(c_num, zh_num), d_num)
    den = np.polymul(np.polymul(np.polymul(c_den, zh_den), d_den), b_den)
    return num, den


def closed_loop_poles(
    human: HumanLoopParams, walker: WalkerLoopParams, timing: LoopTiming | None = None
) -> np.ndarray:
    """Roots of ``den + num`` of :func:`loop_polynomials` (complex, 1/s)."""
    num, den = loop_polynomials(human, walker, timing or LoopTiming())
    den = np.trim_zeros(den, "f")
    num = np.trim_zeros(num, "f")
    while num.size > 1 and den.size > 1 and num[-1] == 0.0 and den[-1] == 0.0:
        num, den = num[:-1], den[:-1]  # a common factor s (a user without a body integral)
    return np.roots(np.polyadd(den, num))


def prior_grid(
    stiffness=(150.0, 250.0, 400.0, 600.0, 800.0),
    damping=(15.0, 25.0, 40.0, 60.0),
    mass=(45.0, 72.0, 120.0),
    propulsion_time=(0.35, 0.8),
    integral_time=(1.5, 4.0),
    reaction_gain=(0.0, 20.0),
) -> list[HumanLoopParams]:
    """The population prior's corners and interior as a grid of :class:`HumanLoopParams`
    (defaults: the ranges of ``data/people_prior.toml``, docs/people.md)."""
    return [
        HumanLoopParams(k, c, m, tp, ti, g)
        for k in stiffness
        for c in damping
        for m in mass
        for tp in propulsion_time
        for ti in integral_time
        for g in reaction_gain
    ]


def simulate_loop(
    human: HumanLoopParams,
    walker: WalkerLoopParams,
    timing: LoopTiming | None = None,
    *,
    duration: float = 20.0,
    h: float = 0.0005,
    gain: float = 1.0,
    kick: float = 0.05,
) -> dict[str, np.ndarray]:
    """Time-domain simulation of the same linear loop (structures ``"vac"`` and ``"follow"``):
    the body, arm and base integrated with step ``h`` (s), the person's force held over
    ``people_dt``, the controller sampled every ``control_dt`` on the force ``sensor_delay``
    old, its output held. ``gain`` scales the controller (for margin checks); ``kick`` (m/s) is
    the initial body velocity (no intent: the loop's free response).

    Returns ``t`` (s), ``f`` (N), ``v`` (m/s, walker), ``u`` (m/s, body), each (n,).
    """
    if walker.structure == "attractor":
        raise ParameterError("structure", walker.structure, "'vac' or 'follow'")
    timing = timing or LoopTiming()
    positive("h", h)
    n = int(round(duration / h))
    n_ctrl = max(1, int(round(timing.control_dt / h)))
    n_people = max(1, int(round(timing.people_dt / h))) if timing.people_dt > 0 else 1
    n_delay = int(round(timing.sensor_delay / h))
    k, c, m = human.arm_stiffness, human.arm_damping, human.body_mass
    p = m / human.propulsion_time
    ti = human.integral_time
    g = human.reaction_gain
    tb = timing.base_time_constant
    T = n_ctrl * h
    lam, ups = walker.inertia, walker.damping
    a = math.exp(-T * ups / lam) if lam > 0 else 0.0
    ki = walker.adapt_gain * (1.0 + walker.ripple) if walker.structure == "follow" else 0.0
    u, e, integ, v = float(kick), 0.0, 0.0, 0.0
    xf, vhat, cmd = 0.0, 0.0, 0.0
    f_held = 0.0
    hist = np.zeros(n + 1)
    t_out = np.arange(n) * h
    f_out, v_out, u_out = np.zeros(n), np.zeros(n), np.zeros(n)
    for i in range(n):
        if i % n_people == 0:
            f_held = k * e + c * (u - v)
        f = f_held
        hist[i] = f  # the sensor measures the force the person applies (held)
        if i % n_ctrl == 0:
            j = i - n_delay
            fs = hist[j] if j >= 0 else 0.0
            fs *= gain
            xf = a * xf + (1.0 - a) * fs / ups
            vhat += ki * fs * T
            cmd = xf + vhat
        f_out[i], v_out[i], u_out[i] = f, v, u
        # body: m u' = -p u - p/ti integ - f - g v (no intent), integ' = u (error = -u)
        du = (-p * u - (p / ti * integ if ti > 0 else 0.0) - f - g * v) / m
        e += h * (u - v)
        integ += h * u
        u += h * du
        v += (h / tb) * (cmd - v) if tb > 0 else cmd - v
    return {"t": t_out, "f": f_out, "v": v_out, "u": u_out}
