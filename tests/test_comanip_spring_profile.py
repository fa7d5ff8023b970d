"""Eq 26 on the demonstrations' force by displacement (issue 16, the lower step's force MAE).

``step_force_profile`` averages each demonstration's force in equal displacement bins (a
demonstration that ended short holds its last force), then over the demonstrations; the learner
fits the virtual springs to it by default (``LearnParams(spring_data="displacement")``).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from test_tasks_comanip import plan_recording
from wmm_assist.core.errors import LearningError, ParameterError
from wmm_assist.skills.comanip import LearnParams, learn_from_recordings
from wmm_assist.skills.comanip.learner import step_force_profile


def test_profile_of_linear_forces_is_analytic():
    # demo A: f = 100 z on [0, 0.16]; demo B: f = -50 z on [0, 0.0799], then it ends
    za = np.linspace(0.0, 0.16, 1601)
    zb = np.linspace(0.0, 0.0799, 800)
    z, f = step_force_profile([za, zb], [100.0 * za, -50.0 * zb], +1.0, n_bins=16)
    centres = (np.arange(16) + 0.5) * 0.01
    np.testing.assert_allclose(z, centres, atol=1e-12)
    fb = np.where(centres <= 0.08, -50.0 * centres, -50.0 * 0.075)  # B holds its last bin
    # bin means of samples 0.1 mm apart: within 0.005 N of the value at the bin's centre
    np.testing.assert_allclose(f, 0.5 * (100.0 * centres + fb), atol=0.01)


def test_profile_of_a_lower_is_signed_downward():
    zd = -np.linspace(0.0, 0.1, 501)
    z, f = step_force_profile([zd], [np.full(zd.size, -7.0)], -1.0, n_bins=10)
    assert np.all(z < 0) and z[-1] == pytest.approx(-0.095)
    np.testing.assert_allclose(f, -7.0)


def test_a_long_dwell_does_not_outweigh_the_other_demonstrations():
    # demo A stays 10 s (1000 samples) at z = 0.055 pushing 30 N; B passes once with 10 N
    zs = np.linspace(0.0, 0.1, 101)
    za = np.concatenate((zs[:56], np.full(1000, 0.055), zs[56:]))
    fa = np.full(za.size, 10.0)
    fa[56:1056] = 30.0
    z, f = step_force_profile([za, zs], [fa, np.full(zs.size, 10.0)], +1.0, n_bins=10)
    k = int(np.argmin(np.abs(z - 0.055)))
    # in the dwell's bin: A's mean there (~30 N, its 1000 samples) and B's 10 N, halved
    assert f[k] == pytest.approx(0.5 * ((10 * 10.0 + 1000 * 30.0) / 1010 + 10.0))
    np.testing.assert_allclose(np.delete(f, k), 10.0)


@settings(max_examples=30, deadline=None)
@given(st.floats(-50, 50), st.integers(10, 80), st.floats(0.05, 0.3))
def test_a_constant_force_gives_a_constant_profile(c, n_bins, reach):
    rng = np.random.default_rng(n_bins)
    zs = [np.sort(rng.uniform(0.0, reach * s, 300)) for s in (1.0, 0.6, 0.9)]
    z, f = step_force_profile(zs, [np.full(300, c)] * 3, +1.0, n_bins=n_bins)
    assert z.shape == f.shape == (n_bins,)
    np.testing.assert_allclose(f, c, atol=1e-9)
    assert z[-1] < reach


def test_profile_refuses_bad_input():
    with pytest.raises(ParameterError, match="positions"):
        step_force_profile([], [], 1.0)
    with pytest.raises(ParameterError, match="forces"):
        step_force_profile([np.linspace(0, 1, 5)], [np.zeros(4)], 1.0)
    with pytest.raises(LearningError, match="never moves"):
        step_force_profile([-np.linspace(0, 1, 5)], [np.zeros(5)], 1.0)


def test_learn_params_validate_the_spring_data():
    with pytest.raises(ParameterError, match="spring_data"):
        LearnParams(spring_data="time")
    with pytest.raises(ParameterError, match="spring_grid"):
        LearnParams(spring_grid=5)


def _demos(n=3):
    """Recordings whose tool follows a sampled plan, with the force of an anticipating
    demonstrator (Upsilon v + Lambda a) as the F/T sensor reads it (tests/test_tasks_comanip.py)."""
    return [plan_recording(seed, weight=False)[0] for seed in range(n)]


def test_springs_fit_the_mean_force_by_displacement():
    recs = _demos()
    skill = learn_from_recordings(recs)  # default: the displacement profile
    literal = learn_from_recordings(recs, LearnParams(spring_data="samples"))
    from wmm_assist.skills.comanip import split_demonstration, step_data

    for step, sign in (("lift", 1.0), ("lower", -1.0)):
        data = [step_data(r, split_demonstration(r), step) for r in recs]
        z, f = step_force_profile([d[:, 0] for d in data], [d[:, 2] for d in data], sign, 400)
        errs = {}
        for name, m in (("profile", skill), ("samples", literal)):
            fit = np.array([m.f_est(step, v) for v in z])
            errs[name] = float(np.mean(np.abs(fit - f)))
        peak = float(np.max(np.abs(f)))
        # the default fits the demonstrations' mean force at each displacement closely, and
        # no worse than the time-sample fit of the same eq 26
        assert errs["profile"] < 0.05 * peak, errs
        assert errs["profile"] <= errs["samples"] + 1e-9, errs
    assert skill.info["spring_data"] == "displacement" and skill.info["spring_grid"] == 400
