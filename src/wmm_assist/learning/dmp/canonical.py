"""Canonical systems of the DMP: the phase ``kappa`` and its rate (paper eqs 12 and 19).

Both run in phase time ``r = s / tau`` (s), ``s`` the time since the primitive started, and start
at ``kappa(0) = 1`` (the paper's initial condition). ``rate(r)`` is ``d kappa / d r``, i.e. the
left-hand side ``tau kappa_dot`` of eqs 12 and 19.

- :class:`ExponentialPhase`, eq 12: ``tau kappa_dot = -alpha_kappa kappa``, so
  ``kappa = exp(-alpha_kappa r)``.
- :class:`SigmoidPhase`, eq 19 (the paper's choice): ``kappa = c / (1 + exp(a (r - T)))`` with
  ``a = alpha_kappa / delta_t`` (1/s), ``T`` the demonstration's duration in phase time and
  ``c = 1 + exp(-a T)`` so that ``kappa(0) = 1``. Its rate is the logistic equation
  ``tau kappa_dot = -a kappa (1 - kappa / c)``, which is ``c / delta_t`` times the printed
  right-hand side of eq 19 (eq 19 is written per sample of length ``delta_t``; the reading is
  in docs/equations.md). ``kappa`` stays near 1 for most of the demonstration, is about 1/2 at
  ``T`` and falls to 0 after it.

Each object evaluates arrays (``kappa``, ``rate``, NumPy) and single floats (``at``, plain
``math``, the per-tick path of the cooperative DMP); the two agree to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import positive

__all__ = ["PHASES", "ExponentialPhase", "SigmoidPhase", "canonical_system"]

PHASES = ("sigmoid", "exponential")
# largest exponent used in the sigmoid: far past T kappa -> 0 (about 1e-304), never overflow
_EXP_CAP = 700.0


@dataclass(frozen=True)
class ExponentialPhase:
    """Eq 12: ``kappa(r) = exp(-alpha_kappa r)``, ``r`` in s of phase time.

    Parameters
    ----------
    alpha_kappa : float
        Decay constant (1/s of phase time), > 0.
    """

    alpha_kappa: float

    kind = "exponential"

    def __post_init__(self):
        positive("alpha_kappa", self.alpha_kappa)

    def kappa(self, r) -> np.ndarray:
        """Phase at phase times ``r`` (s), shape like ``r``."""
        return np.exp(-self.alpha_kappa * np.asarray(r, dtype=float))

    def rate(self, r) -> np.ndarray:
        """``d kappa / d r = tau kappa_dot = -alpha_kappa kappa`` (1/s), shape like ``r``."""
        return -self.alpha_kappa * self.kappa(r)

    def at(self, r: float) -> float:
        """``kappa(r)`` for one phase time ``r`` (s), as a float."""
        return math.exp(-self.alpha_kappa * r)


@dataclass(frozen=True)
class SigmoidPhase:
    """Eq 19: ``kappa(r) = c / (1 + exp(a (r - T)))``, ``a = alpha_kappa / delta_t``.

    Parameters
    ----------
    alpha_kappa : float
        Decay constant of eq 19, > 0.
    delta_t : float
        Sampling time of eq 19 (s), > 0; the slope is ``a = alpha_kappa / delta_t`` (1/s).
    duration : float
        Demonstration duration ``T`` in phase time (s), > 0: the sigmoid's centre.
    """

    alpha_kappa: float
    delta_t: float
    duration: float
    slope: float = field(init=False, repr=False)
    norm: float = field(init=False, repr=False)

    kind = "sigmoid"

    def __post_init__(self):
        for name in ("alpha_kappa", "delta_t", "duration"):
            positive(name, getattr(self, name))
        a = self.alpha_kappa / self.delta_t
        object.__setattr__(self, "slope", a)
        # c = 1 + exp(-a T): the normalisation that gives kappa(0) = 1
        object.__setattr__(self, "norm", 1.0 + math.exp(-a * self.duration))

    def kappa(self, r) -> np.ndarray:
        """Phase at phase times ``r`` (s), shape like ``r``; ``kappa(0) = 1``."""
        return self.norm / (1.0 + self._exp(r))

    def rate(self, r) -> np.ndarray:
        """``d kappa / d r = tau kappa_dot = -a kappa (1 - kappa / c)`` (1/s), shape like ``r``."""
        e = self._exp(r)
        # 1 - kappa / c = e / (1 + e), written so that it keeps its digits near r = 0
        return -self.slope * (self.norm / (1.0 + e)) * (e / (1.0 + e))

    def _exp(self, r) -> np.ndarray:
        r = np.asarray(r, dtype=float)
        return np.exp(np.minimum(self.slope * (r - self.duration), _EXP_CAP))

    def at(self, r: float) -> float:
        """``kappa(r)`` for one phase time ``r`` (s), as a float."""
        u = self.slope * (r - self.duration)
        return self.norm / (1.0 + math.exp(u if u < _EXP_CAP else _EXP_CAP))


def canonical_system(
    kind: str, alpha_kappa: float, delta_t: float, duration: float
) -> ExponentialPhase | SigmoidPhase:
    """The canonical system ``kind`` (one of :data:`PHASES`): eq 19 (``"sigmoid"``) or eq 12.

    ``delta_t`` and ``duration`` (s) are used by the sigmoid only.
    """
    if kind == "sigmoid":
        return SigmoidPhase(alpha_kappa, delta_t, duration)
    if kind == "exponential":
        return ExponentialPhase(alpha_kappa)
    raise ParameterError("phase", kind, f"one of {list(PHASES)}")
