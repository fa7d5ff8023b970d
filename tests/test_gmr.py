"""Gaussian mixture regression (paper eq 27)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import ModelFileError, ParameterError
from wmm_assist.learning.mixture.gmm import GaussianMixture, GMMParams, fit_gmm
from wmm_assist.learning.mixture.gmr import GMR


def random_mixture(k=12, d=4, seed=0) -> GaussianMixture:
    rng = np.random.default_rng(seed)
    means = rng.uniform(-1.0, 1.0, (k, d))
    a = rng.normal(size=(k, d, d)) * 0.3
    covs = a @ a.transpose(0, 2, 1) + 0.01 * np.eye(d)
    return GaussianMixture(rng.dirichlet(np.ones(k)), means, covs)


def carry_data(seed=0):
    """Four noisy minimum-jerk carrying demonstrations: columns x, y (m), xdot, ydot (m/s)."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(4):
        T = rng.uniform(4.0, 6.0)
        s = np.linspace(0.0, 1.0, 300)
        goal = np.array([0.9, -1.35]) * rng.uniform(0.95, 1.05, 2)
        pos = goal * (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None]
        vel = goal * ((30 * s**2 - 60 * s**3 + 30 * s**4) / T)[:, None]
        rows.append(np.hstack([pos, vel]) + rng.normal(0.0, 0.004, (300, 4)))
    return np.vstack(rows)


def test_single_gaussian_is_the_analytic_conditional():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(4, 4))
    cov = a @ a.T + 0.5 * np.eye(4)
    mu = rng.normal(size=4)
    g = GMR(GaussianMixture([1.0], mu[None], cov[None]), [0, 2], [1, 3])
    i, o = [0, 2], [1, 3]
    X = rng.normal(size=(7, 2))
    gain = cov[np.ix_(o, i)] @ np.linalg.inv(cov[np.ix_(i, i)])
    want = mu[o] + (X - mu[i]) @ gain.T
    want_cov = cov[np.ix_(o, o)] - gain @ cov[np.ix_(i, o)]
    mean, c = g.predict_with_covariance(X)
    np.testing.assert_allclose(mean, want, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(c, np.broadcast_to(want_cov, c.shape), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(g.predict(X), want, rtol=1e-12, atol=1e-12)
    for x, w in zip(X, want, strict=True):
        np.testing.assert_allclose(g.query(x), w, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("inputs", [[0, 1], [2], [3, 0, 1]])
def test_agrees_with_gmr_library(inputs):
    from gmr import GMM as PeerGMM

    model = random_mixture()
    peer = PeerGMM(
        model.n_components,
        priors=np.array(model.priors),
        means=np.array(model.means),
        covariances=np.array(model.covariances),
    )
    g = GMR(model, inputs)
    X = np.random.default_rng(1).uniform(-1.0, 1.0, (25, len(inputs)))
    want = peer.predict(np.array(inputs), X)
    np.testing.assert_allclose(g.predict(X), want, rtol=1e-10, atol=1e-10)
    for x, w in zip(X, want, strict=True):
        np.testing.assert_allclose(g.query(x), w, rtol=1e-10, atol=1e-10)
    # conditional mixtures and moment-matched covariances
    _, covs = g.predict_with_covariance(X[:5])
    for x, c in zip(X[:5], covs, strict=True):
        cond = peer.condition(np.array(inputs), x)
        ours = g.condition(x)
        np.testing.assert_allclose(ours.priors, cond.priors, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(ours.means, cond.means, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(ours.covariances, cond.covariances, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(c, cond.to_mvn().covariance, rtol=1e-10, atol=1e-12)


def test_position_to_velocity_on_demonstrations():
    data = carry_data()
    model = fit_gmm(data, GMMParams(n_components=12, reg_covar=1e-8, seed=0))
    g = GMR(model, [0, 1], [2, 3])
    vel = g.predict(data[:, :2])
    # GMR explains nearly all the velocity variance (the rest is the demos' differing speeds)
    r2 = 1.0 - np.sum((vel - data[:, 2:]) ** 2) / np.sum((data[:, 2:] - data[:, 2:].mean(0)) ** 2)
    assert r2 > 0.9, r2
    # near the start and the nominal goal the demonstrator was slow compared with mid-way
    ends = g.predict(np.array([[0.0, 0.0], [0.9, -1.35]]))
    peak = np.abs(data[:, 2:]).max(axis=0)
    assert np.all(np.abs(ends) < 0.2 * peak), (ends, peak)
    assert np.all(np.isfinite(vel))


def test_weights_are_input_marginal_responsibilities():
    model = random_mixture(k=5, d=3)
    g = GMR(model, [1, 2])
    X = np.random.default_rng(2).normal(size=(10, 2))
    np.testing.assert_allclose(g.weights(X), model.marginal([1, 2]).responsibilities(X), rtol=1e-10)


def test_far_query_uses_log_space():
    model = random_mixture(k=4, d=2)
    g = GMR(model, [0])
    far = np.array([[40.0], [-60.0]])
    out = g.predict(far)
    assert np.all(np.isfinite(out))
    assert np.all(np.isfinite(g.query(far[0])))


def test_bad_inputs_never_give_nan():
    model = random_mixture(k=3, d=4)
    g = GMR(model, [0, 1])
    for bad in ([np.nan, 0.0], [np.inf, 0.0], [0.0, -np.inf]):
        with pytest.raises(ParameterError):
            g.query(np.array(bad))
        with pytest.raises(ParameterError):
            g.predict(np.array([bad]))
    with pytest.raises(ParameterError):
        g.query(np.zeros(3))
    with pytest.raises(ParameterError):
        g.predict(np.zeros((2, 3)))
    with pytest.raises(ParameterError):
        GMR(model, [0, 4])
    with pytest.raises(ParameterError):
        GMR(model, [0, 1], [1, 2])
    with pytest.raises(ParameterError):
        GMR(model, [0, 1, 2, 3])


def test_save_load_roundtrip(tmp_path):
    g = GMR(random_mixture(), [0, 1], [3, 2])
    path = g.save(tmp_path / "carry.npz")
    back = GMR.load(path)
    np.testing.assert_array_equal(back.input_indices, g.input_indices)
    np.testing.assert_array_equal(back.output_indices, g.output_indices)
    X = np.random.default_rng(0).normal(size=(6, 2))
    np.testing.assert_array_equal(back.predict(X), g.predict(X))
    with pytest.raises(ModelFileError):
        GaussianMixture.load(path)  # a gmr file is not a gmm file
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0x55
    (tmp_path / "bad.npz").write_bytes(bytes(raw))
    with pytest.raises(ModelFileError):
        GMR.load(tmp_path / "bad.npz")


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), n_in=st.integers(1, 3))
def test_query_equals_batch_and_is_convex_combination(seed, n_in):
    model = random_mixture(k=6, d=4, seed=seed)
    g = GMR(model, list(range(n_in)))
    X = np.random.default_rng(seed).uniform(-2.0, 2.0, (8, n_in))
    batch = g.predict(X)
    for x, b in zip(X, batch, strict=True):
        np.testing.assert_allclose(g.query(x), b, rtol=1e-9, atol=1e-12)
    # the mean is a convex combination of the component regressions
    h = g.weights(X)
    mk = np.einsum("koi,ni->nko", g.regression, X) + g.offsets
    np.testing.assert_allclose(batch, np.einsum("nk,nko->no", h, mk), rtol=1e-9, atol=1e-12)
    _, cov = g.predict_with_covariance(X)
    assert np.all(np.linalg.eigvalsh(cov) > 0.0)
