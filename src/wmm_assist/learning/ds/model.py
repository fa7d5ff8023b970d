"""A learned linear-parameter-varying dynamical system with a global attractor at its goal.

``f(x) = sum_k gamma_k(x) A_k (x - g)``: velocity (units/s) at position ``x`` (D,), where
``gamma_k`` are the responsibilities of a position GMM (convex weights) and every ``A_k``
satisfies ``A_k^T P + P A_k <= -2 r P`` with ``P`` symmetric positive definite. Then
``V(x) = (x - g)^T P (x - g)`` obeys ``dV/dt = sum_k gamma_k e^T (A_k^T P + P A_k) e <= -2 r V``:
every start converges to ``g`` (exponentially, rate at least ``r``), whatever the weights.

Retargeting (both keep the stability certificate exactly):

- ``velocity(x, goal=g')`` / ``rollout(..., goal=g')``: the field translated by ``g' - g``,
  ``f'(x) = sum_k gamma_k(x - g' + g) A_k (x - g')``;
- :meth:`LpvDs.retargeted` ``(goal, start)``: the field mapped by the similarity ``M = s R``
  taking the demonstrated mean displacement ``g - x0`` to ``goal - start``:
  ``f'(x) = M f(g + M^-1 (x - goal))``, i.e. means ``goal + M (mu_k - g)``, covariances
  ``M Sigma_k M^T``, ``A'_k = R A_k R^T``, ``P' = R P R^T``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ...core.errors import ModelFileError, ParameterError
from ...core.validation import finite_array, positive
from ...io.modelfile import load_model, save_model
from ..mixture.gmm import LOG_2PI, GaussianMixture

__all__ = ["LpvDs", "minimal_rotation"]

MODEL_KIND = "lpv_ds"
MODEL_VERSION = 1


class LpvDs:
    """A stable LPV dynamical system (see the module docstring).

    Parameters
    ----------
    gmm : GaussianMixture over the D position dimensions (the mixing weights).
    A : array (K, D, D), the linear systems (1/s).
    P : array (D, D), the Lyapunov matrix (SPD).
    goal : array (D,), the attractor ``g``.
    start : array (D,), the mean demonstrated start (used by :meth:`retargeted`).
    size : float, the demonstrations' bounding-box diagonal (position units).
    rate : float, the guaranteed rate ``r`` (1/s) of ``A_k^T P + P A_k <= -2 r P``.
    info : dict of JSON-serialisable fit statistics (kept in the file).
    """

    def __init__(self, gmm, A, P, goal, start, size, rate, info=None):
        if not isinstance(gmm, GaussianMixture):
            raise ParameterError("gmm", gmm, "a GaussianMixture over the positions")
        k, d = gmm.n_components, gmm.n_dims
        A = finite_array("A", A, (k, d, d))
        P = finite_array("P", P, (d, d))
        self.goal = finite_array("goal", goal, (d,)).copy()
        self.start = finite_array("start", start, (d,)).copy()
        self.size = positive("size", size)
        self.rate = positive("rate", rate)
        if not np.allclose(P, P.T, rtol=1e-10, atol=1e-14) or np.linalg.eigvalsh(P)[0] <= 0.0:
            raise ParameterError("P", P, "a symmetric positive-definite matrix")
        worst = self.stability_margins(A, P)
        if np.any(worst > -self.rate * (1.0 - 1e-6)):
            raise ParameterError(
                "A", f"margins {worst}", f"A_k^T P + P A_k <= -2 rate P with rate={self.rate}"
            )
        self.gmm, self.A, self.P = gmm, A.copy(), P.copy()
        self.info = dict(info or {})
        for arr in (self.goal, self.start, self.A, self.P):
            arr.setflags(write=False)
        # precomputed weights: y_k = Linv_k (x - x0) - Linv_k (mu_k - x0), stacked over k
        chol = np.linalg.cholesky(gmm.covariances)
        linv = np.linalg.solve(chol, np.broadcast_to(np.eye(d), chol.shape))
        self._ref = gmm.means.mean(axis=0)
        self._whiten = np.ascontiguousarray(linv.reshape(k * d, d))
        self._offset = np.einsum("kij,kj->ki", linv, gmm.means - self._ref).reshape(k * d)
        with np.errstate(divide="ignore"):
            log_pri = np.log(gmm.priors)
        self._log_norm = log_pri - np.sum(np.log(np.diagonal(chol, axis1=1, axis2=2)), axis=1)
        self._log_norm = self._log_norm - 0.5 * d * LOG_2PI
        self._half = np.kron(np.eye(k), np.full((d, 1), -0.5))
        # trailing ones: w @ _a also returns sum(w)
        self._a = np.ascontiguousarray(np.hstack([A.reshape(k, d * d), np.ones((k, 1))]))
        self.n_dims, self.n_components = d, k

    # ------------------------------------------------------------------ checks
    @staticmethod
    def stability_margins(A: np.ndarray, P: np.ndarray) -> np.ndarray:
        """Largest ``lambda`` with ``A_k^T P + P A_k <= 2 lambda P``, per k; shape (K,).

        Negative for every k means a global attractor (the guaranteed rate is ``-max``).
        """
        L = np.linalg.cholesky(P)
        Linv = np.linalg.inv(L)
        Q = A.transpose(0, 2, 1) @ P + P @ A
        return 0.5 * np.linalg.eigvalsh(Linv @ Q @ Linv.T)[:, -1]

    # ----------------------------------------------------------------- queries
    def _goal(self, goal) -> np.ndarray:
        if goal is None:
            return self.goal
        return finite_array("goal", goal, (self.n_dims,))

    def velocity(self, x, goal=None) -> np.ndarray:
        """``f(x)`` (D,) in units/s at position ``x`` (D,); ``goal`` (D,) translates the field.

        Raises ParameterError for a non-finite or wrongly shaped ``x`` or ``goal``.
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_dims,):
            raise ParameterError("x.shape", x.shape, f"shape ({self.n_dims},)")
        if goal is None:
            e = x - self.goal
            xc = x - self._ref
        else:
            e = x - self._goal(goal)
            xc = e + (self.goal - self._ref)
        if not math.isfinite(xc @ xc):
            raise ParameterError("x", x, "a finite position")
        y = self._whiten @ xc - self._offset
        lw = self._log_norm + (y * y) @ self._half
        r = np.exp(lw - lw.max()) @ self._a
        d = self.n_dims
        return (r[:-1].reshape(d, d) @ e) / r[-1]

    def velocities(self, X, goal=None) -> np.ndarray:
        """``f`` at the rows of ``X`` (N, D); shape (N, D)."""
        X = finite_array("X", X, (None, self.n_dims))
        g = self._goal(goal)
        E = X - g
        gam = self.weights(E + self.goal)
        M = np.einsum("nk,kij->nij", gam, self.A)
        return np.einsum("nij,nj->ni", M, E)

    def weights(self, X) -> np.ndarray:
        """Mixing weights ``gamma_k`` (N, K) at the rows of ``X`` (N, D) (model frame)."""
        X = finite_array("X", X, (None, self.n_dims))
        y = ((X - self._ref) @ self._whiten.T - self._offset).reshape(len(X), -1, self.n_dims)
        lw = self._log_norm - 0.5 * np.einsum("nki,nki->nk", y, y)
        w = np.exp(lw - lw.max(axis=1, keepdims=True))
        return w / w.sum(axis=1, keepdims=True)

    def lyapunov(self, X, goal=None) -> np.ndarray:
        """``V = (x - g)^T P (x - g)`` at the rows of ``X`` (N, D) (or one x -> scalar array)."""
        X = np.asarray(X, dtype=float)
        E = X - self._goal(goal)
        return np.einsum("...i,ij,...j->...", E, self.P, E)

    def rollout(self, x0, goal=None, dt: float = 0.01, max_time: float = 60.0, tol=None):
        """Integrate ``x' = f(x)`` from ``x0`` (classical Runge-Kutta, step ``dt`` s).

        Stops when ``|x - goal| <= tol`` (position units; default ``0.01 * size``) or after
        ``max_time`` s. Returns ``(path (n, D) including x0, reached: bool)``.
        """
        x = finite_array("x0", x0, (self.n_dims,)).copy()
        g = self._goal(goal)
        dt = positive("dt", dt)
        max_time = positive("max_time", max_time)
        tol = 0.01 * self.size if tol is None else positive("tol", tol)
        n_max = int(math.ceil(max_time / dt))
        path = [x.copy()]
        f = self.velocity
        reached = bool(np.linalg.norm(x - g) <= tol)
        for _ in range(n_max):
            if reached:
                break
            k1 = f(x, g)
            k2 = f(x + 0.5 * dt * k1, g)
            k3 = f(x + 0.5 * dt * k2, g)
            k4 = f(x + dt * k3, g)
            x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            path.append(x.copy())
            reached = bool(np.linalg.norm(x - g) <= tol)
        return np.asarray(path), reached

    # -------------------------------------------------------------- retargeting
    def retargeted(self, goal, start=None) -> LpvDs:
        """A new model whose attractor is ``goal`` (D,).

        Without ``start``: the field translated. With ``start``: mapped by the similarity that
        takes the demonstrated mean displacement ``goal_0 - start_0`` onto ``goal - start``
        (uniform scale and the minimal rotation; see the module docstring).
        """
        goal = finite_array("goal", goal, (self.n_dims,))
        if start is None:
            M, R = np.eye(self.n_dims), np.eye(self.n_dims)
            new_start = self.start + (goal - self.goal)
        else:
            new_start = finite_array("start", start, (self.n_dims,))
            d0, d1 = self.goal - self.start, goal - new_start
            n0, n1 = np.linalg.norm(d0), np.linalg.norm(d1)
            if not (n0 > 0.0 and n1 > 1e-9 * self.size):
                raise ParameterError("start", start, "a start distinct from goal")
            R = minimal_rotation(d0 / n0, d1 / n1)
            M = (n1 / n0) * R
        s = float(abs(np.linalg.det(M)) ** (1.0 / self.n_dims))
        g = self.gmm
        gmm = GaussianMixture(
            g.priors,
            goal + (g.means - self.goal) @ M.T,
            M @ g.covariances @ M.T,
            reg_covar=g.reg_covar * s * s,
        )
        info = dict(self.info, retargeted=True)
        return LpvDs(
            gmm, R @ self.A @ R.T, R @ self.P @ R.T, goal, new_start, self.size * s, self.rate, info
        )

    # ----------------------------------------------------------------------- io
    def save(self, path: str | Path) -> Path:
        """Write the model (kind ``"lpv_ds"``, version 1) via ``io.modelfile``."""
        arrays = self.gmm._arrays()
        arrays.update(A=self.A, P=self.P, goal=self.goal, start=self.start)
        params = self.gmm._params()
        params.update(size=self.size, rate=self.rate, info=self.info)
        return save_model(path, MODEL_KIND, MODEL_VERSION, arrays, params)

    @classmethod
    def load(cls, path: str | Path) -> LpvDs:
        """Read a file written by :meth:`save`; refuses (ModelFileError) an unstable or corrupt one."""
        arrays, params, _ = load_model(path, MODEL_KIND, (MODEL_VERSION,))
        missing = [n for n in ("A", "P", "goal", "start") if n not in arrays]
        if missing:
            raise ModelFileError(f"model file {path} lacks the arrays {missing}")
        gmm = GaussianMixture._from_file(path, arrays, params)
        try:
            return cls(
                gmm,
                arrays["A"],
                arrays["P"],
                arrays["goal"],
                arrays["start"],
                params.get("size"),
                params.get("rate"),
                params.get("info", {}),
            )
        except ParameterError as exc:
            raise ModelFileError(
                f"model file {path} holds an invalid dynamical system: {exc}"
            ) from exc


