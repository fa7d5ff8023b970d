"""The learned walking gait (output of Algorithm 1), saved as a ``"gait-dmp"`` model file."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ...core.errors import ModelFileError, ParameterError
from ...io.modelfile import load_model, save_model
from .dmp import DmpParams, ForcingTerm, phase

KIND = "gait-dmp"
VERSION = 1


@dataclass(frozen=True, eq=False)
class GaitModel:
    """One learned gait: DMP weights plus the gait's period and mean speed.

    Parameters
    ----------
    params : DmpParams
        The DMP the weights belong to.
    weights, centres, widths : array, shape (N,)
        Forcing-term weights (eq 22) and the basis (eq 14) in ``params.basis_space`` units.
    t_demo : float
        Average gait period ``T_demo`` (s); the phase restarts every ``tau T_demo``.
    m_dot_ave : float
        Average gait speed (m/s) over the complete gaits (eq 17).
    periods : array, shape (n_gaits,)
        Period of each gait used (s).
    m_demo : array, shape (P,)
        The averaged gait, position relative to its start (m), sampled on
        ``linspace(0, t_demo, P)``.
    attractor : {"final", "moving"}
        How ``g_demo`` was chosen in eq 20 (see :func:`~wmm_assist.learning.dmp.gait.learn_gait`).
    residual : float
        RMS of ``Phi W - F`` at the fit (same unit as ``f``, m/s^2 when ``tau = 1``).
    """

    params: DmpParams
    weights: np.ndarray
    centres: np.ndarray
    widths: np.ndarray
    t_demo: float
    m_dot_ave: float
    periods: np.ndarray
    m_demo: np.ndarray
    attractor: str = "final"
    residual: float = field(default=0.0)

    def __post_init__(self):
        n = self.params.n_basis
        for name in ("weights", "centres", "widths", "periods", "m_demo"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.ndim != 1 or not np.all(np.isfinite(arr)):
                raise ParameterError(name, arr, "a finite 1-D array")
            object.__setattr__(self, name, arr)
        for name in ("weights", "centres", "widths"):
            if getattr(self, name).shape != (n,):
                raise ParameterError(f"{name}.shape", getattr(self, name).shape, f"({n},)")
        if not np.all(self.widths > 0):
            raise ParameterError("widths", self.widths, "values > 0")
        if not (math.isfinite(self.t_demo) and self.t_demo > 0):
            raise ParameterError("t_demo", self.t_demo, "a finite number > 0")
        if not math.isfinite(self.m_dot_ave):
            raise ParameterError("m_dot_ave", self.m_dot_ave, "a finite number")
        if self.attractor not in ("final", "moving"):
            raise ParameterError("attractor", self.attractor, "'final' or 'moving'")

    @property
    def duration(self) -> float:
        """Gait duration in phase time ``T_demo / tau`` (s)."""
        return self.t_demo / self.params.tau

    def phase(self, s) -> np.ndarray:
        """Phase ``kappa`` at time ``s`` (s) since the gait started, shape like ``s``."""
        return phase(np.asarray(s, dtype=float) / self.params.tau, self.params, self.duration)

    @cached_property
    def forcing_term(self) -> ForcingTerm:
        """The learned forcing term (eq 13) as a :class:`~.dmp.ForcingTerm`, weights (N,)."""
        return ForcingTerm(self.params, self.duration, self.centres, self.widths, self.weights)

    def forcing(self, s) -> np.ndarray:
        """Learned forcing term ``f`` (eq 13) at times ``s`` (s) since the gait start, shape (P,)."""
        return self.forcing_term(s)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GaitModel):
            return NotImplemented
        return (
            self.params == other.params
            and self.t_demo == other.t_demo
            and self.m_dot_ave == other.m_dot_ave
            and self.attractor == other.attractor
            and self.residual == other.residual
            and all(
                np.array_equal(getattr(self, k), getattr(other, k))
                for k in ("weights", "centres", "widths", "periods", "m_demo")
            )
        )

    def save(self, path: str | Path) -> Path:
        """Write the model as a ``"gait-dmp"`` model file; returns the path written."""
        arrays = {
            k: getattr(self, k) for k in ("weights", "centres", "widths", "periods", "m_demo")
        }
        params = {
            "dmp": self.params.to_dict(),
            "t_demo": self.t_demo,
            "m_dot_ave": self.m_dot_ave,
            "attractor": self.attractor,
            "residual": self.residual,
        }
        return save_model(path, KIND, VERSION, arrays, params)

    @classmethod
    def load(cls, path: str | Path) -> GaitModel:
        """Read a model written by :meth:`save`; refuses corrupt or mismatched files."""
        arrays, params, _ = load_model(path, KIND, (VERSION,))
        try:
            return cls(
                params=DmpParams.from_dict(params["dmp"]),
                weights=arrays["weights"],
                centres=arrays["centres"],
                widths=arrays["widths"],
                t_demo=float(params["t_demo"]),
                m_dot_ave=float(params["m_dot_ave"]),
                periods=arrays["periods"],
                m_demo=arrays["m_demo"],
                attractor=str(params["attractor"]),
                residual=float(params["residual"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"model file {path} is not a valid gait model: {exc}") from exc
