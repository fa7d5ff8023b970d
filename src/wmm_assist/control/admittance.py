"""Classical admittance, eq 3: ``x_dot_f(s) / f_h(s) = s / (Lambda s^2 + Upsilon s + Gamma)``.

Each of the ``r`` task axes is an independent second-order system (the matrices are diagonal)::

    Lambda_i a_i + Upsilon_i v_i + Gamma_i p_i = f_i,    p_i' = v_i,    v_i' = a_i,

with output the velocity ``v_i`` (m/s or rad/s) and ``p_i`` the displacement since the last
:meth:`Admittance.reset`. The force is held constant over a control period (zero-order hold), and
the update is the exact solution of the ODE over that period (matrix exponential of the augmented
system), so a sampled step response equals the analytic one to rounding error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from ..core.errors import ParameterError
from ..core.validation import nonnegative, positive

_CACHE_SIZE = 16
_SHARED: dict = {}  # (AdmittanceParams, dt) -> coefficients, see Admittance._coefficients


@dataclass(frozen=True)
class AdmittanceParams:
    """Diagonal inertia, damping and stiffness of eq 3, one entry per task axis.

    Parameters
    ----------
    inertia : sequence of float, shape (r,)
        Lambda diagonal, > 0 (N s^2/m for linear axes, N m s^2/rad for angular axes).
        A diagonal (r, r) matrix is accepted too; off-diagonal entries must be zero.
    damping : sequence of float, shape (r,)
        Upsilon diagonal, > 0 (N s/m or N m s/rad).
    stiffness : sequence of float, shape (r,), optional
        Gamma diagonal, >= 0 (N/m or N m/rad). ``None`` (default) means Gamma = 0: pure
        inertia-damping, the steady velocity under a constant force f is f / Upsilon.
    """

    inertia: tuple[float, ...]
    damping: tuple[float, ...]
    stiffness: tuple[float, ...] | None = None

    def __post_init__(self):
        inertia = _diagonal("inertia", self.inertia, None)
        r = len(inertia)
        damping = _diagonal("damping", self.damping, r)
        if self.stiffness is None:
            stiffness = (0.0,) * r
        else:
            stiffness = _diagonal("stiffness", self.stiffness, r)
        for i in range(r):
            positive(f"inertia[{i}]", inertia[i])
            positive(f"damping[{i}]", damping[i])
            nonnegative(f"stiffness[{i}]", stiffness[i])
        object.__setattr__(self, "inertia", inertia)
        object.__setattr__(self, "damping", damping)
        object.__setattr__(self, "stiffness", stiffness)

    @property
    def n_axes(self) -> int:
        """Number of task axes ``r``."""
        return len(self.inertia)

    @classmethod
    def demonstration(cls) -> AdmittanceParams:
        """Co-manipulation demonstration phase (Sec. 7.3): x, y, z position compliance.

        Lambda = diag(100, 100, 200) N s^2/m, Upsilon = diag(200, 200, 400) N s/m, Gamma = 0.
        """
        return cls(inertia=(100.0, 100.0, 200.0), damping=(200.0, 200.0, 400.0))

    @classmethod
    def walker_learning(cls) -> AdmittanceParams:
        """Walker learning phase (Sec. 7.2): x, y with Lambda = 40 N s^2/m, Upsilon = 80 N s/m."""
        return cls(inertia=(40.0, 40.0), damping=(80.0, 80.0))


def zoh_matrices(params: AdmittanceParams, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of every axis at period ``dt``.

    Returns
    -------
    ad : array, shape (r, 2, 2)
        State transition of ``[p_i, v_i]`` over one period.
    bd : array, shape (r, 2)
        Input vector: ``[p, v]_{k+1} = ad @ [p, v]_k + bd * f_k``.
    """
    dt = positive("dt", dt)
    r = params.n_axes
    ad = np.empty((r, 2, 2))
    bd = np.empty((r, 2))
    for i in range(r):
        lam, ups, gam = params.inertia[i], params.damping[i], params.stiffness[i]
        m = np.array([[0.0, 1.0, 0.0], [-gam / lam, -ups / lam, 1.0 / lam], [0.0, 0.0, 0.0]])
        e = expm(m * dt)
        ad[i] = e[:2, :2]
        bd[i] = e[:2, 2]
    return ad, bd


