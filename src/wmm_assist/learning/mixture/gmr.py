"""Gaussian mixture regression: condition a GMM on some of its dimensions (paper eq 27).

For component ``k`` split the mean and covariance into input ``i`` and output ``o`` blocks
(eq 27: ``mu_k = {mu_i, mu_o}``, ``Sigma_k = [[S_ii, S_io], [S_oi, S_oo]]``). Given an input
``x``:

- ``h_k(x) = pi_k N(x | mu_i,k, S_ii,k) / sum_j pi_j N(x | mu_i,j, S_ii,j)`` (responsibilities
  of the input-marginal mixture, computed in log space);
- ``m_k(x) = mu_o,k + A_k (x - mu_i,k)`` with ``A_k = S_oi,k S_ii,k^-1``;
- ``C_k = S_oo,k - A_k S_io,k`` (does not depend on x);
- conditional mean ``m(x) = sum_k h_k m_k(x)`` and, moment-matched, covariance
  ``C(x) = sum_k h_k (C_k + m_k m_k^T) - m m^T``.

Everything that does not depend on x (``A_k``, ``b_k = mu_o - A_k mu_i``, ``C_k``, the whitening
factors of ``S_ii,k`` and the log normalisers ``log pi_k - log sqrt(det 2 pi S_ii,k)``) is computed
once when a :class:`GMR` is built, so a query costs a few small array operations. In the carrying
step the input is the end-effector position (x, y) in m and the output its velocity in m/s.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ...core.errors import ModelFileError, ParameterError
from ...core.validation import finite_array
from ...io.modelfile import load_model, save_model
from .gaussian_mixture import LOG_2PI, GaussianMixture, _check_indices

__all__ = ["GMR", "MarginalWeights"]

MODEL_KIND = "gmr"
MODEL_VERSION = 1


class MarginalWeights:
    """Precomputed responsibilities ``h_k(x)`` of a mixture over some of its dimensions.

    Queries are shifted by a reference point ``x0`` (the mean of the component means) before
    whitening, ``y_k = L_k^-1 (x - x0) - L_k^-1 (mu_k - x0)`` with ``S_ii,k = L_k L_k^T``, so that
    one stacked matrix product whitens x for every component at once without losing precision
    to large absolute coordinates.

    Parameters
    ----------
    gmm : GaussianMixture
        The full mixture (D dimensions).
    indices : sequence of int
        The ``D_i`` input dimensions the queries give.
    """

    def __init__(self, gmm: GaussianMixture, indices):
        idx = _check_indices("input_indices", indices, gmm.n_dims)
        k, di = gmm.n_components, idx.size
        mu = gmm.means[:, idx]
        s_ii = gmm.covariances[:, idx][:, :, idx]
        chol = np.linalg.cholesky(s_ii)  # positive definite: a block of an SPD matrix
        linv = np.linalg.solve(chol, np.broadcast_to(np.eye(di), s_ii.shape))  # (K, Di, Di)
        with np.errstate(divide="ignore"):
            log_priors = np.log(gmm.priors)
        log_det_half = np.sum(np.log(np.diagonal(chol, axis1=1, axis2=2)), axis=1)
        self.indices = idx
        self.n_inputs = di
        self.n_components = k
        self.reference = mu.mean(axis=0)  # x0, shape (Di,)
        self.whiten = np.ascontiguousarray(linv.reshape(k * di, di))  # stacked L_k^-1
        self.offset = np.einsum("kij,kj->ki", linv, mu - self.reference).reshape(k * di)
        self.log_norm = log_priors - log_det_half - 0.5 * di * LOG_2PI  # (K,)
        # -0.5 * block sums: (y * y) @ half_sum = -0.5 |y_k|^2 for the stacked y, (K Di,) -> (K,)
        self._half_sum = np.kron(np.eye(k), np.full((di, 1), -0.5))

    def log_weights(self, X: np.ndarray) -> np.ndarray:
        """Unnormalised ``log pi_k N(x_n | mu_k, S_k)``, shape (N, K), for X of shape (N, D_i)."""
        y = ((X - self.reference) @ self.whiten.T - self.offset).reshape(
            X.shape[0], self.n_components, self.n_inputs
        )
        return self.log_norm - 0.5 * np.einsum("nki,nki->nk", y, y)

    def weights(self, X: np.ndarray) -> np.ndarray:
        """``h_k(x_n)``, shape (N, K), rows summing to 1, for X of shape (N, D_i)."""
        lw = self.log_weights(X)
        m = np.max(lw, axis=1, keepdims=True)
        if not np.all(np.isfinite(m)):
            raise ParameterError(
                "X", X, "finite queries within finite Mahalanobis distance of some component"
            )
        w = np.exp(lw - m)
        return w / np.sum(w, axis=1, keepdims=True)

    def unnormalised_one(self, xc: np.ndarray) -> np.ndarray:
        """``h_k(x) * c`` for some c > 0 (max entry 1), shape (K,), for ``xc = x - x0``.

        Raises ParameterError when x is non-finite (NaN propagates to every log weight).
        """
        if not math.isfinite(xc @ xc):  # NaN or inf in x (checked before it can warn)
            raise ParameterError("x", xc + self.reference, "a finite query")
        y = self.whiten @ xc - self.offset
        lw = self.log_norm + (y * y) @ self._half_sum
        m = lw.max()
        if not math.isfinite(m):
            raise ParameterError(
                "x",
                xc + self.reference,
                "a finite query within finite Mahalanobis distance of some component",
            )
        return np.exp(lw - m)


class GMR:
    """Gaussian mixture regression of the output dimensions on the input dimensions.

    Parameters
    ----------
    gmm : GaussianMixture
        Joint mixture over ``D`` dimensions.
    input_indices : sequence of int
        Dimensions given at query time (``D_i`` of them), e.g. the position (x, y).
    output_indices : sequence of int, optional
        Dimensions predicted (``D_o``), e.g. the velocity; default: all the others.
    """

    def __init__(self, gmm: GaussianMixture, input_indices, output_indices=None):
        if not isinstance(gmm, GaussianMixture):
            raise ParameterError("gmm", gmm, "a GaussianMixture")
        d = gmm.n_dims
        i_idx = _check_indices("input_indices", input_indices, d)
        if output_indices is None:
            o_idx = np.setdiff1d(np.arange(d), i_idx).astype(np.intp)
            if o_idx.size == 0:
                raise ParameterError("input_indices", input_indices, "fewer than all dimensions")
        else:
            o_idx = _check_indices("output_indices", output_indices, d)
        if np.intersect1d(i_idx, o_idx).size:
            raise ParameterError(
                "output_indices", output_indices, "indices disjoint from input_indices"
            )
        self.gmm = gmm
        self.input_indices = i_idx
        self.output_indices = o_idx
        self._inputs = MarginalWeights(gmm, i_idx)
        cov = gmm.covariances
        s_ii = cov[:, i_idx][:, :, i_idx]
        s_io = cov[:, i_idx][:, :, o_idx]
        s_oo = cov[:, o_idx][:, :, o_idx]
        # A_k = S_oi S_ii^-1  <=>  A_k^T = S_ii^-1 S_io  (S_ii symmetric)
        a = np.linalg.solve(s_ii, s_io).transpose(0, 2, 1)  # (K, Do, Di)
        c = s_oo - np.matmul(a, s_io)
        self.regression = np.ascontiguousarray(a)  # A_k, (K, Do, Di)
        self.offsets = gmm.means[:, o_idx] - np.einsum("koi,ki->ko", a, gmm.means[:, i_idx])
        self.conditional_covariances = 0.5 * (c + c.transpose(0, 2, 1))  # C_k, (K, Do, Do)
        for arr in (self.regression, self.offsets, self.conditional_covariances):
            arr.setflags(write=False)
        # with xc = x - x0:  m_k(x) = A_k xc + (b_k + A_k x0); rows [A_k | b_k + A_k x0] flattened
        x0 = self._inputs.reference
        b0 = self.offsets + np.einsum("koi,i->ko", a, x0)
        self._b0 = b0
        ab = np.concatenate([a, b0[:, :, None]], axis=2)  # (K, Do, Di + 1)
        # a trailing column of ones makes w @ _ab also return sum_k w_k
        k = gmm.n_components
        self._ab = np.ascontiguousarray(np.hstack([ab.reshape(k, -1), np.ones((k, 1))]))

    @property
    def n_inputs(self) -> int:
        """Number of input dimensions ``D_i``."""
        return self.input_indices.size

    @property
    def n_outputs(self) -> int:
        """Number of output dimensions ``D_o``."""
        return self.output_indices.size

    # ------------------------------------------------------------------ queries
    def query(self, x) -> np.ndarray:
        """Conditional mean for one input ``x`` of shape (D_i,); returns shape (D_o,).

        The cheap path for a control loop; raises ParameterError for a non-finite or
        wrongly shaped ``x`` (so a bad measurement never becomes a NaN command).
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_inputs,):
            raise ParameterError("x.shape", x.shape, f"shape ({self.n_inputs},)")
        xc = x - self._inputs.reference
        w = self._inputs.unnormalised_one(xc)  # raises on NaN / inf
        r = w @ self._ab
        total = r[-1]
        r = r[:-1].reshape(self.n_outputs, self.n_inputs + 1)
        return (r[:, :-1] @ xc + r[:, -1]) / total

    def weights(self, X) -> np.ndarray:
        """Input-marginal responsibilities ``h_k(x_n)``, shape (N, K), for X of shape (N, D_i)."""
        return self._inputs.weights(self._check_batch(X))

    def predict(self, X) -> np.ndarray:
        """Conditional means, shape (N, D_o), for X of shape (N, D_i) (or (D_i,) -> (D_o,))."""
        X, single = self._as_batch(X)
        h = self._inputs.weights(X)
        mk = self._component_means(X)
        out = np.einsum("nk,nko->no", h, mk)
        return out[0] if single else out

    def predict_with_covariance(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Conditional means (N, D_o) and moment-matched covariances (N, D_o, D_o)."""
        X, single = self._as_batch(X)
        h = self._inputs.weights(X)
        mk = self._component_means(X)
        mean = np.einsum("nk,nko->no", h, mk)
        second = np.einsum("nk,kab->nab", h, self.conditional_covariances) + np.einsum(
            "nk,nka,nkb->nab", h, mk, mk
        )
        cov = second - mean[:, :, None] * mean[:, None, :]
        cov = 0.5 * (cov + cov.transpose(0, 2, 1))
        return (mean[0], cov[0]) if single else (mean, cov)

    def condition(self, x) -> GaussianMixture:
        """The conditional mixture ``p(outputs | inputs = x)`` for one x of shape (D_i,)."""
        X, _ = self._as_batch(x)
        if X.shape[0] != 1:
            raise ParameterError("x", x, f"one query of shape ({self.n_inputs},)")
        h = self._inputs.weights(X)[0]
        return GaussianMixture(
            h / h.sum(), self._component_means(X)[0], self.conditional_covariances
        )

    def _component_means(self, X: np.ndarray) -> np.ndarray:
        """``m_k(x_n) = A_k x_n + b_k``, shape (N, K, D_o)."""
        xc = X - self._inputs.reference
        return np.einsum("koi,ni->nko", self.regression, xc) + self._b0[None, :, :]

    def _check_batch(self, X) -> np.ndarray:
        return finite_array("X", X, (None, self.n_inputs))

    def _as_batch(self, X) -> tuple[np.ndarray, bool]:
        arr = np.asarray(X, dtype=float) if not isinstance(X, np.ndarray) else X
        if arr.ndim == 1:
            return finite_array("x", arr, (self.n_inputs,))[None, :], True
        return self._check_batch(arr), False

    # ----------------------------------------------------------------------- io
    def save(self, path: str | Path) -> Path:
        """Write the mixture and index lists (kind ``"gmr"``, version 1)."""
        arrays = self.gmm._arrays()
        arrays["input_indices"] = self.input_indices.astype(np.int64)
        arrays["output_indices"] = self.output_indices.astype(np.int64)
        return save_model(path, MODEL_KIND, MODEL_VERSION, arrays, self.gmm._params())

    @classmethod
    def load(cls, path: str | Path) -> GMR:
        """Read a file written by :meth:`save`; raises ModelFileError if corrupt/mismatched."""
        arrays, params, _ = load_model(path, MODEL_KIND, (MODEL_VERSION,))
        for name in ("input_indices", "output_indices"):
            if name not in arrays or not np.issubdtype(arrays[name].dtype, np.integer):
                raise ModelFileError(f"model file {path} lacks integer array {name!r}")
        gmm = GaussianMixture._from_file(path, arrays, params)
        try:
            return cls(gmm, arrays["input_indices"], arrays["output_indices"])
        except ParameterError as exc:
            raise ModelFileError(f"model file {path} has invalid index lists: {exc}") from exc
