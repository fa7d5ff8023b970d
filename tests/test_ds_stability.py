"""The stability certificate of the learned DS and the pieces that build it (issue 16)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from test_ds_paths import fitted
from wmm_assist.learning.ds import (
    fit_lyapunov_matrix,
    fit_system_matrices,
    lyapunov_cosines,
    minimal_rotation,
    project_contracting,
)

NAMES = ["s_curve_2d", "arc_2d", "helix_3d", "carry_3d"]


def test_every_linear_system_satisfies_the_lyapunov_inequality():
    for name in NAMES + ["lift_1d"]:
        model, _, _ = fitted(name)
        P, r = model.P, model.rate
        assert np.all(np.linalg.eigvalsh(P) > 0.0)
        for A in model.A:
            Q = A.T @ P + P @ A + 2.0 * r * P
            scale = np.abs(A.T @ P).max() + r * np.abs(P).max()
            assert np.linalg.eigvalsh(0.5 * (Q + Q.T))[-1] <= 1e-9 * scale


@settings(max_examples=40, deadline=None)
@given(
    name=st.sampled_from(NAMES),
    u=st.lists(st.floats(-0.1, 1.1), min_size=3, max_size=3),
)
def test_converges_from_random_starts_in_the_demonstrated_region(name, u):
    model, demos, size = fitted(name)
    X = np.vstack([x for x, _ in demos])
    lo, hi = X.min(axis=0), X.max(axis=0)
    x0 = lo + np.asarray(u[: model.n_dims]) * (hi - lo)
    path, reached = model.rollout(x0, dt=0.01, max_time=120.0, tol=0.01 * size)
    assert reached
    assert np.all(np.isfinite(path))
    V = model.lyapunov(path)
    assert np.all(np.diff(V) <= 1e-12 * size**2)  # V decreases along the rollout


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(NAMES), seed=st.integers(0, 2**31), scale=st.floats(1e-3, 1e3))
def test_lyapunov_derivative_is_negative_everywhere(name, seed, scale):
    """``dV/dt = 2 (x - g)^T P f(x) <= -2 r V`` near, at the data and far from it."""
    model, _, size = fitted(name)
    rng = np.random.default_rng(seed)
    x = model.goal + scale * size * rng.normal(size=model.n_dims)
    e = x - model.goal
    vdot = 2.0 * e @ model.P @ model.velocity(x)
    assert vdot <= -2.0 * model.rate * (e @ model.P @ e) * (1.0 - 1e-6)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**31), d=st.integers(1, 4), rate=st.floats(0.0, 2.0))
def test_contracting_projection_is_the_euclidean_projection(seed, d, rate):
    rng = np.random.default_rng(seed)
    B = rng.normal(size=(3, d, d)) * 2.0
    Pj = project_contracting(B, rate)
    S = 0.5 * (Pj + Pj.transpose(0, 2, 1))
    assert np.all(np.linalg.eigvalsh(S)[:, -1] <= -rate + 1e-10)
    np.testing.assert_allclose(project_contracting(Pj, rate), Pj, atol=1e-10)  # idempotent
    # variational inequality of a projection onto a convex set: <B - Pj, C - Pj> <= 0
    for _ in range(5):
        C = project_contracting(rng.normal(size=(3, d, d)) * 3.0, rate)
        assert np.sum((B - Pj) * (C - Pj)) <= 1e-9


def test_constrained_least_squares_recovers_a_stable_system_exactly():
    """Data from one stable linear system (K = 1): the fit returns that A."""
    rng = np.random.default_rng(1)
    A_true = np.array([[-1.0, 2.0, 0.0], [-2.0, -0.5, 0.3], [0.0, -0.3, -0.8]])
    P = np.eye(3)
    E = rng.normal(size=(300, 3))
    A, info = fit_system_matrices(np.ones((300, 1)), E, E @ A_true.T, P, rate=0.1, ridge_rel=0.0)
    np.testing.assert_allclose(A[0], A_true, atol=1e-8)
    assert info["rms"] < 1e-8


def test_constrained_fit_of_an_unstable_system_is_the_nearest_stable_one():
    """Unstable data: the result satisfies the bound and beats the plain LS's projection."""
    rng = np.random.default_rng(2)
    A_true = np.array([[0.5, 1.0], [-1.0, 0.2]])  # sym part positive definite
    E = rng.normal(size=(200, 2))
    V = E @ A_true.T
    P = np.array([[2.0, 0.3], [0.3, 1.0]])
    A, info = fit_system_matrices(np.ones((200, 1)), E, V, P, rate=0.05, ridge_rel=0.0)
    Q = A[0].T @ P + P @ A[0] + 0.1 * P
    assert np.linalg.eigvalsh(Q)[-1] <= 1e-9
    assert info["rms"] >= info["rms_unconstrained"]
    # the constrained optimum is no worse than projecting A_true (a feasible point)
    L = np.linalg.cholesky(P)
    B_proj = project_contracting((L.T @ A_true @ np.linalg.inv(L.T))[None], 0.05)[0]
    A_proj = np.linalg.inv(L.T) @ B_proj @ L.T
    rms_proj = np.sqrt(np.mean((E @ A_proj.T - V) ** 2))
    assert info["rms"] <= rms_proj + 1e-9


def test_lyapunov_matrix_makes_an_elongated_spiral_decrease():
    """Samples of x' = A x with A stable but not contracting in the Euclidean metric."""
    A = np.array([[-0.2, 4.0], [-0.25, -0.2]])  # V = x^T P x decreases for P ~ diag(1, 16)
    rng = np.random.default_rng(3)
    E = rng.normal(size=(400, 2)) * [4.0, 1.0]
    V = E @ A.T
    assert np.mean(lyapunov_cosines(np.eye(2), E, V) >= 0.0) > 0.2  # Euclidean V fails
    P = fit_lyapunov_matrix(E, V, max_condition=100.0)
    assert np.all(lyapunov_cosines(P, E, V) < 0.0)
    assert np.isclose(np.linalg.eigvalsh(P)[-1], 1.0)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**31), d=st.integers(1, 5), flip=st.booleans())
def test_minimal_rotation_maps_a_onto_b(seed, d, flip):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=d)
    a /= np.linalg.norm(a)
    b = -a if flip else rng.normal(size=d)
    b /= np.linalg.norm(b)
    R = minimal_rotation(a, b)
    np.testing.assert_allclose(R @ a, b, atol=1e-9)
    np.testing.assert_allclose(R.T @ R, np.eye(d), atol=1e-9)
    if d > 1:
        assert np.isclose(np.linalg.det(R), 1.0)
