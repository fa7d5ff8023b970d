"""Stability-constrained least squares for the linear systems of an LPV dynamical system.

The system is ``f(x) = sum_k gamma_k(x) A_k (x - g)`` with convex weights ``gamma_k``. With
``P = L L^T`` (Cholesky) write ``A_k = L^-T B_k L^T``. Then

    A_k^T P + P A_k = L (B_k + B_k^T) L^T,

so the Lyapunov condition ``A_k^T P + P A_k <= -2 r P`` is ``sym(B_k) <= -r I``: a convex set in
``B_k`` whose Frobenius projection is exact and cheap (clip the eigenvalues of the symmetric
part at ``-r``, keep the skew part). The fit minimises the velocity error over the samples

    J(B) = sum_n w_n |v_n - sum_k gamma_nk A_k e_n|^2 + ridge |B|^2,   e_n = x_n - g,

a quadratic in ``vec(B)``, by accelerated projected gradient (FISTA, Beck & Teboulle 2009) from
the projection of the unconstrained solution; no SDP solver is needed.
"""

from __future__ import annotations

import numpy as np

__all__ = ["fit_system_matrices", "project_contracting"]


def project_contracting(B: np.ndarray, rate: float) -> np.ndarray:
    """Nearest (Frobenius) matrices to ``B`` (K, D, D) with ``sym(B_k) <= -rate I``."""
    S = 0.5 * (B + B.transpose(0, 2, 1))
    W = B - S
    lam, Q = np.linalg.eigh(S)
    S = np.einsum("kij,kj,klj->kil", Q, np.minimum(lam, -rate), Q)
    return S + W


def fit_system_matrices(
    gamma: np.ndarray,
    errors: np.ndarray,
    velocities: np.ndarray,
    P: np.ndarray,
    rate: float,
    ridge_rel: float = 1e-6,
    max_iter: int = 2000,
    tol: float = 1e-9,
    sample_weights: np.ndarray | None = None,
) -> tuple[np.ndarray, dict]:
    """Fit ``A_k`` (K, D, D) with ``A_k^T P + P A_k <= -2 rate P``.

    Parameters
    ----------
    gamma : (N, K) mixing weights at the samples (rows sum to 1).
    errors : (N, D) ``x_n - g``.  velocities : (N, D) ``v_n``.
    P : (D, D) symmetric positive definite.  rate : float > 0 (1/s).
    ridge_rel : ridge weight relative to the mean diagonal of the normal matrix.
    max_iter, tol : FISTA cap and relative-step stopping tolerance.
    sample_weights : (N,) non-negative weights of the samples' squared errors (default 1).

    Returns ``A`` and a dict with ``iterations``, ``rms`` (velocity residual RMS) and
    ``rms_unconstrained`` (that of the plain least-squares solution).
    """
    N, K = gamma.shape
    D = errors.shape[1]
    L = np.linalg.cholesky(P)
    Lt_inv = np.linalg.inv(L.T)
    Y = errors @ L  # rows y_n = L^T e_n
    # prediction_n[i] = sum_{k,j,l} gamma_nk Lt_inv[i, j] B_k[j, l] y_n[l]
    Phi = np.einsum("nk,ij,nl->nikjl", gamma, Lt_inv, Y).reshape(N * D, K * D * D)
    v = velocities.reshape(N * D)
    if sample_weights is not None:
        sw = np.repeat(np.sqrt(sample_weights), D)
        Phi, v = Phi * sw[:, None], v * sw
    G = Phi.T @ Phi
    h = Phi.T @ v
    ridge = ridge_rel * float(np.trace(G)) / G.shape[0]
    G[np.diag_indices_from(G)] += ridge
    theta_ls = np.linalg.solve(G, h)
    step = 1.0 / float(np.linalg.eigvalsh(G)[-1])
    shape = (K, D, D)
    theta = project_contracting(theta_ls.reshape(shape), rate).reshape(-1)
    z, t = theta.copy(), 1.0
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007
        new = project_contracting((z - step * (G @ z - h)).reshape(shape), rate).reshape(-1)
        t_new = 0.5 * (1.0 + np.sqrt(1.0 + 4.0 * t * t))
        z = new + ((t - 1.0) / t_new) * (new - theta)
        moved = np.linalg.norm(new - theta)
        theta, t = new, t_new
        if moved <= tol * max(np.linalg.norm(theta), 1e-300):
            break
    B = theta.reshape(shape)
    A = np.einsum("ij,kjl,ml->kim", Lt_inv, B, L)  # L^-T B_k L^T
    n_eff = max(float(np.sum(sample_weights)) * D if sample_weights is not None else N * D, 1e-300)
    rms = float(np.sqrt(np.sum((Phi @ theta - v) ** 2) / n_eff))
    rms_ls = float(np.sqrt(np.sum((Phi @ theta_ls - v) ** 2) / n_eff))
    return A, {"iterations": it, "rms": rms, "rms_unconstrained": rms_ls}
