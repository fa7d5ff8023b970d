"""Virtual-spring model of the demonstrator's impedance (paper eqs 25-26).

Each Gaussian ``k`` of the GMM of a lifting or lowering step carries a virtual spring of stiffness
``K_k`` (N/m) pulling the end-effector towards the positional part of its mean ``mu_k^x`` (m):

- eq 25: ``f(x) = sum_k w_k(x) K_k (mu_k^x - x)``;
- eq 26: ``K = (Phi^T Phi)^-1 Phi^T F`` with rows ``phi_n = [w_{n,k} (mu_k^x - x_n)]_k``.

In the paper the position is the vertical coordinate z (``D_x = 1``) and the force the
demonstrator's vertical force (N). A position of ``D_x > 1`` dimensions is supported with one
isotropic stiffness per Gaussian (each axis of each sample is one row of Phi) and a force of the
same dimension.

The weights ``w_k(x)`` are always the responsibilities of the **position-marginal** mixture in
reproduction (only the position is measured then). For fitting, ``fit_weights="position"``
(default) uses the same position-marginal weights, so the least-squares problem minimises exactly
the error of the force the model will reproduce; ``fit_weights="full"`` uses eq 24 on the full
data point as the paper literally writes it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...core.errors import LearningError, ModelFileError, ParameterError
from ...core.validation import finite_array, nonnegative, positive
from ...io.modelfile import load_model, save_model
from .gaussian_mixture import GaussianMixture, _check_indices
from .gmr import MarginalWeights

__all__ = ["StiffnessParams", "VirtualSpringModel", "fit_stiffness", "spring_features"]

MODEL_KIND = "virtual_spring"
MODEL_VERSION = 1
_FIT_WEIGHTS = ("position", "full")


@dataclass(frozen=True)
class StiffnessParams:
    """Settings of the least-squares stiffness fit (eq 26).

    Attributes
    ----------
    ridge : float
        Tikhonov term ``lambda`` (m^2): ``K = (Phi^T Phi + lambda I)^-1 Phi^T F``. ``0`` is the
        paper's plain least squares, which refuses a rank-deficient ``Phi``.
    fit_weights : str
        ``"position"`` (responsibilities of the position-marginal GMM, as in reproduction) or
        ``"full"`` (eq 24 on the full data point, the paper's literal reading).
    rank_tol : float
        With ``ridge = 0``, ``Phi`` is rank deficient when its smallest singular value is below
        ``rank_tol`` times its largest.
    """

    ridge: float = 0.0
    fit_weights: str = "position"
    rank_tol: float = 1e-10

    def __post_init__(self):
        nonnegative("ridge", self.ridge)
        if self.fit_weights not in _FIT_WEIGHTS:
            raise ParameterError("fit_weights", self.fit_weights, f"one of {list(_FIT_WEIGHTS)}")
        positive("rank_tol", self.rank_tol)


@dataclass(frozen=True, eq=False)
class VirtualSpringModel:
    """Frozen virtual-spring model: a position-marginal GMM plus one stiffness per Gaussian.

    Attributes
    ----------
    gmm : GaussianMixture
        Mixture over the ``D_x`` position dimensions (m).
    stiffness : array, shape (K,)
        ``K_k`` in N/m.
    ridge : float
        The ``lambda`` used in fitting (m^2; 0 = plain least squares).
    fit_weights : str
        Which responsibilities were used in fitting (``"position"`` or ``"full"``).
    residual_rms : float
        RMS of the training residual ``F - Phi K`` (N).
    """

    gmm: GaussianMixture
    stiffness: np.ndarray
    ridge: float = 0.0
    fit_weights: str = "position"
    residual_rms: float = math.nan

    def __post_init__(self):
        if not isinstance(self.gmm, GaussianMixture):
            raise ParameterError("gmm", self.gmm, "a GaussianMixture over the position")
        k = finite_array("stiffness", self.stiffness, (self.gmm.n_components,)).copy()
        k.setflags(write=False)
        object.__setattr__(self, "stiffness", k)
        nonnegative("ridge", self.ridge)
        if self.fit_weights not in _FIT_WEIGHTS:
            raise ParameterError("fit_weights", self.fit_weights, f"one of {list(_FIT_WEIGHTS)}")
        w = MarginalWeights(self.gmm, np.arange(self.gmm.n_dims))
        object.__setattr__(self, "_weights", w)
        object.__setattr__(self, "_centres", self.gmm.means - w.reference)  # mu_k - x0, (K, Dx)
        object.__setattr__(self, "_ks", k)
        # w @ _sums = [sum_k w_k K_k (mu_k - x0), sum_k w_k K_k, sum_k w_k] in one product
        sums = np.column_stack([k[:, None] * self._centres, k, np.ones_like(k)])
        object.__setattr__(self, "_sums", sums)

    @property
    def n_dims(self) -> int:
        """Position dimension ``D_x``."""
        return self.gmm.n_dims

    def force(self, x) -> np.ndarray:
        """Eq 25 for one position ``x`` (m), shape (D_x,); returns the force (N), shape (D_x,).

        Raises ParameterError for a wrongly shaped or non-finite x (never returns NaN).
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_dims,):
            raise ParameterError("x.shape", x.shape, f"shape ({self.n_dims},)")
        xc = x - self._weights.reference
        w = self._weights.unnormalised_one(xc)  # raises on NaN / inf
        r = w @ self._sums
        d = self.gmm.n_dims
        return (r[:d] - r[d] * xc) / r[d + 1]

    def predict(self, X) -> np.ndarray:
        """Eq 25 for positions X (m), shape (N, D_x); returns forces (N), shape (N, D_x)."""
        X = finite_array("X", X, (None, self.n_dims))
        w = self._weights.weights(X)  # (N, K)
        wk = w * self._ks
        xc = X - self._weights.reference
        return wk @ self._centres - wk.sum(axis=1, keepdims=True) * xc

    def save(self, path: str | Path) -> Path:
        """Write the model (kind ``"virtual_spring"``, version 1)."""
        arrays = self.gmm._arrays()
        arrays["stiffness"] = self.stiffness
        params = self.gmm._params()
        params.update(
            ridge=float(self.ridge),
            fit_weights=self.fit_weights,
            residual_rms=float(self.residual_rms),
        )
        return save_model(path, MODEL_KIND, MODEL_VERSION, arrays, params)

    @classmethod
    def load(cls, path: str | Path) -> VirtualSpringModel:
        """Read a file written by :meth:`save`; raises ModelFileError if corrupt/mismatched."""
        arrays, params, _ = load_model(path, MODEL_KIND, (MODEL_VERSION,))
        gmm = GaussianMixture._from_file(path, arrays, params)
        if "stiffness" not in arrays:
            raise ModelFileError(f"model file {path} lacks the array 'stiffness'")
        try:
            return cls(
                gmm,
                arrays["stiffness"],
                ridge=params.get("ridge", 0.0),
                fit_weights=params.get("fit_weights", "position"),
                residual_rms=params.get("residual_rms", math.nan),
            )
        except ParameterError as exc:
            raise ModelFileError(f"model file {path} holds an invalid model: {exc}") from exc


