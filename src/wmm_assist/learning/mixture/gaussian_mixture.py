"""A Gaussian mixture model: density, responsibilities, sampling and its file (paper eqs 23-24).

Notation: ``N`` samples, ``D`` dimensions, ``K`` components. A data point ``xi_n`` (shape
``(D,)``) stacks whatever a demonstration records (end-effector position in m, velocity in m/s,
force in N); the model is unit-agnostic, so scale the columns to comparable magnitudes when
they differ by many orders.

- eq 23: ``p(xi) = sum_k pi_k N(xi | mu_k, Sigma_k)`` -> :meth:`GaussianMixture.score_samples`.
- eq 24: ``w_{n,k} = pi_k N(xi_n | mu_k, Sigma_k) / sum_j pi_j N(xi_n | mu_j, Sigma_j)``
  -> :meth:`GaussianMixture.responsibilities`.

Densities are computed in log space (log-sum-exp over components, Cholesky factors of the
covariances); the kernels below are shared with the EM fit (:mod:`.gmm`). Fitting is in
:mod:`.gmm` (:func:`~.gmm.fit_gmm`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...core.errors import LearningError, ModelFileError, ParameterError
from ...core.validation import finite_array, nonnegative, positive_int
from ...io.modelfile import load_model, save_model

__all__ = ["LOG_2PI", "GaussianMixture"]

LOG_2PI = math.log(2.0 * math.pi)
MODEL_KIND = "gmm"
MODEL_VERSION = 1


@dataclass(frozen=True, eq=False)
class GaussianMixture:
    """A frozen Gaussian mixture: plain arrays plus the record of how it was fitted.

    Parameters
    ----------
    priors : array, shape (K,)
        Mixing weights ``pi_k`` (non-negative, summing to 1).
    means : array, shape (K, D)
        Component means ``mu_k``.
    covariances : array, shape (K, D, D)
        Symmetric positive-definite component covariances ``Sigma_k`` (``reg_covar`` included).
    reg_covar : float
        The regularisation that was added to each covariance diagonal when fitting (0 if none).
    converged_ : bool or None
        Whether EM met its tolerance (None for a model not fitted by :func:`~.gmm.fit_gmm`).
    n_iter_ : int
        Number of EM iterations run.
    lower_bounds_ : array, shape (n_iter_,)
        Mean log-likelihood of the training data at each E-step (the parameters before that
        iteration's M-step); non-decreasing for exact EM (``reg_covar = 0``).
    """

    priors: np.ndarray
    means: np.ndarray
    covariances: np.ndarray
    reg_covar: float = 0.0
    converged_: bool | None = None
    n_iter_: int = 0
    lower_bounds_: np.ndarray = field(default_factory=lambda: np.empty(0))

    def __post_init__(self):
        means = finite_array("means", self.means, (None, None))
        k, d = means.shape
        if k < 1 or d < 1:
            raise ParameterError("means.shape", means.shape, "shape (K, D) with K, D >= 1")
        priors = finite_array("priors", self.priors, (k,))
        if np.any(priors < 0.0) or abs(priors.sum() - 1.0) > 1e-8:
            raise ParameterError("priors", priors, "non-negative weights summing to 1")
        covs = finite_array("covariances", self.covariances, (k, d, d))
        if not np.allclose(covs, covs.transpose(0, 2, 1), rtol=1e-10, atol=1e-14):
            raise ParameterError("covariances", "non-symmetric", "symmetric matrices")
        nonnegative("reg_covar", self.reg_covar)
        lbs = finite_array("lower_bounds_", self.lower_bounds_, (None,))
        try:
            prec_chol, log_det_half = _precision_cholesky(covs)
        except LearningError as exc:
            raise ParameterError("covariances", "not positive definite", str(exc)) from exc
        for name, arr in (
            ("priors", priors),
            ("means", means),
            ("covariances", covs),
            ("lower_bounds_", lbs),
        ):
            arr = arr.copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "reg_covar", float(self.reg_covar))
        object.__setattr__(self, "n_iter_", int(self.n_iter_))
        with np.errstate(divide="ignore"):
            object.__setattr__(self, "_log_priors", np.log(priors))
        object.__setattr__(self, "_prec_chol", prec_chol)
        object.__setattr__(self, "_log_det_half", log_det_half)

    # ----------------------------------------------------------------- sizes
    @property
    def n_components(self) -> int:
        """Number of components ``K``."""
        return self.means.shape[0]

    @property
    def n_dims(self) -> int:
        """Data dimension ``D``."""
        return self.means.shape[1]

    @property
    def lower_bound_(self) -> float:
        """Last mean log-likelihood recorded by EM (nan when not fitted)."""
        return float(self.lower_bounds_[-1]) if self.lower_bounds_.size else math.nan

    @property
    def n_parameters(self) -> int:
        """Free parameters: ``K - 1`` priors, ``K D`` means, ``K D (D + 1) / 2`` covariances."""
        k, d = self.means.shape
        return (k - 1) + k * d + k * d * (d + 1) // 2

    # ------------------------------------------------------------ densities
    def _check_x(self, X) -> np.ndarray:
        X = finite_array("X", X, (None, self.n_dims))
        return X

    def weighted_log_prob(self, X) -> np.ndarray:
        """``log pi_k + log N(x_n | mu_k, Sigma_k)``, array shape (N, K), for X of shape (N, D)."""
        return self._log_prob_kn(X).T

    def _log_prob_kn(self, X) -> np.ndarray:
        XT = np.ascontiguousarray(self._check_x(X).T)
        return _log_prob_kn(XT, self._log_priors, self.means, self._prec_chol, self._log_det_half)

    def score_samples(self, X) -> np.ndarray:
        """Log density ``log p(x_n)`` of eq 23, array shape (N,), for X of shape (N, D)."""
        return _logsumexp_cols(self._log_prob_kn(X))

    def score(self, X) -> float:
        """Mean log density over the rows of X (the EM objective)."""
        return float(np.mean(self.score_samples(X)))

    def responsibilities(self, X) -> np.ndarray:
        """Eq 24: ``w_{n,k}``, array shape (N, K), rows summing to 1, for X of shape (N, D)."""
        wlp = self._log_prob_kn(X)
        return np.exp(wlp - _logsumexp_cols(wlp)).T

    def labels(self, X) -> np.ndarray:
        """Index of the most responsible component for each row, shape (N,)."""
        return np.argmax(self._log_prob_kn(X), axis=0)

    def bic(self, X) -> float:
        """Bayesian information criterion ``-2 N score + p log N`` (lower is better)."""
        X = self._check_x(X)
        n = X.shape[0]
        return -2.0 * n * self.score(X) + self.n_parameters * math.log(n)

    def marginal(self, indices) -> GaussianMixture:
        """The mixture over the dimensions ``indices`` (same priors; means/covariance blocks)."""
        idx = _check_indices("indices", indices, self.n_dims)
        return GaussianMixture(
            self.priors,
            self.means[:, idx],
            self.covariances[:, idx][:, :, idx],
            reg_covar=self.reg_covar,
        )

    def sample(self, n_samples: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Draw ``n_samples`` points; returns ``(X (n, D), component labels (n,))``."""
        n_samples = positive_int("n_samples", n_samples)
        rng = np.random.default_rng(positive_int("seed", seed, minimum=0))
        labels = rng.choice(self.n_components, size=n_samples, p=self.priors)
        chol = np.linalg.cholesky(self.covariances)
        z = rng.standard_normal((n_samples, self.n_dims))
        X = self.means[labels] + np.einsum("nij,nj->ni", chol[labels], z)
        return X, labels

    # ------------------------------------------------------------------- io
    def save(self, path: str | Path) -> Path:
        """Write the model (kind ``"gmm"``, version 1); returns the path written."""
        return save_model(path, MODEL_KIND, MODEL_VERSION, self._arrays(), self._params())

    def _arrays(self) -> dict[str, np.ndarray]:
        return {
            "priors": self.priors,
            "means": self.means,
            "covariances": self.covariances,
            "lower_bounds": self.lower_bounds_,
        }

    def _params(self) -> dict:
        return {
            "n_components": self.n_components,
            "n_dims": self.n_dims,
            "reg_covar": self.reg_covar,
            "converged": self.converged_,
            "n_iter": self.n_iter_,
        }

    @classmethod
    def load(cls, path: str | Path) -> GaussianMixture:
        """Read a model written by :meth:`save`; raises ModelFileError if corrupt/mismatched."""
        arrays, params, _ = load_model(path, MODEL_KIND, (MODEL_VERSION,))
        return cls._from_file(path, arrays, params)

    @classmethod
    def _from_file(cls, path, arrays: dict, params: dict) -> GaussianMixture:
        need = ("priors", "means", "covariances", "lower_bounds")
        missing = [n for n in need if n not in arrays]
        if missing:
            raise ModelFileError(f"model file {path} lacks the arrays {missing}")
        k, d = params.get("n_components"), params.get("n_dims")
        if arrays["means"].shape != (k, d) or arrays["covariances"].shape != (k, d, d):
            raise ModelFileError(
                f"model file {path}: array shapes {arrays['means'].shape}, "
                f"{arrays['covariances'].shape} do not match K={k}, D={d} in its header"
            )
        try:
            return cls(
                arrays["priors"],
                arrays["means"],
                arrays["covariances"],
                reg_covar=params.get("reg_covar", 0.0),
                converged_=params.get("converged"),
                n_iter_=params.get("n_iter", 0),
                lower_bounds_=arrays["lower_bounds"],
            )
        except ParameterError as exc:
            raise ModelFileError(f"model file {path} holds an invalid mixture: {exc}") from exc


# ---------------------------------------------------------------------------- kernels
def _precision_cholesky(covs: np.ndarray, reg: float | None = None):
    """Upper factors ``U_k = L_k^-T`` with ``Sigma_k = L_k L_k^T``, and ``sum log diag L_k``."""
    try:
        chol = np.linalg.cholesky(covs)
    except np.linalg.LinAlgError:
        bad = []
        for j, c in enumerate(covs):
            try:
                np.linalg.cholesky(c)
            except np.linalg.LinAlgError:
                bad.append(j)
        hint = "" if reg is None else f" (reg_covar = {reg}); use reg_covar > 0 or fewer components"
        raise LearningError(
            f"covariance of component(s) {bad} is singular or not positive definite: the data "
            f"are degenerate there (duplicate points or a constant dimension){hint}"
        ) from None
    diag = np.diagonal(chol, axis1=1, axis2=2)
    if np.any(diag <= 0.0) or not np.all(np.isfinite(diag)):
        raise LearningError("a covariance Cholesky factor has a non-positive diagonal")
    d = covs.shape[-1]
    eye = np.broadcast_to(np.eye(d), covs.shape)
    linv = np.linalg.solve(chol, eye)
    return linv.transpose(0, 2, 1), np.sum(np.log(diag), axis=1)


def _log_prob_kn(XT, log_priors, means, prec_chol, log_det_half) -> np.ndarray:
    """``log pi_k + log N(x_n | mu_k, Sigma_k)`` as a component-major array (K, N).

    With ``U_k = L_k^-T`` the whitened residual is ``y = U_k^T (x - mu_k)``, so
    ``(x - mu)^T Sigma^-1 (x - mu) = |y|^2`` and ``log det Sigma_k = 2 sum log diag L_k``.
    """
    k, d, _ = prec_chol.shape
    ut = prec_chol.transpose(0, 2, 1)  # (K, D, D): rows of U_k^T
    offset = np.einsum("kij,kj->ki", ut, means).reshape(k * d, 1)
    y = (ut.reshape(k * d, d) @ XT - offset).reshape(k, d, -1)
    maha = np.einsum("kdn,kdn->kn", y, y)
    return (log_priors - log_det_half - 0.5 * d * LOG_2PI)[:, None] - 0.5 * maha


def _logsumexp_cols(a: np.ndarray) -> np.ndarray:
    """``log sum_k exp a[k, n]`` for a component-major array (K, N)."""
    m = np.max(a, axis=0)
    m = np.where(np.isfinite(m), m, 0.0)
    return m + np.log(np.sum(np.exp(a - m), axis=0))


def _check_indices(name: str, indices, n_dims: int) -> np.ndarray:
    try:
        idx = np.asarray(indices)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, indices, "a list of dimension indices") from exc
    idx = np.atleast_1d(idx)
    ok = (
        idx.ndim == 1
        and idx.size >= 1
        and np.issubdtype(idx.dtype, np.integer)
        and np.all((idx >= 0) & (idx < n_dims))
        and np.unique(idx).size == idx.size
    )
    if not ok:
        raise ParameterError(name, indices, f"distinct integer indices in [0, {n_dims})")
    return idx.astype(np.intp)
