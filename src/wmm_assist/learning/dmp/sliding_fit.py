"""Sliding-window least squares of a signal on a slow trend plus one harmonic, O(1) per sample.

The gait phase synchronisation of the cooperative DMP (:mod:`.phase_sync`) fits the
push ``f`` over the last gait period by

    f(t) ~ c0 + c1 tau + c2 tau^2 + A cos(a) + B sin(a),

with ``tau`` the sample time relative to the newest sample (s) and ``a`` the gait angle of the
DMP clock (rad), each sample weighted by its time step. :class:`SlidingHarmonicFit` keeps the
weighted sums of the normal equations and updates them per sample (re-basing the time powers as
the window's origin moves, subtracting the samples that leave), so one update costs the same at
100 Hz and at 1 kHz. :func:`batch_fit` is the same fit from scratch (the definition; tests hold
the two equal).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

__all__ = ["SlidingHarmonicFit", "batch_fit"]


def batch_fit(dt, clock, f, a) -> np.ndarray:
    """Coefficients ``(c0, c1, c2, A, B)`` of the fit over all samples given (arrays (n,)).

    The trend is in ``tau = clock - clock[-1]`` (s); weights ``dt`` (s).
    """
    dt, clock, f, a = (np.asarray(v, dtype=float) for v in (dt, clock, f, a))
    tau = clock - clock[-1]
    reg = np.column_stack((np.ones_like(tau), tau, tau * tau, np.cos(a), np.sin(a)))
    sw = np.sqrt(dt)
    coef, *_ = np.linalg.lstsq(reg * sw[:, None], f * sw, rcond=None)
    return coef


class SlidingHarmonicFit:
    """The fit of :func:`batch_fit` over a sliding window of ``span`` seconds.

    ``add(dt, f, a)`` appends a sample ``dt`` seconds after the previous one and drops the
    oldest samples while the rest still cover ``span``; ``full`` tells whether the window is
    covered; ``coef()`` returns ``(c0, c1, c2, A, B)`` or None when the normal equations are
    singular or not finite.
    """

    def __init__(self, span: float):
        if not (math.isfinite(span) and span > 0.0):
            from ...core.errors import ParameterError

            raise ParameterError("span", span, "a finite window length > 0 s")
        self.span = float(span)
        self.clear()

    def clear(self) -> None:
        self._buf: deque[tuple[float, float, float, float, float]] = deque()
        self.covered = 0.0  # s of samples in the window
        self._clock = 0.0
        # weighted sums over the window, time powers relative to the newest sample:
        # p1[k] = sum w tau^k (k = 0..4); pc, ps, pf[k] = sum w tau^k {cos, sin, f} (k = 0..2)
        self._p1 = [0.0] * 5
        self._pc = [0.0] * 3
        self._ps = [0.0] * 3
        self._pf = [0.0] * 3
        self._cc = self._ss = self._cs = self._cf = self._sf = 0.0

    @property
    def full(self) -> bool:
        return self.covered >= self.span - 1e-9

    def add(self, dt: float, f: float, a: float) -> None:
        """One sample: time step ``dt`` (s, > 0), value ``f``, gait angle ``a`` (rad)."""
        self._rebase(dt)
        self._clock += dt
        c, s = math.cos(a), math.sin(a)
        self._buf.append((dt, self._clock, f, c, s))
        self.covered += dt
        self._accumulate(dt, 0.0, f, c, s, 1.0)
        buf = self._buf
        while len(buf) > 1 and self.covered - buf[0][0] >= self.span - 1e-9:
            w, clk, fo, co, so = buf.popleft()
            self.covered -= w
            self._accumulate(w, clk - self._clock, fo, co, so, -1.0)

    def coef(self) -> np.ndarray | None:
        """``(c0, c1, c2, A, B)`` of the current window (None if it cannot be solved)."""
        # scale tau by the window length so that the 5 x 5 system is well conditioned
        h = max(self._clock - self._buf[0][1], 1e-9) if self._buf else 1.0
        p1 = [v / h**k for k, v in enumerate(self._p1)]
        pc = [v / h**k for k, v in enumerate(self._pc)]
        ps = [v / h**k for k, v in enumerate(self._ps)]
        pf = [v / h**k for k, v in enumerate(self._pf)]
        gram = np.array(
            [
                [p1[0], p1[1], p1[2], pc[0], ps[0]],
                [p1[1], p1[2], p1[3], pc[1], ps[1]],
                [p1[2], p1[3], p1[4], pc[2], ps[2]],
                [pc[0], pc[1], pc[2], self._cc, self._cs],
                [ps[0], ps[1], ps[2], self._cs, self._ss],
            ]
        )
        rhs = np.array([pf[0], pf[1], pf[2], self._cf, self._sf])
        try:
            x = np.linalg.solve(gram, rhs)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(x)):
            return None
        x[1] /= h
        x[2] /= h * h
        return x

    def harmonic(self) -> tuple[float, float] | None:
        """``(A, B)`` alone, as in :meth:`coef`, by the Schur complement of the trend block
        (plain floats, no arrays: the per-tick path of the phase synchronisation)."""
        if not self._buf:
            return None
        h = max(self._clock - self._buf[0][1], 1e-9)
        h2 = h * h
        a0, a1, a2, a3, a4 = self._p1
        a1, a2, a3, a4 = a1 / h, a2 / h2, a3 / (h2 * h), a4 / (h2 * h2)
        c0, c1, c2 = self._pc[0], self._pc[1] / h, self._pc[2] / h2
        s0, s1, s2 = self._ps[0], self._ps[1] / h, self._ps[2] / h2
        f0, f1, f2 = self._pf[0], self._pf[1] / h, self._pf[2] / h2
        # P = [[a0, a1, a2], [a1, a2, a3], [a2, a3, a4]] (symmetric): adjugate and determinant
        k00 = a2 * a4 - a3 * a3
        k01 = a2 * a3 - a1 * a4
        k02 = a1 * a3 - a2 * a2
        k11 = a0 * a4 - a2 * a2
        k12 = a1 * a2 - a0 * a3
        k22 = a0 * a2 - a1 * a1
        det = a0 * k00 + a1 * k01 + a2 * k02
        if not (math.isfinite(det) and det > 1e-12 * (a0 * a2 * a4 + 1e-300)):
            return None

        def p_inv(x0, x1, x2):
            return (
                (k00 * x0 + k01 * x1 + k02 * x2) / det,
                (k01 * x0 + k11 * x1 + k12 * x2) / det,
                (k02 * x0 + k12 * x1 + k22 * x2) / det,
            )

        uc, us, uf = p_inv(c0, c1, c2), p_inv(s0, s1, s2), p_inv(f0, f1, f2)
        # Schur complement S = T - Q^T P^-1 Q and its right-hand side r_t - Q^T P^-1 r_p
        scc = self._cc - (c0 * uc[0] + c1 * uc[1] + c2 * uc[2])
        sss = self._ss - (s0 * us[0] + s1 * us[1] + s2 * us[2])
        scs = self._cs - (c0 * us[0] + c1 * us[1] + c2 * us[2])
        rc = self._cf - (c0 * uf[0] + c1 * uf[1] + c2 * uf[2])
        rs = self._sf - (s0 * uf[0] + s1 * uf[1] + s2 * uf[2])
        d2 = scc * sss - scs * scs
        if not (math.isfinite(d2) and d2 > 1e-12 * (scc * sss + 1e-300)):
            return None
        amp_c = (sss * rc - scs * rs) / d2
        amp_s = (scc * rs - scs * rc) / d2
        if not (math.isfinite(amp_c) and math.isfinite(amp_s)):
            return None
        return amp_c, amp_s

    # -- internals -------------------------------------------------------------------------
    def _accumulate(self, w, tau, f, c, s, sign) -> None:
        ws = sign * w
        t2 = tau * tau
        pw = (1.0, tau, t2, t2 * tau, t2 * t2)
        p1, pc, ps, pf = self._p1, self._pc, self._ps, self._pf
        # the loops over k = 0..4 and 0..2 written out (the same operations in the same order)
        q0, q1, q2 = ws * pw[0], ws * pw[1], ws * pw[2]
        p1[0] += q0
        p1[1] += q1
        p1[2] += q2
        p1[3] += ws * pw[3]
        p1[4] += ws * pw[4]
        pc[0] += q0 * c
        ps[0] += q0 * s
        pf[0] += q0 * f
        pc[1] += q1 * c
        ps[1] += q1 * s
        pf[1] += q1 * f
        pc[2] += q2 * c
        ps[2] += q2 * s
        pf[2] += q2 * f
        self._cc += ws * c * c
        self._ss += ws * s * s
        self._cs += ws * c * s
        self._cf += ws * c * f
        self._sf += ws * s * f

    def _rebase(self, d: float) -> None:
        """Move the time origin ``d`` seconds later: every tau becomes tau - d."""
        if d == 0.0 or not self._buf:
            return
        m = -d
        m2, m3, m4 = m * m, m * m * m, m * m * m * m
        q0, q1, q2, q3, q4 = self._p1
        self._p1 = [
            q0,
            q1 + m * q0,
            q2 + 2 * m * q1 + m2 * q0,
            q3 + 3 * m * q2 + 3 * m2 * q1 + m3 * q0,
            q4 + 4 * m * q3 + 6 * m2 * q2 + 4 * m3 * q1 + m4 * q0,
        ]
        for p in (self._pc, self._ps, self._pf):
            r0, r1, r2 = p
            p[1] = r1 + m * r0
            p[2] = r2 + 2 * m * r1 + m2 * r0
