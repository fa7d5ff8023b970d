"""Learned stable DS (issue 16) on curved 2-D / 3-D paths and straight min-jerk moves.

Each case has 3-5 noisy demonstrations: the reference curve timed by a minimum-jerk profile
(duration +-10 %), a start offset that fades out along the path, and white position noise
(0.1 % of the size). Velocities come from the times (no smoothing).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from scipy.spatial import cKDTree

from wmm_assist.learning.ds import DSParams, as_demonstrations, fit
from wmm_assist.learning.mixture.gmm import GMMParams, fit_gmm
from wmm_assist.learning.mixture.gmr import GMR


def minjerk(s):
    return 10 * s**3 - 15 * s**4 + 6 * s**5


CURVES = {
    # S-curve in the plane (m)
    "s_curve_2d": lambda s: np.column_stack([s, 0.25 * np.sin(2 * np.pi * s)]),
    # half circle of radius 0.5 m
    "arc_2d": lambda s: np.column_stack([0.5 * np.cos(np.pi * s), 0.5 * np.sin(np.pi * s)]),
    # three quarters of a helix turn, radius 0.3 m, rising 0.4 m
    "helix_3d": lambda s: np.column_stack(
        [0.3 * np.cos(1.5 * np.pi * s), 0.3 * np.sin(1.5 * np.pi * s), 0.4 * s]
    ),
    # the co-manipulation shapes: a carry in 3-D and a 16 cm lift in 1-D
    "carry_3d": lambda s: np.outer(s, [0.9, -1.35, 0.0]),
    "lift_1d": lambda s: (0.16 * s)[:, None],
}


def make_demos(name, n=4, seed=0, duration=3.0, hz=100.0, noise=1e-3, offset=0.04):
    """``n`` demonstrations ``(positions (T, D), times (T,))`` of ``CURVES[name]``."""
    curve = CURVES[name]
    rng = np.random.default_rng(seed)
    ref = curve(np.linspace(0.0, 1.0, 400))
    size = float(np.linalg.norm(np.ptp(ref, axis=0)))
    out = []
    for _ in range(n):
        T = duration * rng.uniform(0.9, 1.1)
        t = np.arange(0.0, T + 1e-9, 1.0 / hz)
        x = curve(minjerk(t / T))
        delta = rng.normal(0.0, offset * size, x.shape[1])
        x = x + np.outer(1.0 - minjerk(np.clip(t / (0.7 * T), 0.0, 1.0)), delta)
        out.append((x + rng.normal(0.0, noise * size, x.shape), t))
    return out, size


@cache
def fitted(name, n=4, seed=0):
    demos, size = make_demos(name, n=n, seed=seed)
    return fit(demos, DSParams()), demos, size


def path_size(x):
    return float(np.linalg.norm(np.ptp(x, axis=0)))


def closest_mean(a, b):
    """Mean over the rows of ``a`` of the distance to the closest row of ``b``."""
    return float(np.mean(cKDTree(b).query(a)[0]))


CASES = [("s_curve_2d", 4, 0), ("s_curve_2d", 3, 1), ("arc_2d", 5, 0), ("arc_2d", 3, 2),
         ("helix_3d", 4, 0), ("helix_3d", 3, 4), ("helix_3d", 5, 1), ("carry_3d", 4, 0),
         ("lift_1d", 4, 0)]  # fmt: skip


@pytest.mark.parametrize(("name", "n", "seed"), CASES)
def test_reaches_the_end_and_follows_each_demonstration(name, n, seed):
    model, demos, _ = fitted(name, n, seed)
    for x, _t in demos:
        size = path_size(x)
        path, reached = model.rollout(x[0], dt=0.01, max_time=30.0, tol=0.005 * size)
        assert reached
        assert np.linalg.norm(path[-1] - x[-1]) <= 0.02 * size
        assert closest_mean(path, x) <= 0.03 * size  # stays on the demonstrated path
        assert closest_mean(x, path) <= 0.03 * size  # ... and covers all of it (no shortcut)


@pytest.mark.parametrize("name", ["carry_3d", "lift_1d"])
def test_point_to_point_min_jerk_move_is_reproduced(name):
    model, demos, size = fitted(name)
    durations = [t[-1] for _x, t in demos]
    for x, _t in demos:
        path, reached = model.rollout(x[0], dt=0.01, max_time=30.0, tol=0.02 * size)
        assert reached
        # monotone approach along the line, done within twice the demonstrated duration
        dist = np.linalg.norm(path - model.goal, axis=1)
        assert np.all(np.diff(dist) <= 1e-12 * size)
        assert (len(path) - 1) * 0.01 <= 2.0 * max(durations)
        # every point (not just on average) within 3 % of the demonstration
        assert np.max(cKDTree(x).query(path)[0]) <= 0.03 * size


@pytest.mark.parametrize("name", ["s_curve_2d", "arc_2d", "helix_3d", "carry_3d"])
def test_plain_gmr_on_the_same_data_does_not_stop_at_the_goal(name):
    """Why the DS: GMR position -> velocity passes near the goal, then drifts off or runs away."""
    model, demos, size = fitted(name)
    D = as_demonstrations(demos)
    X = np.vstack([d.positions for d in D])
    V = np.vstack([d.velocities for d in D])
    d = X.shape[1]
    gmm = fit_gmm(np.hstack([X, V]), GMMParams(n_components=10, reg_covar=(0.01 * size) ** 2))
    gmr = GMR(gmm, list(range(d)), list(range(d, 2 * d)))
    for dm in D:
        x = dm.positions[0].copy()
        for _ in range(3000):  # 30 s of Euler steps of 10 ms
            x = x + 0.01 * gmr.query(x)
        assert np.linalg.norm(x - model.goal) > 0.05 * size  # GMR: ends far from the goal
        path, _ = model.rollout(dm.positions[0], dt=0.01, max_time=30.0, tol=1e-4 * size)
        assert np.linalg.norm(path[-1] - model.goal) <= 0.02 * size  # the DS: at the goal


@pytest.mark.parametrize("name", ["s_curve_2d", "helix_3d"])
def test_translated_goal_is_reached_along_the_shifted_path(name):
    model, demos, size = fitted(name)
    shift = np.linspace(0.3, -0.2, model.n_dims) * size
    new_goal = model.goal + shift
    for x, _t in demos:
        path, reached = model.rollout(x[0] + shift, goal=new_goal, dt=0.01, max_time=30.0)
        assert reached
        assert np.linalg.norm(path[-1] - new_goal) <= 0.02 * size
        assert closest_mean(path, x + shift) <= 0.03 * size
    # the retargeted model is the same field
    moved = model.retargeted(new_goal)
    rng = np.random.default_rng(0)
    for q in rng.uniform(-1.0, 1.0, (20, model.n_dims)) * size + model.goal:
        np.testing.assert_allclose(
            moved.velocity(q), model.velocity(q, goal=new_goal), rtol=1e-9, atol=1e-12
        )


@pytest.mark.parametrize("name", ["s_curve_2d", "arc_2d", "helix_3d"])
def test_similarity_retarget_reaches_a_new_goal_with_the_same_shape(name):
    """New start/goal: the demonstrated shape rotated and scaled onto goal - start."""
    from wmm_assist.learning.ds import minimal_rotation

    model, demos, size = fitted(name)
    d = model.n_dims
    d0 = model.goal - model.start
    if d == 2:
        c, s = np.cos(0.8), np.sin(0.8)
        R = np.array([[c, -s], [s, c]])
    else:
        R = minimal_rotation(d0 / np.linalg.norm(d0), np.array([0.0, 0.6, 0.8]))
    scale = 1.5
    new_start = np.full(d, 0.7)
    new_goal = new_start + scale * (R @ d0)
    moved = model.retargeted(new_goal, start=new_start)
    assert np.all(moved.stability_margins(moved.A, moved.P) <= -moved.rate * (1 - 1e-6))
    M = scale * minimal_rotation(d0 / np.linalg.norm(d0), R @ d0 / np.linalg.norm(R @ d0))
    for x, _t in demos:
        mapped = new_goal + (x - model.goal) @ M.T  # the demonstration carried by the map
        path, reached = moved.rollout(mapped[0], dt=0.01, max_time=40.0)
        assert reached
        assert np.linalg.norm(path[-1] - new_goal) <= 0.02 * moved.size
        assert closest_mean(path, mapped) <= 0.03 * path_size(mapped)
