"""Stride-to-stride variability of a gait: each gait cycle gets its own period and speed.

Stride ``k`` lasts ``T_k = T (1 + cv_T e_k)`` and is walked at ``v_k = v (1 + cv_v n_k)``, where
``e`` and ``n`` are independent unit-variance AR(1) sequences with correlation ``rho``
(``e_k = rho e_{k-1} + sqrt(1 - rho^2) xi_k``, ``xi`` standard normal): stride intervals of real
gait are persistent rather than white (Hausdorff et al. 1995, J Appl Physiol 78:349-358), and
their coefficients of variation are a few percent in older adults, higher in fallers
(Hausdorff, Rios & Edelberg 2001, Arch Phys Med Rehabil 82:1050-1056). The marginal CVs are
``cv_T`` and ``cv_v`` exactly (factors are clipped to [0.5, 1.5], which never binds at a few %).

:class:`StrideClock` advances the gait phase ``phi`` in [0, 1) through these strides.
"""

from __future__ import annotations

import math

import numpy as np

from ...core.validation import in_range, positive

_CLIP = (0.5, 1.5)


class StrideClock:
    """The gait phase and the current stride's period and speed factor.

    Parameters
    ----------
    period : float
        Mean stride period ``T``, s.
    period_cv, speed_cv : float
        Coefficients of variation of ``T_k`` and of the stride speed factor, in [0, 0.3].
    correlation : float
        AR(1) coefficient ``rho`` in [0, 0.95] of both sequences.
    rng : numpy Generator
    phase : float
        Phase at the start, in [0, 1).
    """

    def __init__(
        self,
        period: float,
        period_cv: float,
        speed_cv: float,
        correlation: float,
        rng: np.random.Generator,
        phase: float = 0.0,
    ):
        self.period = positive("period", period)
        self.period_cv = in_range("period_cv", period_cv, 0.0, 0.3)
        self.speed_cv = in_range("speed_cv", speed_cv, 0.0, 0.3)
        self.rho = in_range("correlation", correlation, 0.0, 0.95)
        self._rng = rng
        self._e = float(rng.standard_normal())
        self._n = float(rng.standard_normal())
        self.phase = in_range("phase", phase, 0.0, 1.0, high_open=True)
        self.cycle = 0
        self._set_stride()

    def _set_stride(self) -> None:
        lo, hi = _CLIP
        self.stride_period = self.period * min(max(1.0 + self.period_cv * self._e, lo), hi)
        self.speed_factor = min(max(1.0 + self.speed_cv * self._n, lo), hi)

    def advance(self, dt: float) -> bool:
        """Advance by ``dt`` s; returns whether a new stride began."""
        self.phase += dt / self.stride_period
        new = False
        while self.phase >= 1.0:
            self.phase -= 1.0
            self.cycle += 1
            r, q = self.rho, math.sqrt(1.0 - self.rho * self.rho)
            self._e = r * self._e + q * float(self._rng.standard_normal())
            self._n = r * self._n + q * float(self._rng.standard_normal())
            self._set_stride()
            new = True
        return new