def minimal_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation (D, D) taking unit vector ``a`` to unit vector ``b``, acting in their plane only.

    For antiparallel vectors any plane containing ``a`` is used (first coordinate axis least
    aligned with ``a``); in 1-D the antiparallel case is the reflection ``-1``.
    """
    d = a.size
    c = float(np.clip(a @ b, -1.0, 1.0))
    if d == 1:
        return np.array([[1.0 if c > 0 else -1.0]])
    w = b - c * a
    sin = float(np.linalg.norm(w))  # |b - (a.b) a| = sin of the angle for unit vectors
    if sin < 1e-12:
        if c > 0:
            return np.eye(d)
        e = np.eye(d)[int(np.argmin(np.abs(a)))]
        w = e - (e @ a) * a
        c, sin = -1.0, 0.0
    w = w / np.linalg.norm(w)
    s = sin
    return (
        np.eye(d)
        + s * (np.outer(w, a) - np.outer(a, w))
        + (c - 1.0) * (np.outer(a, a) + np.outer(w, w))
    )


def with_min_speed(v: np.ndarray, min_speed: float) -> np.ndarray:
    """``v`` (D,) scaled up to the speed ``min_speed`` (units/s) if it is slower and not zero.

    A positive scaling ``s(x) f(x)`` of a field with ``dV/dt = grad V . f < 0`` keeps
    ``grad V . s f < 0``: the motion still converges to the same attractor, but is never slower
    than ``min_speed`` on the way, so it enters any ball of radius ``d`` around the goal in
    finite time instead of approaching it exponentially (the learned rate ``r`` alone needs
    ``ln(d0 / d) / r``). Used until the target is reached, not at it (``f(goal) = 0`` stays 0).
    """
    speed = math.sqrt(float(v @ v))
    if 0.0 < speed < min_speed:
        return v * (min_speed / speed)
    return v
