"""The O(1) sliding-window fit equals the from-scratch least squares (sliding_fit.batch_fit)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import ParameterError
from wmm_assist.learning.dmp.sliding_fit import SlidingHarmonicFit, batch_fit


def _feed(fit, dts, fs, angs):
    """Feed samples; return the window's samples after each add (as the batch fit sees them)."""
    clock, kept = 0.0, []
    for dt, f, a in zip(dts, fs, angs, strict=True):
        clock += dt
        kept.append((dt, clock, f, a))
        fit.add(dt, f, a)
        while len(kept) > 1 and sum(k[0] for k in kept) - kept[0][0] >= fit.span - 1e-9:
            kept.pop(0)
    return np.array(kept)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(250, 600))
def test_sliding_fit_equals_the_batch_fit(seed, n):
    rng = np.random.default_rng(seed)
    dts = rng.uniform(0.005, 0.015, n)
    t = np.cumsum(dts)
    angs = 2 * np.pi * t / 1.1 + rng.normal(0, 0.05, n)
    fs = 12 + 3 * t - 0.4 * t**2 + 5 * np.cos(angs + 0.7) + rng.normal(0, 0.5, n)
    fit = SlidingHarmonicFit(1.0)
    kept = _feed(fit, dts, fs, angs)
    assert fit.full and fit.covered == pytest.approx(kept[:, 0].sum(), abs=1e-9)
    ref = batch_fit(kept[:, 0], kept[:, 1], kept[:, 2], kept[:, 3])
    np.testing.assert_allclose(fit.coef(), ref, rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(fit.harmonic(), ref[3:], rtol=1e-7, atol=1e-7)


def test_long_runs_do_not_drift_and_recover_a_known_harmonic():
    n, dt = 50_000, 0.001  # 50 s at 1 kHz, window 2 s
    t = dt * np.arange(1, n + 1)
    angs = 2 * np.pi * t / 2.0
    fs = 20 + 0.5 * t + 4 * np.cos(angs) - 3 * np.sin(angs)
    fit = SlidingHarmonicFit(2.0)
    for f, a in zip(fs, angs, strict=True):
        fit.add(dt, f, a)
    c = fit.coef()
    assert c[3] == pytest.approx(4.0, abs=1e-6) and c[4] == pytest.approx(-3.0, abs=1e-6)
    assert fit.harmonic() == pytest.approx((4.0, -3.0), abs=1e-6)
    # trend at the newest sample: 20 + 0.5 t_end, slope 0.5, no curvature
    assert c[0] == pytest.approx(20 + 0.5 * t[-1], abs=1e-5)
    assert c[1] == pytest.approx(0.5, abs=1e-5) and abs(c[2]) < 1e-5


def test_clear_and_bad_span():
    fit = SlidingHarmonicFit(0.5)
    for i in range(100):
        fit.add(0.01, math.sin(i), 0.3 * i)
    fit.clear()
    assert fit.covered == 0.0 and not fit.full and fit.harmonic() is None
    fit.add(0.01, 1.0, 0.0)  # one sample: the trend block is singular, no NaN
    assert fit.harmonic() is None
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ParameterError, match="span"):
            SlidingHarmonicFit(bad)
