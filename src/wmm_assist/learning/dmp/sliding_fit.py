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
        # weighted sums over the window, time powers relative to the newest sample, in one
        # tuple: sum w tau^k (k = 0..4); sum w tau^k {cos, sin, f} (k = 0..2 each); and
        # sum w {cos cos, sin sin, cos sin, cos f, sin f}
        self._sums = (0.0,) * 19

    @property
    def full(self) -> bool:
        return self.covered >= self.span - 1e-9

    def add(self, dt: float, f: float, a: float) -> None:
        """One sample: time step ``dt`` (s, > 0), value ``f``, gait angle ``a`` (rad)."""
        buf = self._buf
        sums = self._sums
        if dt != 0.0 and buf:
            sums = _rebased(sums, dt)
        self._clock = clock = self._clock + dt
        c, s = math.cos(a), math.sin(a)
        buf.append((dt, clock, f, c, s))
        covered = self.covered + dt
        sums = _accumulated(sums, dt, 0.0, f, c, s, 1.0)
        span = self.span - 1e-9
        while len(buf) > 1 and covered - buf[0][0] >= span:
            w, clk, fo, co, so = buf.popleft()
            covered -= w
            sums = _accumulated(sums, w, clk - clock, fo, co, so, -1.0)
        self.covered = covered
        self._sums = sums

    def coef(self) -> np.ndarray | None:
        """``(c0, c1, c2, A, B)`` of the current window (None if it cannot be solved)."""
        # scale tau by the window length so that the 5 x 5 system is well conditioned
        h = max(self._clock - self._buf[0][1], 1e-9) if self._buf else 1.0
        sums = self._sums
        p1 = [v / h**k for k, v in enumerate(sums[0:5])]
        pc = [v / h**k for k, v in enumerate(sums[5:8])]
        ps = [v / h**k for k, v in enumerate(sums[8:11])]
        pf = [v / h**k for k, v in enumerate(sums[11:14])]
        cc, ss, cs, cf, sf = sums[14:]
        gram = np.array(
            [
                [p1[0], p1[1], p1[2], pc[0], ps[0]],
                [p1[1], p1[2], p1[3], pc[1], ps[1]],
                [p1[2], p1[3], p1[4], pc[2], ps[2]],
                [pc[0], pc[1], pc[2], cc, cs],
                [ps[0], ps[1], ps[2], cs, ss],
            ]
        )
        rhs = np.array([pf[0], pf[1], pf[2], cf, sf])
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
        a0, a1, a2, a3, a4, c0, c1, c2, s0, s1, s2, f0, f1, f2, cc, ss, cs, cf, sf = self._sums
        a1, a2, a3, a4 = a1 / h, a2 / h2, a3 / (h2 * h), a4 / (h2 * h2)
        c1, c2 = c1 / h, c2 / h2
        s1, s2 = s1 / h, s2 / h2
        f1, f2 = f1 / h, f2 / h2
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
        # u = P^-1 x for x = (c0, c1, c2), (s0, s1, s2), (f0, f1, f2)
        uc0 = (k00 * c0 + k01 * c1 + k02 * c2) / det
        uc1 = (k01 * c0 + k11 * c1 + k12 * c2) / det
        uc2 = (k02 * c0 + k12 * c1 + k22 * c2) / det
        us0 = (k00 * s0 + k01 * s1 + k02 * s2) / det
        us1 = (k01 * s0 + k11 * s1 + k12 * s2) / det
        us2 = (k02 * s0 + k12 * s1 + k22 * s2) / det
        uf0 = (k00 * f0 + k01 * f1 + k02 * f2) / det
        uf1 = (k01 * f0 + k11 * f1 + k12 * f2) / det
        uf2 = (k02 * f0 + k12 * f1 + k22 * f2) / det
        # Schur complement S = T - Q^T P^-1 Q and its right-hand side r_t - Q^T P^-1 r_p
        scc = cc - (c0 * uc0 + c1 * uc1 + c2 * uc2)
        sss = ss - (s0 * us0 + s1 * us1 + s2 * us2)
        scs = cs - (c0 * us0 + c1 * us1 + c2 * us2)
        rc = cf - (c0 * uf0 + c1 * uf1 + c2 * uf2)
        rs = sf - (s0 * uf0 + s1 * uf1 + s2 * uf2)
        d2 = scc * sss - scs * scs
        if not (math.isfinite(d2) and d2 > 1e-12 * (scc * sss + 1e-300)):
            return None
        amp_c = (sss * rc - scs * rs) / d2
        amp_s = (scc * rs - scs * rc) / d2
        if not (math.isfinite(amp_c) and math.isfinite(amp_s)):
            return None
        return amp_c, amp_s


def _accumulated(sums: tuple, w, tau, f, c, s, sign) -> tuple:
    """``sums`` with one sample added (``sign`` 1) or removed (-1): weight ``w``, time ``tau``."""
    ws = sign * w
    t2 = tau * tau
    q1, q2 = ws * tau, ws * t2  # ws times tau^0 is ws itself
    a0, a1, a2, a3, a4, c0, c1, c2, s0, s1, s2, f0, f1, f2, cc, ss, cs, cf, sf = sums
    return (
        a0 + ws, a1 + q1, a2 + q2, a3 + ws * (t2 * tau), a4 + ws * (t2 * t2),
        c0 + ws * c, c1 + q1 * c, c2 + q2 * c,
        s0 + ws * s, s1 + q1 * s, s2 + q2 * s,
        f0 + ws * f, f1 + q1 * f, f2 + q2 * f,
        cc + ws * c * c, ss + ws * s * s, cs + ws * c * s, cf + ws * c * f, sf + ws * s * f,
    )  # fmt: skip


def _rebased(sums: tuple, d: float) -> tuple:
    """``sums`` with the time origin moved ``d`` seconds later: every tau becomes tau - d."""
    m = -d
    m2, m3, m4 = m * m, m * m * m, m * m * m * m
    q0, q1, q2, q3, q4, c0, c1, c2, s0, s1, s2, f0, f1, f2, *rest = sums
    return (
        q0,
        q1 + m * q0,
        q2 + 2 * m * q1 + m2 * q0,
        q3 + 3 * m * q2 + 3 * m2 * q1 + m3 * q0,
        q4 + 4 * m * q3 + 6 * m2 * q2 + 4 * m3 * q1 + m4 * q0,
        c0, c1 + m * c0, c2 + 2 * m * c1 + m2 * c0,
        s0, s1 + m * s0, s2 + 2 * m * s1 + m2 * s0,
        f0, f1 + m * f0, f2 + 2 * m * f1 + m2 * f0,
        *rest,
    )  # fmt: skip
