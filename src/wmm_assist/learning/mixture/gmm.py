"""Fitting a Gaussian mixture by EM from a k-means start, and choosing ``K`` by BIC (paper
eqs 23-24).

EM alternates the E-step (eq 24 in log space) and the M-step (weighted means and covariances) from
the hard responsibilities of :func:`~.kmeans.kmeans`. The covariance regularisation ``reg_covar``
(added to the diagonal of every covariance at every M-step) is a parameter of the fit and is
stored in the fitted model; nothing is added silently.

The mixture itself (:class:`~.gaussian_mixture.GaussianMixture`) and k-means (:func:`kmeans`) are
in their own modules; their names are importable from here as well.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import finite_array, nonnegative, positive_int
from .gaussian_mixture import (
    LOG_2PI,
    GaussianMixture,
    _log_prob_kn,
    _logsumexp_cols,
    _precision_cholesky,
)
from .kmeans import kmeans

__all__ = [
    "LOG_2PI",
    "GMMParams",
    "GaussianMixture",
    "fit_gmm",
    "kmeans",
    "select_n_components",
]

_EPS = 10.0 * np.finfo(float).eps


@dataclass(frozen=True)
class GMMParams:
    """Parameters of the EM fit.

    Attributes
    ----------
    n_components : int
        Number of Gaussians ``K`` (the paper uses 10, 12 and 10 for lift, carry and lower).
    reg_covar : float
        Added to the diagonal of every covariance at every M-step, in squared data units.
        ``0`` fits the plain maximum-likelihood estimate (and fails with :class:`LearningError`
        when a covariance becomes singular).
    tol : float
        EM stops when the mean log-likelihood changes by less than ``tol`` between iterations.
    max_iter : int
        Cap on EM iterations; ``converged_`` reports whether ``tol`` was met before it.
    kmeans_max_iter : int
        Cap on Lloyd iterations of the k-means initialisation.
    seed : int
        Seed of the k-means++ seeding; the same seed and data give the same model.
    """

    n_components: int = 10
    reg_covar: float = 1e-6
    tol: float = 1e-3
    max_iter: int = 100
    kmeans_max_iter: int = 100
    seed: int = 0

    def __post_init__(self):
        positive_int("n_components", self.n_components)
        nonnegative("reg_covar", self.reg_covar)
        nonnegative("tol", self.tol)
        positive_int("max_iter", self.max_iter)
        positive_int("kmeans_max_iter", self.kmeans_max_iter)
        positive_int("seed", self.seed, minimum=0)


def fit_gmm(X, params: GMMParams = GMMParams()) -> GaussianMixture:
    """Fit a full-covariance GMM to X (shape (N, D)) by EM from a k-means initialisation.

    The k-means labels (k-means++ seeding, Lloyd iterations, :func:`kmeans`) give hard
    responsibilities for a first M-step; EM then alternates E-step (eq 24 in log space) and
    M-step until the mean log-likelihood changes by less than ``params.tol`` or
    ``params.max_iter`` iterations have run.

    Raises
    ------
    ParameterError
        X not finite, not 2-D, or with fewer rows than ``n_components``.
    LearningError
        Fewer distinct points than components, or a singular covariance with ``reg_covar = 0``.
    """
    if not isinstance(params, GMMParams):
        raise ParameterError("params", params, "a GMMParams")
    X = finite_array("X", X, (None, None))
    n, d = X.shape
    k = params.n_components
    if d < 1 or n < k:
        raise ParameterError("X.shape", X.shape, f"(N, D) with D >= 1 and N >= n_components={k}")
    rng = np.random.default_rng(params.seed)
    _, labels = kmeans(X, k, rng, max_iter=params.kmeans_max_iter)
    XT = np.ascontiguousarray(X.T)
    resp = np.zeros((k, n))  # component-major responsibilities
    resp[labels, np.arange(n)] = 1.0
    reg = params.reg_covar
    weights, means, covs = _m_step(XT, X, resp, reg)
    prec_chol, log_det_half = _precision_cholesky(covs, reg)
    history = []
    previous = -np.inf
    converged = False
    for _ in range(params.max_iter):
        wlp = _log_prob_kn(XT, np.log(weights), means, prec_chol, log_det_half)
        log_norm = _logsumexp_cols(wlp)
        current = float(np.mean(log_norm))
        history.append(current)
        resp = np.exp(wlp - log_norm)
        weights, means, covs = _m_step(XT, X, resp, reg)
        prec_chol, log_det_half = _precision_cholesky(covs, reg)
        if abs(current - previous) < params.tol:
            converged = True
            break
        previous = current
    return GaussianMixture(
        weights / weights.sum(),
        means,
        covs,
        reg_covar=reg,
        converged_=converged,
        n_iter_=len(history),
        lower_bounds_=np.asarray(history),
    )


def select_n_components(
    X, candidates, params: GMMParams = GMMParams()
) -> tuple[GaussianMixture, dict[int, float]]:
    """Fit one GMM per candidate ``K`` and return the one of lowest BIC and all BIC values.

    ``params`` supplies every setting except ``n_components``.
    """
    cands = [positive_int("candidates[i]", c) for c in candidates]
    if not cands:
        raise ParameterError("candidates", candidates, "a non-empty list of integers >= 1")
    X = finite_array("X", X, (None, None))
    best, scores = None, {}
    for c in cands:
        model = fit_gmm(X, replace(params, n_components=c))
        scores[c] = model.bic(X)
        if best is None or scores[c] < scores[best.n_components]:
            best = model
    return best, scores


def _m_step(XT: np.ndarray, X: np.ndarray, resp: np.ndarray, reg: float):
    """M-step on ``XT`` (D, N) and component-major responsibilities ``resp`` (K, N)."""
    d, n = XT.shape
    nk = resp.sum(axis=1) + _EPS
    means = (resp @ X) / nk[:, None]
    diff = XT[None, :, :] - means[:, :, None]  # (K, D, N)
    covs = np.matmul(diff * resp[:, None, :], diff.transpose(0, 2, 1)) / nk[:, None, None]
    covs = 0.5 * (covs + covs.transpose(0, 2, 1))
    idx = np.arange(d)
    covs[:, idx, idx] += reg
    return nk / n, means, covs