def spring_features(weights: np.ndarray, centres: np.ndarray, X: np.ndarray) -> np.ndarray:
    """The observation matrix ``Phi`` of eq 26.

    Parameters
    ----------
    weights : array, shape (N, K)
        Responsibilities ``w_{n,k}``.
    centres : array, shape (K, D_x)
        Positional means ``mu_k^x`` (m).
    X : array, shape (N, D_x)
        Positions ``x_n`` (m).

    Returns
    -------
    Phi : array, shape (N * D_x, K)
        Row ``n * D_x + d`` holds ``w_{n,k} (mu_{k,d} - x_{n,d})`` (m).
    """
    n, k = weights.shape
    diff = centres[None, :, :] - X[:, None, :]  # (N, K, Dx)
    phi = weights[:, :, None] * diff
    return phi.transpose(0, 2, 1).reshape(n * X.shape[1], k)


def fit_stiffness(
    gmm: GaussianMixture,
    data,
    position_indices,
    forces,
    params: StiffnessParams = StiffnessParams(),
) -> VirtualSpringModel:
    """Least-squares stiffness per Gaussian (eq 26) from demonstrations.

    Parameters
    ----------
    gmm : GaussianMixture
        Mixture fitted to the step's data points (D dimensions).
    data : array, shape (N, D)
        The data points the mixture encodes (same column order).
    position_indices : sequence of int
        Columns of ``data`` holding the position ``x`` (m), ``D_x`` of them (``[z]`` in the paper).
    forces : array, shape (N,) or (N, D_x)
        Demonstrator force ``f_s`` (N) at each sample, along the position axes.
    params : StiffnessParams

    Returns
    -------
    VirtualSpringModel
        Using the position-marginal mixture for reproduction.

    Raises
    ------
    LearningError
        ``Phi`` is rank deficient (a Gaussian with no support, duplicate or constant positions)
        and ``params.ridge = 0``.
    """
    if not isinstance(gmm, GaussianMixture):
        raise ParameterError("gmm", gmm, "a GaussianMixture")
    if not isinstance(params, StiffnessParams):
        raise ParameterError("params", params, "a StiffnessParams")
    data = finite_array("data", data, (None, gmm.n_dims))
    n = data.shape[0]
    idx = _check_indices("position_indices", position_indices, gmm.n_dims)
    dx = idx.size
    f = finite_array("forces", forces)
    if f.ndim == 1 and dx == 1:
        f = f[:, None]
    if f.shape != (n, dx):
        raise ParameterError("forces.shape", f.shape, f"({n},) or ({n}, {dx})")
    X = data[:, idx]
    pos_gmm = gmm.marginal(idx)
    if params.fit_weights == "position":
        w = pos_gmm.responsibilities(X)
    else:
        w = gmm.responsibilities(data)
    phi = spring_features(w, pos_gmm.means, X)
    target = f.reshape(-1)
    u, s, vt = np.linalg.svd(phi, full_matrices=False)
    lam = params.ridge
    if lam == 0.0 and (s.size == 0 or s[-1] <= params.rank_tol * s[0]):
        support = np.linalg.norm(phi, axis=0)
        weak = np.flatnonzero(support <= params.rank_tol * max(support.max(), 1e-300))
        detail = (
            f"Gaussian(s) {weak.tolist()} have no support in the data"
            if weak.size
            else "the columns of Phi are linearly dependent (duplicate or constant positions)"
        )
        raise LearningError(
            f"stiffness least squares is rank deficient (singular values {s[-1]:.3g} / "
            f"{s[0]:.3g}): {detail}; use fewer components or StiffnessParams(ridge > 0)"
        )
    # K = V diag(s / (s^2 + lambda)) U^T F: eq 26 when lambda = 0, ridge regression otherwise
    stiffness = vt.T @ ((s / (s * s + lam)) * (u.T @ target))
    residual = target - phi @ stiffness
    return VirtualSpringModel(
        pos_gmm,
        stiffness,
        ridge=lam,
        fit_weights=params.fit_weights,
        residual_rms=float(np.sqrt(np.mean(residual * residual))),
    )