class Admittance:
    """Stateful eq-3 admittance: force (N or N m) in, velocity (m/s or rad/s) out.

    Parameters
    ----------
    params : AdmittanceParams
        The diagonal Lambda, Upsilon, Gamma.

    Notes
    -----
    The discretisation is computed once per distinct ``dt`` and cached (the last
    ``16`` periods), so :meth:`step` is a few multiply-adds per axis in plain Python.
    """

    def __init__(self, params: AdmittanceParams):
        if not isinstance(params, AdmittanceParams):
            raise ParameterError("params", params, "an AdmittanceParams")
        self.params = params
        self.n_inputs = params.n_axes
        self.n_outputs = params.n_axes
        self._cache: dict[float, list[tuple[float, ...]]] = {}
        self._dt = math.nan
        self._coef: list[tuple[float, ...]] = []
        self.reset()

    def reset(self) -> None:
        """Zero velocity and displacement (the spring origin is where the robot is now)."""
        r = self.n_inputs
        self._p = [0.0] * r
        self._v = [0.0] * r

    @property
    def velocity(self) -> tuple[float, ...]:
        """Current output velocity, shape (r,)."""
        return tuple(self._v)

    @property
    def displacement(self) -> tuple[float, ...]:
        """Integral of the output velocity since :meth:`reset`, shape (r,)."""
        return tuple(self._p)

    def _coefficients(self, dt: float) -> list[tuple[float, ...]]:
        coef = self._cache.get(dt)
        if coef is None:
            if not (dt > 0.0 and math.isfinite(dt)):
                raise ParameterError("dt", dt, "a finite period > 0 s")
            # shared by every admittance with equal parameters (a controller makes new ones
            # at each reset; the matrix exponential is the costly part of a first tick)
            key = (self.params, dt)
            coef = _SHARED.get(key)
            if coef is None:
                coef = self._discretise(dt)
                if len(_SHARED) >= 4 * _CACHE_SIZE:
                    _SHARED.clear()
                _SHARED[key] = coef
            if len(self._cache) >= _CACHE_SIZE:
                self._cache.clear()
            self._cache[dt] = coef
        self._dt = dt
        self._coef = coef
        return coef

    def _discretise(self, dt: float) -> list[tuple[float, ...]]:
        ad, bd = zoh_matrices(self.params, dt)
        return [
            (
                float(ad[i, 0, 0]),
                float(ad[i, 0, 1]),
                float(ad[i, 1, 0]),
                float(ad[i, 1, 1]),
                float(bd[i, 0]),
                float(bd[i, 1]),
            )
            for i in range(self.n_inputs)
        ]

    def step(self, dt: float, force) -> tuple[float, ...]:
        """Advance one control period.

        Parameters
        ----------
        dt : float
            Control period, s (> 0); the force is held over it.
        force : sequence of float, shape (r,)
            Applied force/torque per axis, N or N m, finite.

        Returns
        -------
        tuple of float, shape (r,)
            Velocity at the end of the period, m/s or rad/s.
        """
        coef = self._coef if dt == self._dt else self._coefficients(dt)
        if isinstance(force, np.ndarray):
            force = force.tolist()
        if len(force) != self.n_inputs:
            raise ParameterError("len(force)", len(force), f"{self.n_inputs} components")
        for f in force:
            if not -math.inf < f < math.inf:
                raise ParameterError("force", force, "finite values (no NaN or inf)")
        p, v = self._p, self._v
        for i, (a11, a12, a21, a22, b1, b2) in enumerate(coef):
            f = force[i]
            pi, vi = p[i], v[i]
            p[i] = a11 * pi + a12 * vi + b1 * f
            v[i] = a21 * pi + a22 * vi + b2 * f
        return tuple(v)


def _diagonal(name: str, value, r: int | None) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, value, "a sequence of real numbers") from exc
    if arr.ndim == 2 and arr.shape[0] == arr.shape[1]:
        if np.any(arr - np.diag(np.diag(arr)) != 0.0):
            raise ParameterError(name, value, "a diagonal matrix (zero off-diagonal entries)")
        arr = np.diag(arr)
    if arr.ndim != 1 or arr.size == 0:
        raise ParameterError(f"{name}.shape", arr.shape, "(r,) with r >= 1, or (r, r) diagonal")
    if r is not None and arr.size != r:
        raise ParameterError(f"{name}.shape", arr.shape, f"({r},), as inertia")
    return tuple(float(x) for x in arr)
