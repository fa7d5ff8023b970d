"""Learning a DMP's forcing-term weights from one demonstration (paper eqs 20-22).

- eq 20, :func:`forcing_targets`: ``f_demo = tau^2 m_ddot - alpha_n (beta_n (g_demo - m) -
  tau m_dot)``, derivatives by :func:`gradient` (second-order finite differences) when not given.
- eqs 21-22, :func:`fit_weights`: least squares on ``Phi W = F`` (``Phi`` from
  :func:`~.dmp.design_matrix`), or per-basis locally weighted regression.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ...core.errors import LearningError, ParameterError

if TYPE_CHECKING:
    from .dmp import DmpParams

__all__ = ["fit_weights", "forcing_targets", "gradient"]


def forcing_targets(
    t, m, params: DmpParams, goal=None, m_dot=None, m_ddot=None
) -> tuple[np.ndarray, np.ndarray]:
    """``f_demo`` of eq 20, shape (P, D), and the goal used, shape (D,).

    ``f_demo = tau^2 m_ddot - alpha_n (beta_n (g - m) - tau m_dot)``. Derivatives missing are
    taken by :func:`gradient` (second order everywhere). ``goal`` may be
    shape (D,) (a fixed attractor; default: the last sample) or (P, D) (a moving attractor).
    """
    t = np.asarray(t, dtype=float)
    m = _as_2d(m)
    m_dot = gradient(m, t) if m_dot is None else _as_2d(m_dot)
    m_ddot = gradient(m_dot, t) if m_ddot is None else _as_2d(m_ddot)
    if goal is None:
        g = m[-1]
    else:
        g = np.asarray(goal, dtype=float)
        if g.ndim == 0:
            g = np.full(m.shape[1], float(g))
        elif g.ndim == 1 and m.shape[1] == 1 and g.shape[0] == m.shape[0] > 1:
            g = g[:, None]
        if g.shape not in ((m.shape[1],), m.shape):
            raise ParameterError("goal.shape", g.shape, f"({m.shape[1]},) or {m.shape}")
    tau, a, b = params.tau, params.alpha_n, params.beta_n
    f = (tau * tau) * m_ddot + (a * tau) * m_dot
    f -= (a * b) * (g - m)
    return f, (g if g.ndim == 1 else g[-1])


def fit_weights(phi: np.ndarray, f: np.ndarray, params: DmpParams) -> np.ndarray:
    """Weights, shape (D, N), solving ``Phi W = F`` (eq 21) as eq 22 asks (or by LWR).

    Raises :class:`LearningError` when ``Phi`` is rank deficient (e.g. fewer samples than
    basis functions, or Gaussians that no sample reaches).
    """
    n = phi.shape[1]
    if params.solver == "lwr":
        # per-basis weighted regression (Schaal's LWR): psi_i kappa plays the role of a weight
        # and kappa of the regressor; psi_i kappa = phi_ik * sum_j psi_j, so use phi directly.
        kappa = phi.sum(axis=1)
        num = phi.T @ (f * kappa[:, None])  # (N, D)
        den = phi.T @ (kappa * kappa)  # (N,)
        if not np.all(den > 1e-300):
            raise LearningError("a basis function is not reached by any sample")
        return (num / den[:, None]).T
    gram = phi.T @ phi
    if params.regularization > 0.0:
        gram = gram + params.regularization * np.eye(n)
    rhs = phi.T @ f
    # Cholesky only to test the rank: a pivot below 1e-10 of the largest means Phi^T Phi is
    # numerically singular (condition number above ~1e20)
    try:
        d = np.diag(np.linalg.cholesky(gram))
    except np.linalg.LinAlgError:
        d = np.zeros(1)
    if not d.min() > 1e-10 * d.max():
        raise LearningError(
            f"the DMP fit is rank deficient ({phi.shape[0]} samples, {n} basis functions)"
        )
    return np.linalg.solve(gram, rhs).T


def gradient(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Derivative of ``y`` along axis 0: ``numpy.gradient(y, t, axis=0, edge_order=2)``, faster.

    Second-order central differences inside and second-order one-sided ones at the two ends.
    ``y`` shape (P, D), ``t`` shape (P,) increasing, P >= 3.
    """
    h = t[1:] - t[:-1]
    h_lo, h_hi = h.min(), h.max()
    if y.shape[0] < 3 or h_hi - h_lo > 1e-9 * h_hi:
        return np.gradient(y, t, axis=0, edge_order=2 if y.shape[0] > 2 else 1)
    out = np.empty_like(y)
    np.subtract(y[2:], y[:-2], out=out[1:-1])
    out[0] = 4.0 * y[1] - 3.0 * y[0] - y[2]
    out[-1] = 3.0 * y[-1] - 4.0 * y[-2] + y[-3]
    out *= 1.0 / (h_lo + h_hi)
    return out


def _as_2d(a) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    return a[:, None] if a.ndim == 1 else a
