"""The learning API of the stable DS: inputs, errors, queries, files (issue 16)."""

from __future__ import annotations

import numpy as np
import pytest

from test_ds_paths import fitted, make_demos
from wmm_assist.core.errors import LearningError, ModelFileError, ParameterError
from wmm_assist.io.modelfile import load_model, save_model
from wmm_assist.learning.ds import Demonstration, DSParams, LpvDs, as_demonstrations, fit


def test_velocities_from_times_are_exact_on_a_quadratic_with_uneven_spacing():
    t = np.cumsum(np.r_[0.0, np.random.default_rng(0).uniform(0.005, 0.02, 99)])
    x = np.column_stack([3.0 * t**2 - t, 0.5 * t])
    demo = Demonstration.from_times(x, t)
    np.testing.assert_allclose(
        demo.velocities, np.column_stack([6.0 * t - 1.0, 0.5 + 0 * t]), atol=1e-9
    )


def test_times_and_velocities_inputs_give_the_same_model():
    demos, _ = make_demos("arc_2d", n=3)
    with_v = [Demonstration.from_times(x, t) for x, t in demos]
    pairs_v = [(d.positions, d.velocities) for d in with_v]
    a, b, c = fit(demos), fit(with_v), fit(pairs_v)
    q = np.array([0.1, 0.3])
    np.testing.assert_allclose(a.velocity(q), b.velocity(q), rtol=1e-12)
    np.testing.assert_allclose(a.velocity(q), c.velocity(q), rtol=1e-12)


def test_single_query_matches_the_batch_and_the_definition():
    model, demos, _ = fitted("helix_3d")
    X = np.vstack([x for x, _ in demos])[::37]
    batch = model.velocities(X)
    gam = model.weights(X)
    for x, v, g in zip(X, batch, gam, strict=True):
        np.testing.assert_allclose(model.velocity(x), v, rtol=1e-10, atol=1e-13)
        by_hand = np.einsum("k,kij->ij", g, model.A) @ (x - model.goal)
        np.testing.assert_allclose(v, by_hand, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(gam.sum(axis=1), 1.0)
    np.testing.assert_allclose(model.velocity(model.goal), 0.0, atol=1e-15)


def test_weights_are_the_gmm_position_responsibilities():
    model, demos, _ = fitted("s_curve_2d")
    X = np.vstack([x for x, _ in demos])[::11]
    np.testing.assert_allclose(model.weights(X), model.gmm.responsibilities(X), atol=1e-10)


def test_save_load_round_trip(tmp_path):
    model, _, _ = fitted("helix_3d")
    path = model.save(tmp_path / "skill")
    back = LpvDs.load(path)
    q = np.array([0.2, -0.1, 0.3])
    np.testing.assert_array_equal(back.velocity(q), model.velocity(q))
    np.testing.assert_array_equal(back.goal, model.goal)
    assert back.size == model.size and back.rate == model.rate
    assert back.info["n_demos"] == model.info["n_demos"]


def test_an_unstable_or_foreign_file_is_refused(tmp_path):
    model, _, _ = fitted("arc_2d")
    path = model.save(tmp_path / "m.npz")
    arrays, params, _ = load_model(path, "lpv_ds")
    arrays["A"] = arrays["A"] + 10.0 * np.eye(2)  # breaks A^T P + P A < 0
    save_model(tmp_path / "bad.npz", "lpv_ds", 1, arrays, params)
    with pytest.raises(ModelFileError, match="invalid dynamical system"):
        LpvDs.load(tmp_path / "bad.npz")
    model.gmm.save(tmp_path / "gmm.npz")
    with pytest.raises(ModelFileError, match="expected 'lpv_ds'"):
        LpvDs.load(tmp_path / "gmm.npz")


def test_bad_queries_raise_parameter_errors():
    model, _, _ = fitted("arc_2d")
    with pytest.raises(ParameterError, match="x.shape"):
        model.velocity(np.zeros(3))
    with pytest.raises(ParameterError, match="finite"):
        model.velocity(np.array([np.nan, 0.0]))
    with pytest.raises(ParameterError, match="goal"):
        model.velocity(np.zeros(2), goal=np.array([np.inf, 0.0]))
    with pytest.raises(ParameterError, match="dt"):
        model.rollout(np.zeros(2), dt=0.0)
    with pytest.raises(ParameterError, match="start"):
        model.retargeted(np.ones(2), start=np.ones(2))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"n_components": 0}, "n_components"),
        ({"rate_rel": 0.0}, "rate_rel"),
        ({"max_condition": 0.5}, "max_condition"),
        ({"lyapunov_margin": 1.0}, "lyapunov_margin"),
        ({"tube_gain": -1.0}, "tube_gain"),
        ({"smooth_window": -1}, "smooth_window"),
    ],
)
def test_params_are_validated(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        DSParams(**kwargs)


def test_bad_demonstrations_raise_clear_errors():
    t = np.linspace(0.0, 1.0, 50)
    x2 = np.column_stack([t, t**2])
    with pytest.raises(ParameterError, match="demos"):
        fit([])
    with pytest.raises(ParameterError, match="times"):
        fit([(x2, t[::-1])])
    with pytest.raises(ParameterError, match=r"demos\[1\]"):
        fit([(x2, t), (np.column_stack([t, t, t]), t)])
    with pytest.raises(ParameterError, match="smooth_window"):
        as_demonstrations([(x2, t)], smooth_window=4)
    with pytest.raises(LearningError, match="do not move"):
        fit([(np.zeros((50, 2)), t)])
    with pytest.raises(LearningError, match="too few"):
        fit([(x2[:10], t[:10])], DSParams(n_components=8))
    with pytest.raises(ParameterError, match="goal"):
        fit([(x2, t)], goal=np.zeros(3))


def test_smoothing_reduces_velocity_noise():
    demos, size = make_demos("s_curve_2d", n=1, noise=3e-3)
    x, t = demos[0]
    clean = make_demos("s_curve_2d", n=1, noise=0.0)[0][0][0]
    ref = np.gradient(clean, t, axis=0)
    raw = Demonstration.from_times(x, t).velocities
    smooth = Demonstration.from_times(x, t, smooth_window=15).velocities
    assert np.sqrt(np.mean((smooth - ref) ** 2)) < 0.5 * np.sqrt(np.mean((raw - ref) ** 2))
