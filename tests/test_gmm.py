"""GMM by EM with k-means initialisation (paper eqs 23-24)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import LearningError, ModelFileError, ParameterError
from wmm_assist.learning.mixture.gmm import (
    GaussianMixture,
    GMMParams,
    fit_gmm,
    kmeans,
    select_n_components,
)


def known_mixture(k=3, d=2, spread=12.0, seed=0) -> GaussianMixture:
    rng = np.random.default_rng(seed)
    means = np.array(
        [
            [spread * math.cos(2 * math.pi * j / k), spread * math.sin(2 * math.pi * j / k)]
            + [0.5 * j] * (d - 2)
            for j in range(k)
        ]
    )
    a = rng.normal(size=(k, d, d)) * 0.6
    covs = a @ a.transpose(0, 2, 1) + 0.3 * np.eye(d)
    priors = np.array([0.5, 0.3, 0.2][:k]) if k == 3 else np.full(k, 1.0 / k)
    return GaussianMixture(priors / priors.sum(), means, covs)


def match(fitted: GaussianMixture, truth: GaussianMixture) -> tuple[int, ...]:
    """Permutation p minimising sum |fitted.means[p[j]] - truth.means[j]|."""
    best, best_cost = None, np.inf
    for perm in itertools.permutations(range(truth.n_components)):
        cost = np.sum(np.linalg.norm(fitted.means[list(perm)] - truth.means, axis=1))
        if cost < best_cost:
            best, best_cost = perm, cost
    return best


def test_em_recovers_known_mixture():
    truth = known_mixture()
    X, _ = truth.sample(6000, seed=1)
    model = fit_gmm(X, GMMParams(n_components=3, tol=1e-8, max_iter=500, seed=3))
    p = list(match(model, truth))
    assert model.converged_
    np.testing.assert_allclose(model.priors[p], truth.priors, atol=0.02)
    np.testing.assert_allclose(model.means[p], truth.means, atol=0.08)
    np.testing.assert_allclose(model.covariances[p], truth.covariances, atol=0.12)


def test_log_likelihood_never_decreases():
    # exact EM (reg_covar = 0) on overlapping clusters, so that EM needs many iterations
    truth = known_mixture(k=3, d=3, spread=2.0, seed=4)
    X, _ = truth.sample(1500, seed=2)
    model = fit_gmm(X, GMMParams(n_components=4, reg_covar=0.0, tol=0.0, max_iter=60, seed=1))
    lb = model.lower_bounds_
    assert lb.size == 60 and model.n_iter_ == 60 and not model.converged_
    steps = np.diff(lb)
    assert np.all(steps >= -1e-10 * np.abs(lb[1:])), steps.min()
    assert lb[-1] > lb[0]
    # the final parameters are one M-step past the last recorded E-step
    assert model.score(X) >= lb[-1] - 1e-10 * abs(lb[-1])


def test_lower_bound_reported_and_converged():
    truth = known_mixture()
    X, _ = truth.sample(1000, seed=0)
    model = fit_gmm(X, GMMParams(n_components=3, tol=1e-6, max_iter=200))
    assert model.converged_ and 1 <= model.n_iter_ < 200
    assert model.lower_bounds_.shape == (model.n_iter_,)
    assert model.lower_bound_ == model.lower_bounds_[-1]
    assert abs(model.score(X) - model.lower_bound_) < 1e-5
    capped = fit_gmm(X, GMMParams(n_components=3, tol=0.0, max_iter=3))
    assert not capped.converged_ and capped.n_iter_ == 3


def test_agrees_with_sklearn():
    from sklearn.mixture import GaussianMixture as SkGMM

    truth = known_mixture(k=3, d=3, spread=6.0, seed=2)
    X, _ = truth.sample(3000, seed=5)
    ours = fit_gmm(X, GMMParams(n_components=3, reg_covar=1e-6, tol=1e-6, max_iter=300))
    sk = SkGMM(
        3, covariance_type="full", reg_covar=1e-6, tol=1e-6, max_iter=300, random_state=0
    ).fit(X)
    assert abs(ours.score(X) - sk.score(X)) <= 1e-3 * abs(sk.score(X))
    # and our density of sklearn's parameters equals sklearn's own density
    theirs = GaussianMixture(sk.weights_, sk.means_, sk.covariances_)
    np.testing.assert_allclose(theirs.score_samples(X), sk.score_samples(X), rtol=1e-10)
    np.testing.assert_allclose(theirs.responsibilities(X), sk.predict_proba(X), atol=1e-10)


def test_responsibilities_eq24_direct():
    from scipy.stats import multivariate_normal

    truth = known_mixture(k=3, d=2, spread=2.0, seed=1)
    X, _ = truth.sample(50, seed=9)
    dens = np.column_stack(
        [
            p * multivariate_normal(m, c).pdf(X)
            for p, m, c in zip(truth.priors, truth.means, truth.covariances, strict=True)
        ]
    )
    np.testing.assert_allclose(
        truth.responsibilities(X), dens / dens.sum(1, keepdims=True), rtol=1e-10
    )
    np.testing.assert_allclose(truth.score_samples(X), np.log(dens.sum(1)), rtol=1e-12)


def test_log_space_far_from_every_component():
    truth = known_mixture()
    X = np.array([[1e3, -1e3], [0.0, 1e4]])
    r = truth.responsibilities(X)
    assert np.all(np.isfinite(r)) and np.allclose(r.sum(1), 1.0)
    assert np.all(np.isfinite(truth.score_samples(X)))


def test_deterministic_for_a_seed():
    truth = known_mixture(k=3, d=2, spread=3.0)
    X, _ = truth.sample(800, seed=3)
    p = GMMParams(n_components=4, seed=7)
    a, b = fit_gmm(X, p), fit_gmm(X, p)
    for name in ("priors", "means", "covariances", "lower_bounds_"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_kmeans_finds_separated_clusters():
    truth = known_mixture(spread=20.0)
    X, labels = truth.sample(900, seed=0)
    centers, found = kmeans(X, 3, np.random.default_rng(0))
    # each found cluster is one true cluster
    for j in range(3):
        assert np.unique(labels[found == j]).size == 1
    p = list(match(GaussianMixture(np.full(3, 1 / 3), centers, truth.covariances), truth))
    np.testing.assert_allclose(centers[p], truth.means, atol=0.2)


def test_duplicate_points_fewer_than_components():
    X = np.repeat(np.array([[0.0, 1.0], [2.0, 3.0]]), 50, axis=0)
    with pytest.raises(LearningError, match="distinct points"):
        fit_gmm(X, GMMParams(n_components=3))


def test_constant_dimension_without_and_with_regularisation():
    rng = np.random.default_rng(0)
    X = np.column_stack([rng.normal(size=300), np.full(300, 0.7)])
    with pytest.raises(LearningError, match="singular"):
        fit_gmm(X, GMMParams(n_components=2, reg_covar=0.0))
    model = fit_gmm(X, GMMParams(n_components=2, reg_covar=1e-6))
    assert model.reg_covar == 1e-6
    np.testing.assert_allclose(model.covariances[:, 1, 1], 1e-6, rtol=1e-6)
    assert np.all(np.isfinite(model.score_samples(X)))


def test_select_n_components_by_bic():
    truth = known_mixture(spread=10.0)
    X, _ = truth.sample(1500, seed=4)
    best, bics = select_n_components(X, [1, 2, 3, 4, 5], GMMParams(seed=1))
    assert best.n_components == 3
    assert set(bics) == {1, 2, 3, 4, 5} and bics[3] == min(bics.values())
    assert math.isclose(bics[3], best.bic(X))


def test_marginal_matches_blocks():
    truth = known_mixture(k=3, d=3)
    m = truth.marginal([2, 0])
    np.testing.assert_array_equal(m.means, truth.means[:, [2, 0]])
    np.testing.assert_array_equal(m.covariances[:, 0, 1], truth.covariances[:, 2, 0])
    from scipy.stats import multivariate_normal

    x = np.array([[0.3, 1.2]])
    dens = sum(
        p * multivariate_normal(mu, c).pdf(x[0])
        for p, mu, c in zip(m.priors, m.means, m.covariances, strict=True)
    )
    assert math.isclose(m.score_samples(x)[0], math.log(dens), rel_tol=1e-12)


def test_save_load_roundtrip(tmp_path):
    truth = known_mixture()
    X, _ = truth.sample(500, seed=0)
    model = fit_gmm(X, GMMParams(n_components=3, reg_covar=1e-5))
    path = model.save(tmp_path / "lift")
    back = GaussianMixture.load(path)
    for name in ("priors", "means", "covariances", "lower_bounds_"):
        np.testing.assert_array_equal(getattr(back, name), getattr(model, name))
    assert (back.reg_covar, back.converged_, back.n_iter_) == (
        model.reg_covar,
        model.converged_,
        model.n_iter_,
    )


def test_corrupt_or_mismatched_file_refused(tmp_path):
    from wmm_assist.io.modelfile import save_model

    model = known_mixture()
    path = model.save(tmp_path / "m.npz")
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    bad = tmp_path / "bad.npz"
    bad.write_bytes(bytes(raw))
    with pytest.raises(ModelFileError):
        GaussianMixture.load(bad)
    other = save_model(tmp_path / "o.npz", "dmp", 1, {"w": np.zeros(3)})
    with pytest.raises(ModelFileError, match="'dmp'"):
        GaussianMixture.load(other)
    arrays = model._arrays()
    params = model._params() | {"n_components": 4}
    wrong = save_model(tmp_path / "w.npz", "gmm", 1, arrays, params)
    with pytest.raises(ModelFileError, match="do not match"):
        GaussianMixture.load(wrong)
    future = save_model(tmp_path / "f.npz", "gmm", 2, arrays, model._params())
    with pytest.raises(ModelFileError, match="version"):
        GaussianMixture.load(future)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"n_components": 0},
        {"n_components": 2.5},
        {"reg_covar": -1e-6},
        {"reg_covar": float("nan")},
        {"tol": -1.0},
        {"max_iter": 0},
        {"seed": -1},
    ],
)
def test_bad_params(kwargs):
    with pytest.raises(ParameterError):
        GMMParams(**kwargs)


def test_bad_data():
    X = np.random.default_rng(0).normal(size=(20, 2))
    Xn = X.copy()
    Xn[3, 1] = np.nan
    with pytest.raises(ParameterError, match="finite"):
        fit_gmm(Xn, GMMParams(n_components=2))
    with pytest.raises(ParameterError, match="shape"):
        fit_gmm(X[:, 0], GMMParams(n_components=2))
    with pytest.raises(ParameterError):
        fit_gmm(X[:3], GMMParams(n_components=4))
    model = known_mixture()
    with pytest.raises(ParameterError, match="shape"):
        model.responsibilities(np.zeros((3, 5)))
    with pytest.raises(ParameterError):
        GaussianMixture([0.5, 0.6], np.zeros((2, 1)), np.ones((2, 1, 1)))
    with pytest.raises(ParameterError):
        GaussianMixture([0.5, 0.5], np.zeros((2, 1)), -np.ones((2, 1, 1)))
    with pytest.raises(ParameterError):
        model.marginal([0, 0])


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(1, 4))
def test_responsibilities_are_a_distribution(seed, k):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(40, 2)) * rng.uniform(0.1, 10.0)
    model = fit_gmm(X, GMMParams(n_components=k, seed=seed % 97))
    r = model.responsibilities(X)
    assert r.shape == (40, k) and np.all(r >= 0.0) and np.all(np.isfinite(r))
    np.testing.assert_allclose(r.sum(1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(model.priors.sum(), 1.0, rtol=1e-12)
    assert np.all(np.diff(model.lower_bounds_) >= -1e-6 * np.abs(model.lower_bounds_[1:]))
