"""Discrete dynamic movement primitive (paper eqs 10-14, fitted by eqs 20-22).

Notation (paper Section 5, SI units):

- ``m`` position (m), ``n`` scaled velocity (m), ``tau n_dot = alpha_n (beta_n (g - m) - n) + f``
  (eq 10), ``tau m_dot = n`` (eq 11), ``g`` the attractor (m): the transformation system and its
  integrator are in :mod:`.transformation`.
- ``s`` the time since the primitive started (s); ``r = s / tau`` the phase time.
- ``kappa(r)`` the phase of a canonical system (:mod:`.canonical`): ``"exponential"`` is eq 12,
  ``"sigmoid"`` eq 19 (``kappa(0) = 1``, ``kappa(T) ~ 1/2``, ``T`` the demonstration's duration).
- ``f(kappa) = kappa sum_i w_i psi_i / sum_i psi_i`` (eq 13, :class:`ForcingTerm`) with Gaussian
  ``psi_i`` (eq 14). The Gaussians take as argument either the phase ``kappa``
  (``basis_space="phase"``, eq 14 as printed) or the phase time ``r`` (``basis_space="time"``,
  the default): with the sigmoidal phase ``kappa`` hardly moves over most of the gait, so
  Gaussians in ``kappa`` would pile up; Gaussians in ``r`` are the same basis mapped through the
  monotone ``kappa^-1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ...core.errors import LearningError, ParameterError
from ...core.validation import finite_array, in_range, positive, positive_int
from .canonical import PHASES, ExponentialPhase, SigmoidPhase, canonical_system
from .fit import _as_2d, fit_weights, forcing_targets, gradient
from .transformation import TransformationSystem

__all__ = [
    "BASIS_SPACES",
    "PHASES",
    "SOLVERS",
    "Dmp",
    "DmpParams",
    "ForcingTerm",
    "basis_argument",
    "canonical",
    "default_basis",
    "design_matrix",
    "fit_weights",
    "forcing_targets",
    "gradient",
    "phase",
]

BASIS_SPACES = ("time", "phase")
SOLVERS = ("lstsq", "lwr")


@dataclass(frozen=True)
class DmpParams:
    """Parameters of a discrete DMP (defaults: paper Table 1).

    Parameters
    ----------
    n_basis : int
        Number of Gaussian basis functions ``N``.
    tau : float
        Temporal scaling ``tau`` (s/s); the equations run in phase time ``r = s / tau``.
    alpha_n, beta_n : float
        Gains of the transformation system (eq 10), 1/s when ``tau = 1``.
    alpha_kappa : float
        Phase decay constant (eq 12 or 19).
    delta_t : float
        Sampling time of eq 19 (s); sets the sigmoid slope ``alpha_kappa / delta_t`` (1/s).
    phase : {"sigmoid", "exponential"}
        Canonical system: eq 19 (sigmoid, the paper's choice) or eq 12.
    basis_space : {"time", "phase"}
        Argument of the Gaussians (see the module docstring).
    overlap : float
        Value, in (0, 1), of a default Gaussian at its neighbour's centre; sets default widths.
    solver : {"lstsq", "lwr"}
        ``"lstsq"``: global least squares (eq 22); ``"lwr"``: per-basis locally weighted
        regression ``w_i = sum psi_i kappa f / sum psi_i kappa^2``.
    regularization : float
        Ridge term added to ``Phi^T Phi`` (0: none, the paper's eq 22).
    """

    n_basis: int = 12
    tau: float = 1.0
    alpha_n: float = 4.0
    beta_n: float = 1.0
    alpha_kappa: float = 0.05
    delta_t: float = 0.01
    phase: str = "sigmoid"
    basis_space: str = "time"
    overlap: float = 0.5
    solver: str = "lstsq"
    regularization: float = 0.0

    def __post_init__(self):
        positive_int("n_basis", self.n_basis, 2)
        for name in ("tau", "alpha_n", "beta_n", "alpha_kappa", "delta_t"):
            positive(name, getattr(self, name))
        in_range("overlap", self.overlap, 0.0, 1.0, low_open=True, high_open=True)
        in_range("regularization", self.regularization, 0.0, math.inf, high_open=True)
        for name, allowed in (
            ("phase", PHASES),
            ("basis_space", BASIS_SPACES),
            ("solver", SOLVERS),
        ):
            if getattr(self, name) not in allowed:
                raise ParameterError(name, getattr(self, name), f"one of {list(allowed)}")

    def to_dict(self) -> dict:
        """JSON-serialisable copy of the parameters."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    @classmethod
    def from_dict(cls, data: dict) -> DmpParams:
        """Inverse of :meth:`to_dict` (unknown keys are refused)."""
        unknown = set(data) - set(cls.__dataclass_fields__)
        if unknown:
            raise ParameterError("DmpParams keys", sorted(unknown), "known DmpParams fields")
        return cls(**data)


@lru_cache(maxsize=64)
def canonical(params: DmpParams, duration: float) -> ExponentialPhase | SigmoidPhase:
    """The canonical system of ``params`` (eq 19 or eq 12) for a demonstration of ``duration``
    ``T`` in phase time (s); the objects are immutable and cached."""
    return canonical_system(params.phase, params.alpha_kappa, params.delta_t, float(duration))


def phase(r, params: DmpParams, duration: float) -> np.ndarray:
    """Phase ``kappa`` at phase time ``r`` (s), shape like ``r``; ``kappa(0) = 1``.

    ``duration`` is the demonstration's duration ``T`` in phase time (s); the sigmoid is
    centred there (:class:`~.canonical.SigmoidPhase`).
    """
    return canonical(params, duration).kappa(r)


def basis_argument(r, params: DmpParams, duration: float) -> np.ndarray:
    """The Gaussians' argument: ``r`` (``basis_space="time"``) or ``kappa(r)``."""
    if params.basis_space == "time":
        return np.asarray(r, dtype=float)
    return phase(r, params, duration)


def default_basis(params: DmpParams, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Default centres and widths ``sigma_i`` in the basis space, each shape (N,).

    Centres sit at the basis argument of ``N`` phase times spread evenly over ``[0, T]``; each
    width makes a Gaussian fall to ``overlap`` at the next centre,
    ``sigma_i = |c_{i+1} - c_i| / sqrt(2 ln(1 / overlap))`` (the last reuses its neighbour's).
    """
    positive("duration", duration)
    n = params.n_basis
    k = math.sqrt(2.0 * math.log(1.0 / params.overlap))
    if params.basis_space == "time":
        gap = duration / (n - 1)
        return np.arange(n) * gap, np.full(n, gap / k)
    r = np.linspace(0.0, duration, n)
    centres = basis_argument(r, params, duration)
    gaps = np.abs(np.diff(centres))
    if not np.all(gaps > 0.0):
        raise LearningError(
            "basis centres coincide in phase (the phase hardly changes over the demonstration);"
            " use basis_space='time'"
        )
    widths = np.append(gaps, gaps[-1]) / k
    return centres, widths


def design_matrix(
    r, params: DmpParams, duration: float, centres: np.ndarray, widths: np.ndarray
) -> np.ndarray:
    """``Phi`` of eq 21: row ``k`` is ``kappa_k psi_i(kappa_k) / sum_j psi_j``, shape (P, N)."""
    r = np.asarray(r, dtype=float)
    kappa = phase(r, params, duration)
    x = r if params.basis_space == "time" else kappa
    h = 0.5 / (widths * widths)
    # -h (x - c)^2 = -h x^2 + 2 h c x - h c^2, all N columns in one (P, 3) @ (3, N) product
    coef = np.empty((3, h.size))
    coef[0] = -h
    np.multiply(h, centres, out=coef[1])
    coef[2] = coef[1] * centres
    coef[1] *= 2.0
    coef[2] *= -1.0
    xs = np.empty((x.size, 3))
    np.multiply(x, x, out=xs[:, 0])
    xs[:, 1] = x
    xs[:, 2] = 1.0
    q = xs @ coef
    psi = np.exp(q, out=q)
    total = psi.sum(axis=1)
    if not total.min() > 1e-250:
        # far from every centre: shift each row by its largest exponent before normalising
        q = -h * (x[:, None] - centres) ** 2
        psi = np.exp(q - q.max(axis=1, keepdims=True))
        total = psi.sum(axis=1)
    psi *= (kappa / total)[:, None]
    return psi


class ForcingTerm:
    """The learned forcing term ``f`` of eq 13 over the Gaussian basis of eq 14.

    Parameters
    ----------
    params : DmpParams
        Phase, basis space and ``tau`` of the DMP the weights belong to.
    duration : float
        Demonstration duration ``T`` in phase time (s).
    centres, widths : array, shape (N,)
        Basis centres and widths ``sigma_i`` in the basis space.
    weights : array, shape (N,) or (D, N)
        Weights ``w_i`` (eq 22), one row per dimension.

    Calling it with times ``s`` (s since the primitive started) gives ``f`` of shape (P,) for
    weights (N,) or (P, D) for weights (D, N), through :func:`design_matrix` (the fit's
    ``Phi``). :meth:`at` gives ``(f, kappa)`` as floats for one time and one-dimensional weights,
    the per-tick path of the cooperative DMP; the two agree to rounding.
    """

    def __init__(self, params: DmpParams, duration: float, centres, widths, weights):
        self.params = params
        self.duration = float(duration)
        self.centres = np.asarray(centres, dtype=float)
        self.widths = np.asarray(widths, dtype=float)
        self.weights = np.asarray(weights, dtype=float)
        self.canonical = canonical(params, self.duration)
        self._tau = params.tau
        self._time_basis = params.basis_space == "time"
        self._kappa_at = self.canonical.at
        self._basis = None
        if self.weights.ndim == 1:
            h = 0.5 / self.widths**2
            self._basis = tuple(
                zip(self.centres.tolist(), h.tolist(), self.weights.tolist(), strict=True)
            )

    def __call__(self, s) -> np.ndarray:
        """``f`` at times ``s`` (s) since the start, shape (P,) or (P, D)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        phi = design_matrix(s / self._tau, self.params, self.duration, self.centres, self.widths)
        return phi @ self.weights.T

    def kappa_at(self, s: float) -> float:
        """Phase ``kappa`` at one time ``s`` (s) since the start."""
        return self._kappa_at(s / self._tau)

    def at(self, s: float) -> tuple[float, float]:
        """``(f, kappa)`` at one time ``s`` (s) since the start (weights of shape (N,))."""
        basis = self._basis
        if basis is None:
            raise ParameterError("weights.shape", self.weights.shape, "(N,) for ForcingTerm.at")
        r = s / self._tau
        kappa = self._kappa_at(r)
        x = r if self._time_basis else kappa
        num = 0.0
        den = 0.0
        exp = math.exp
        for c, h, w in basis:
            z = x - c
            psi = exp(-h * z * z)
            num += w * psi
            den += psi
        if den <= 1e-250:
            # far from every centre: shift by the largest exponent, as design_matrix does
            q = [-h * (x - c) * (x - c) for c, h, _ in basis]
            top = max(q)
            psis = [exp(v - top) for v in q]
            num = sum(w * p for (_, _, w), p in zip(basis, psis, strict=True))
            den = sum(psis)
        return kappa * num / den, kappa


class Dmp:
    """A discrete DMP with ``D`` independent transformation systems sharing one phase.

    Parameters
    ----------
    params : DmpParams
    centres, widths : array, shape (N,), optional
        Basis centres and widths ``sigma_i`` in the basis space; default :func:`default_basis`.

    Attributes (after :meth:`fit`)
    ------------------------------
    weights_ : array, shape (D, N)
    centres_, widths_ : array, shape (N,)
    duration_ : float
        Demonstration duration in phase time ``T`` (s).
    start_, start_velocity_, goal_ : array, shape (D,)
    f_demo_ : array, shape (P, D)
        The eq 20 targets; ``residual_`` is the RMS of ``Phi W - F`` per dimension, shape (D,).
    """

    def __init__(self, params: DmpParams | None = None, centres=None, widths=None):
        self.params = params or DmpParams()
        self._centres = None if centres is None else finite_array("centres", centres, (None,))
        self._widths = None if widths is None else finite_array("widths", widths, (None,))
        for name, arr in (("centres", self._centres), ("widths", self._widths)):
            if arr is not None and arr.shape[0] != self.params.n_basis:
                raise ParameterError(f"{name}.shape", arr.shape, f"({self.params.n_basis},)")
        if self._widths is not None and not np.all(self._widths > 0):
            raise ParameterError("widths", self._widths, "values > 0")

    def fit(self, t, m, goal=None, m_dot=None, m_ddot=None) -> Dmp:
        """Fit the weights to one demonstration (eqs 20-22).

        Parameters
        ----------
        t : array, shape (P,)
            Strictly increasing sample times (s).
        m : array, shape (P,) or (P, D)
            Positions (m).
        goal : array, shape (D,) or (P, D), optional
            Attractor ``g_demo``; default the last sample.
        m_dot, m_ddot : array like ``m``, optional
            Velocities and accelerations; default finite differences.
        """
        p = self.params
        t = finite_array("t", t, (None,))
        m = _as_2d(finite_array("m", m))
        if m.shape[0] != t.shape[0]:
            raise ParameterError("m.shape", m.shape, f"({t.shape[0]}, D)")
        if t.shape[0] < p.n_basis or not (t[1:] > t[:-1]).all():
            raise LearningError(
                f"need a strictly increasing time axis with at least {p.n_basis} samples"
            )
        s = t - t[0]
        r = s / p.tau
        self.duration_ = float(r[-1])
        if self._centres is None:
            self.centres_, self.widths_ = default_basis(p, self.duration_)
        else:
            self.centres_, self.widths_ = self._centres.copy(), self._widths.copy()
        v = gradient(m, s) if m_dot is None else _as_2d(finite_array("m_dot", m_dot))
        f, g = forcing_targets(s, m, p, goal, v, m_ddot)
        phi = design_matrix(r, p, self.duration_, self.centres_, self.widths_)
        self.weights_ = fit_weights(phi, f, p)
        self.f_demo_ = f
        self._phi = phi
        self.start_ = m[0].copy()
        self.start_velocity_ = v[0].copy()
        self.goal_ = np.asarray(g, dtype=float).reshape(-1).copy()
        return self

    @property
    def residual_(self) -> np.ndarray:
        """RMS of ``Phi W - F`` at the fit, per dimension, shape (D,)."""
        return np.sqrt(np.mean((self._phi @ self.weights_.T - self.f_demo_) ** 2, axis=0))

    @property
    def forcing_term_(self) -> ForcingTerm:
        """The learned forcing term (eq 13) as a :class:`ForcingTerm`, weights (D, N)."""
        return ForcingTerm(self.params, self.duration_, self.centres_, self.widths_, self.weights_)

    def forcing(self, s) -> np.ndarray:
        """Learned forcing term ``f`` at times ``s`` (s) since the start, shape (P, D)."""
        return self.forcing_term_(s)

    def rollout(
        self,
        dt: float | None = None,
        t_end: float | None = None,
        start=None,
        goal=None,
        start_velocity=None,
        substeps: int = 4,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Integrate eqs 10-11 from ``start``: ``substeps`` backward Euler steps per output sample.

        The integrator is :class:`~.transformation.TransformationSystem`, the one the
        cooperative DMP runs per control tick; the forcing term is held over each sub-step at its
        value at the sub-step's start. Returns ``t`` (n,), ``m`` (n, D) and ``m_dot`` (n, D).
        Defaults: ``dt`` the params' ``delta_t``, ``t_end`` the demonstration's duration
        ``tau T``, start/goal/velocity those of the demonstration.
        """
        p = self.params
        dt = positive("dt", p.delta_t if dt is None else dt)
        t_end = positive("t_end", p.tau * self.duration_ if t_end is None else t_end)
        substeps = positive_int("substeps", substeps)
        y = np.array(self.start_ if start is None else start, dtype=float).reshape(-1)
        g = np.array(self.goal_ if goal is None else goal, dtype=float).reshape(-1)
        v0 = self.start_velocity_ if start_velocity is None else start_velocity
        n = p.tau * np.array(v0, dtype=float).reshape(-1)
        steps = int(round(t_end / dt))
        t = np.arange(steps + 1) * dt
        h = dt / substeps
        # forcing at every sub-step's start, evaluated in one batch
        fs = self.forcing(np.arange(steps * substeps) * h)
        out_m = np.empty((steps + 1, y.size))
        out_v = np.empty_like(out_m)
        out_m[0], out_v[0] = y, n / p.tau
        system = TransformationSystem(p.tau, p.alpha_n, p.beta_n)
        k = 0
        for i in range(1, steps + 1):
            for _ in range(substeps):
                y, n = system.step(h, y, n, g, fs[k])
                k += 1
            out_m[i], out_v[i] = y, n / p.tau
        return t, out_m, out_v
