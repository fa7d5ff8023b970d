"""Virtual-spring stiffness per Gaussian (paper eqs 25-26)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import LearningError, ModelFileError, ParameterError
from wmm_assist.learning.mixture.gmm import GaussianMixture, GMMParams, fit_gmm
from wmm_assist.learning.mixture.springs import (
    StiffnessParams,
    VirtualSpringModel,
    fit_stiffness,
    spring_features,
)


def lift_gmm(k=5) -> GaussianMixture:
    """A 1-D mixture along a 16 cm lift (z in m)."""
    means = np.linspace(0.01, 0.15, k)[:, None]
    covs = np.full((k, 1, 1), (0.16 / k / 2) ** 2)
    return GaussianMixture(np.full(k, 1.0 / k), means, covs)


def spring_force(gmm, stiffness, Z):
    w = gmm.responsibilities(Z)
    return np.sum(w * stiffness * (gmm.means[:, 0] - Z), axis=1)


def test_recovers_known_stiffness_from_noisy_data():
    gmm = lift_gmm()
    truth = np.array([300.0, 450.0, 200.0, 600.0, 350.0])  # N/m
    rng = np.random.default_rng(0)
    Z = rng.uniform(0.0, 0.16, (4000, 1))
    f = spring_force(gmm, truth, Z) + rng.normal(0.0, 0.2, 4000)  # 0.2 N sensor noise
    model = fit_stiffness(gmm, Z, [0], f)
    np.testing.assert_allclose(model.stiffness, truth, rtol=0.03)
    assert 0.15 < model.residual_rms < 0.25  # the noise level: nothing left to explain
    np.testing.assert_allclose(
        model.predict(Z)[:, 0], spring_force(gmm, model.stiffness, Z), rtol=1e-10, atol=1e-12
    )


def test_single_gaussian_is_ordinary_least_squares():
    gmm = GaussianMixture([1.0], [[0.08]], [[[0.003]]])
    rng = np.random.default_rng(1)
    z = rng.uniform(0.0, 0.16, 200)
    f = 500.0 * (0.08 - z) + rng.normal(0.0, 0.5, 200)
    model = fit_stiffness(gmm, z[:, None], [0], f)
    u = 0.08 - z
    np.testing.assert_allclose(model.stiffness[0], (u @ f) / (u @ u), rtol=1e-12)


def test_eq26_normal_equations_and_ridge():
    gmm = lift_gmm(4)
    rng = np.random.default_rng(2)
    Z = rng.uniform(0.0, 0.16, (500, 1))
    f = rng.normal(5.0, 1.0, 500)
    phi = spring_features(gmm.responsibilities(Z), gmm.means, Z)
    plain = fit_stiffness(gmm, Z, [0], f)
    np.testing.assert_allclose(plain.stiffness, np.linalg.solve(phi.T @ phi, phi.T @ f), rtol=1e-9)
    lam = 1e-3
    ridge = fit_stiffness(gmm, Z, [0], f, StiffnessParams(ridge=lam))
    want = np.linalg.solve(phi.T @ phi + lam * np.eye(4), phi.T @ f)
    np.testing.assert_allclose(ridge.stiffness, want, rtol=1e-9)
    assert ridge.ridge == lam and plain.ridge == 0.0


def test_full_vs_position_weights_on_a_joint_gmm():
    gmm1 = lift_gmm()
    truth = np.array([300.0, 450.0, 200.0, 600.0, 350.0])
    rng = np.random.default_rng(3)
    Z = rng.uniform(0.0, 0.16, (3000, 1))
    f = spring_force(gmm1, truth, Z) + rng.normal(0.0, 0.2, 3000)
    data = np.column_stack([Z[:, 0], f])  # xi = [z, f_s]
    joint = fit_gmm(data, GMMParams(n_components=5, seed=0))
    pos = fit_stiffness(joint, data, [0], data[:, 1])
    full = fit_stiffness(joint, data, [0], data[:, 1], StiffnessParams(fit_weights="full"))
    assert pos.fit_weights == "position" and full.fit_weights == "full"
    # both reproduce from the position-marginal mixture only
    np.testing.assert_array_equal(pos.gmm.means, joint.means[:, [0]])
    err_pos = np.sqrt(np.mean((pos.predict(Z)[:, 0] - f) ** 2))
    err_full = np.sqrt(np.mean((full.predict(Z)[:, 0] - f) ** 2))
    # least squares with the reproduction weights is optimal for the reproduced force
    assert err_pos <= err_full + 1e-12
    assert err_pos == pytest.approx(pos.residual_rms, rel=1e-9)
    assert err_pos < 0.7 * np.std(f)  # explains about half the variance or more


def test_vector_position_isotropic_stiffness():
    means = np.array([[0.0, 0.0], [0.3, 0.1], [0.6, -0.1]])
    gmm = GaussianMixture(np.full(3, 1 / 3), means, np.broadcast_to(0.02 * np.eye(2), (3, 2, 2)))
    truth = np.array([100.0, 250.0, 50.0])
    rng = np.random.default_rng(4)
    X = rng.uniform([-0.2, -0.3], [0.8, 0.3], (2000, 2))
    w = gmm.responsibilities(X)
    F = np.einsum("nk,k,nkd->nd", w, truth, means[None] - X[:, None])
    F += rng.normal(0.0, 0.1, F.shape)
    model = fit_stiffness(gmm, X, [0, 1], F)
    np.testing.assert_allclose(model.stiffness, truth, rtol=0.03)
    np.testing.assert_allclose(model.force(X[7]), model.predict(X[7:8])[0], rtol=1e-12)


def test_gaussian_without_support_is_refused_or_regularised():
    means = np.array([[0.02], [0.08], [0.14], [5.0]])  # the last one is 5 m away from the data
    gmm = GaussianMixture(np.full(4, 0.25), means, np.full((4, 1, 1), 0.03**2))
    rng = np.random.default_rng(5)
    Z = rng.uniform(0.0, 0.16, (400, 1))
    f = rng.normal(10.0, 1.0, 400)
    with pytest.raises(LearningError, match=r"Gaussian\(s\) \[3\] have no support"):
        fit_stiffness(gmm, Z, [0], f)
    model = fit_stiffness(gmm, Z, [0], f, StiffnessParams(ridge=1e-4))
    assert np.all(np.isfinite(model.stiffness)) and abs(model.stiffness[3]) < 1e-6
    assert model.ridge == 1e-4


def test_duplicate_positions_are_rank_deficient():
    gmm = lift_gmm(3)
    Z = np.full((100, 1), 0.05)
    with pytest.raises(LearningError, match="linearly dependent"):
        fit_stiffness(gmm, Z, [0], np.ones(100))


def test_force_never_nan_and_validated():
    model = VirtualSpringModel(lift_gmm(), np.full(5, 300.0))
    for bad in (np.nan, np.inf, -np.inf):
        with pytest.raises(ParameterError):
            model.force(np.array([bad]))
    with pytest.raises(ParameterError):
        model.force(np.zeros(2))
    far = model.force(np.array([3.0]))
    assert np.isfinite(far[0]) and far[0] < 0.0  # pulled back down towards the nearest spring
    with pytest.raises(ParameterError):
        StiffnessParams(ridge=-1.0)
    with pytest.raises(ParameterError):
        StiffnessParams(fit_weights="marginal")
    with pytest.raises(ParameterError):
        fit_stiffness(lift_gmm(), np.zeros((10, 1)), [0], np.zeros(9))
    with pytest.raises(ParameterError):
        fit_stiffness(lift_gmm(), np.zeros((10, 1)), [1], np.zeros(10))
    with pytest.raises(ParameterError):
        fit_stiffness(lift_gmm(), np.full((10, 1), np.nan), [0], np.zeros(10))


def test_save_load_roundtrip(tmp_path):
    gmm = lift_gmm()
    rng = np.random.default_rng(6)
    Z = rng.uniform(0.0, 0.16, (300, 1))
    f = spring_force(gmm, np.full(5, 400.0), Z)
    model = fit_stiffness(gmm, Z, [0], f, StiffnessParams(ridge=1e-6))
    back = VirtualSpringModel.load(model.save(tmp_path / "lift"))
    np.testing.assert_array_equal(back.stiffness, model.stiffness)
    np.testing.assert_array_equal(back.gmm.covariances, model.gmm.covariances)
    assert (back.ridge, back.fit_weights, back.residual_rms) == (
        model.ridge,
        model.fit_weights,
        model.residual_rms,
    )
    np.testing.assert_array_equal(back.predict(Z), model.predict(Z))
    with pytest.raises(ModelFileError):
        GaussianMixture.load(tmp_path / "lift.npz")


@settings(max_examples=30, deadline=None)
@given(z=st.floats(-1.0, 1.0), k=st.floats(1.0, 2000.0))
def test_force_is_restoring_for_equal_springs(z, k):
    # with all springs equal and symmetric centres, the force points towards the centre 0.08 m
    model = VirtualSpringModel(lift_gmm(), np.full(5, k))
    f = model.force(np.array([z]))[0]
    assert np.isfinite(f)
    if abs(z - 0.08) > 0.1:
        assert np.sign(f) == np.sign(0.08 - z)
