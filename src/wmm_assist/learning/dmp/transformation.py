"""The DMP's transformation system (paper eqs 10-11) and its integrator.

``tau n_dot = alpha_n (beta_n (g - m) - n) + f`` (eq 10), ``tau m_dot = n`` (eq 11): position
``m`` (m), scaled velocity ``n`` (m), attractor ``g`` (m), forcing term ``f`` (m, per unit of phase
time squared), ``tau`` the temporal scaling.

One step of length ``h`` (s) is a backward Euler step with ``g`` and ``f`` held at the values
given: with ``c = h / tau``, ``n' = n + c (alpha_n (beta_n (g - m') - n') + f)`` and
``m' = m + c n'``. Being linear it is solved in closed form, position first (the velocity
eliminated), then the velocity (:meth:`TransformationSystem.velocity`). The step is
unconditionally stable (any tick, any gains) and a state at rest at ``g`` with ``f = 0`` stays
exactly there.

:meth:`Dmp.rollout <wmm_assist.learning.dmp.dmp.Dmp.rollout>` and the cooperative DMP (eqs
15-16, with a speed limit) integrate with :meth:`TransformationSystem.step`; when the barrier
``A`` acts the cooperative DMP replaces the position solve by its own and keeps
:meth:`TransformationSystem.velocity` with the ``A`` terms added. The arguments may be floats (one
dimension: the control tick) or arrays of shape (D,).
"""

from __future__ import annotations

from ...core.validation import positive

__all__ = ["TransformationSystem"]


class TransformationSystem:
    """Eqs 10-11 with fixed gains, advanced by backward Euler steps.

    Parameters
    ----------
    tau : float
        Temporal scaling (s/s), > 0.
    alpha_n, beta_n : float
        Gains of eq 10 (1/s when ``tau = 1``), > 0.

    Attributes
    ----------
    ab : float
        ``alpha_n beta_n``, the spring constant of eq 10.
    """

    __slots__ = ("tau", "alpha_n", "beta_n", "ab")

    def __init__(self, tau: float, alpha_n: float, beta_n: float):
        self.tau = positive("tau", tau)
        self.alpha_n = positive("alpha_n", alpha_n)
        self.beta_n = positive("beta_n", beta_n)
        self.ab = self.alpha_n * self.beta_n

    def coefficients(self, h: float) -> tuple[float, float]:
        """``(c, den)`` of a step of ``h`` seconds: ``c = h / tau``, ``den = 1 + c alpha_n``
        (those :meth:`step` uses)."""
        c = h / self.tau
        return c, 1.0 + c * self.alpha_n

    def velocity(self, c, den, n, g, m_new, f):
        """``n'`` of the step given the new position ``m_new``: ``(n + c (ab (g - m') + f)) / den``.

        Also the velocity update of eq 15 with the barrier, ``f`` then carrying the ``A`` term.
        """
        return (n + c * (self.ab * (g - m_new) + f)) / den

    def step(self, h: float, m, n, g, f, v_max: float | None = None):
        """One backward Euler step of ``h`` seconds; returns ``(m', n')``.

        The position is solved first, ``m' = (m + c (n + c (ab g + f)) / den) /
        (1 + c^2 ab / den)``, then the velocity by :meth:`velocity`. With ``v_max`` (m/s, float
        states only) the position change is limited to ``h v_max`` before the velocity is
        solved, so the state stays consistent with the limited motion.
        """
        c = h / self.tau
        den = 1.0 + c * self.alpha_n
        ab = self.ab
        m_new = (m + c * (n + c * (ab * g + f)) / den) / (1.0 + c * c * ab / den)
        if v_max is not None:
            v = (m_new - m) / h
            if v > v_max or v < -v_max:
                m_new = m + h * (v_max if v > 0 else -v_max)
        return m_new, self.velocity(c, den, n, g, m_new, f)
