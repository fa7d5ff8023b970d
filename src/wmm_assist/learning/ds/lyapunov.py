"""The quadratic Lyapunov function ``V(x) = (x - g)^T P (x - g)`` of a learned DS.

``P`` is chosen so that ``V`` decreases along the demonstrations, i.e. the gradient ``2 P e`` and
the velocity ``v`` point in opposite directions at the samples (``e = x - g``). Following the
idea of Figueroa & Billard (2018, P-QLF), we minimise a smooth hinge on the cosine

    c_n = (P e_n) . v_n / (|P e_n| |v_n|),   J(P) = mean_n softplus(beta (c_n + m)) / beta,

over symmetric ``P`` with eigenvalues in ``[1 / max_condition, 1]`` (the cosine does not depend
on the scale of ``P``; the bound keeps ``V`` well conditioned) by projected gradient descent with
Armijo backtracking from ``P = I``. The projection clips the eigenvalues. ``m`` (margin) asks
for a clear decrease, not just a negative sign.
"""

from __future__ import annotations

import numpy as np

from ...core.errors import ParameterError

__all__ = ["fit_lyapunov_matrix", "lyapunov_cosines", "project_eigenvalues"]


def project_eigenvalues(P: np.ndarray, low: float, high: float) -> np.ndarray:
    """Nearest (Frobenius) symmetric matrix to ``P`` with eigenvalues in ``[low, high]``."""
    S = 0.5 * (P + P.T)
    lam, Q = np.linalg.eigh(S)
    return (Q * np.clip(lam, low, high)) @ Q.T


def lyapunov_cosines(P: np.ndarray, errors: np.ndarray, velocities: np.ndarray) -> np.ndarray:
    """``cos angle(P e_n, v_n)`` for rows of ``errors`` and ``velocities`` (N, D); shape (N,)."""
    a = errors @ P
    na = np.linalg.norm(a, axis=1)
    nv = np.linalg.norm(velocities, axis=1)
    return np.einsum("nd,nd->n", a, velocities) / np.maximum(na * nv, 1e-300)


def fit_lyapunov_matrix(
    errors,
    velocities,
    max_condition: float = 100.0,
    margin: float = 0.2,
    sharpness: float = 10.0,
    max_iter: int = 300,
) -> np.ndarray:
    """Fit ``P`` (D, D), largest eigenvalue 1, so that ``V`` decreases along the samples.

    Parameters
    ----------
    errors : array (N, D)
        ``x_n - g`` at informative samples (not at the goal, not at rest).
    velocities : array (N, D)
        Demonstrated velocities there.
    max_condition : float
        Largest allowed ratio of the eigenvalues of ``P`` (>= 1).
    margin, sharpness : float
        ``m`` and ``beta`` of the hinge.
    max_iter : int
        Cap on projected-gradient iterations.
    """
    E = np.asarray(errors, dtype=float)
    V = np.asarray(velocities, dtype=float)
    n, d = E.shape
    if n == 0:
        raise ParameterError("errors", E.shape, "at least one informative sample")
    if not max_condition >= 1.0:
        raise ParameterError("max_condition", max_condition, "a number >= 1")
    low = 1.0 / max_condition
    E = E / np.linalg.norm(E, axis=1, keepdims=True)
    Vh = V / np.linalg.norm(V, axis=1, keepdims=True)
    beta, m = float(sharpness), float(margin)

    def objective(P):
        a = E @ P
        na = np.linalg.norm(a, axis=1)
        c = np.einsum("nd,nd->n", a, Vh) / na
        z = beta * (c + m)
        return float(np.mean(np.logaddexp(0.0, z)) / beta), c, a, na, z

    P = np.eye(d)
    f, c, a, na, z = objective(P)
    step = 1.0
    for _ in range(max_iter):
        s = 0.5 * (1.0 + np.tanh(0.5 * z))  # softplus'(z) = sigmoid(z), overflow-free
        dcda = Vh / na[:, None] - (c / na**2)[:, None] * a
        G = (dcda * s[:, None]).T @ E / n
        G = 0.5 * (G + G.T)
        improved = False
        while step > 1e-8:
            P_new = project_eigenvalues(P - step * G, low, 1.0)
            f_new, *rest = objective(P_new)
            if f_new <= f - 1e-4 * np.sum(G * (P - P_new)):
                improved = True
                break
            step *= 0.5
        if not improved:
            break
        P, f = P_new, f_new
        c, a, na, z = rest
        step = min(2.0 * step, 100.0)
    return P / np.linalg.eigvalsh(P)[-1]
