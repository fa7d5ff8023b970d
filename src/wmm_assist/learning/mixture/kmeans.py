"""k-means clustering: greedy k-means++ seeding, then Lloyd iterations (the EM start of
:func:`~.gmm.fit_gmm`)."""

from __future__ import annotations

import math

import numpy as np

from ...core.errors import LearningError

__all__ = ["kmeans"]


def kmeans(
    X, n_clusters: int, rng: np.random.Generator, max_iter: int = 100, tol: float = 1e-4
) -> tuple[np.ndarray, np.ndarray]:
    """k-means: greedy k-means++ seeding then Lloyd iterations.

    Parameters
    ----------
    X : array, shape (N, D)
    n_clusters : int
    rng : numpy Generator (the only source of randomness)
    max_iter : int
        Cap on Lloyd iterations.
    tol : float
        Stop when the summed squared centre shift is below ``tol`` times the mean per-dimension
        variance of X.

    Returns
    -------
    centers : array, shape (n_clusters, D)
    labels : array of int, shape (N,)

    Raises
    ------
    LearningError
        X has fewer distinct points than ``n_clusters``.
    """
    X = np.asarray(X, dtype=float)
    n = X.shape[0]
    centers = _kmeans_plusplus(X, n_clusters, rng)
    x_sq = np.einsum("nd,nd->n", X, X)
    threshold = tol * float(np.mean(np.var(X, axis=0)))
    labels = np.zeros(n, dtype=np.intp)
    for _ in range(max_iter):
        d2 = _sq_dist(X, x_sq, centers)
        labels = np.argmin(d2, axis=1)
        counts = np.bincount(labels, minlength=n_clusters)
        onehot = np.zeros((n, n_clusters))
        onehot[np.arange(n), labels] = 1.0
        sums = onehot.T @ X
        new = centers.copy()
        full = counts > 0
        new[full] = sums[full] / counts[full, None]
        if not np.all(full):
            # re-seed each empty cluster at the point farthest from its centre
            far = np.argsort(d2[np.arange(n), labels])[::-1]
            new[~full] = X[far[: int(np.sum(~full))]]
        shift = float(np.sum((new - centers) ** 2))
        centers = new
        if shift <= threshold:
            break
    labels = np.argmin(_sq_dist(X, x_sq, centers), axis=1)
    return centers, labels


# ---------------------------------------------------------------------------- internals
def _kmeans_plusplus(X: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    n, d = X.shape
    n_trials = 2 + int(math.log(k))
    centers = np.empty((k, d))
    centers[0] = X[rng.integers(n)]
    closest = np.sum((X - centers[0]) ** 2, axis=1)
    x_sq = np.einsum("nd,nd->n", X, X)
    for c in range(1, k):
        total = float(closest.sum())
        if not total > 0.0:
            raise LearningError(
                f"the data have fewer distinct points ({c}) than n_components={k}; "
                "use fewer components or more varied demonstrations"
            )
        cum = np.cumsum(closest)
        picks = np.searchsorted(cum, rng.uniform(0.0, total, n_trials), side="right")
        picks = np.minimum(picks, n - 1)
        cand_d2 = _sq_dist(X, x_sq, X[picks]).T  # (n_trials, n)
        cand_closest = np.minimum(closest, cand_d2)
        best = int(np.argmin(cand_closest.sum(axis=1)))
        centers[c] = X[picks[best]]
        closest = cand_closest[best]
    return centers


def _sq_dist(X: np.ndarray, x_sq: np.ndarray, C: np.ndarray) -> np.ndarray:
    d2 = x_sq[:, None] - 2.0 * (X @ C.T) + np.einsum("kd,kd->k", C, C)[None, :]
    return np.maximum(d2, 0.0)
