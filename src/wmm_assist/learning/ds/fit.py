"""Fit a stable LPV dynamical system to demonstrations (LPV-DS with a P-QLF, SDP-free).

Steps (docs/equations.md, "Convergent motion generation (issue 16)"):

1. velocities from times if needed (:mod:`.demos`); goal ``g`` = mean final position unless
   given; ``size`` = bounding-box diagonal of all positions;
2. samples at rest away from the goal (a start) are left out; a GMM
   (``wmm_assist.learning.mixture.gmm.fit_gmm``) on the positions (optionally stacked with
   scaled velocities, ``velocity_weight``) gives the mixing weights ``gamma_k`` (its position
   marginal);
3. ``P`` of the Lyapunov function (:func:`.lyapunov.fit_lyapunov_matrix`) on the samples away from
   the goal and from rest;
4. ``A_k`` by stability-constrained least squares (:func:`.lpv.fit_system_matrices`) on the
   samples plus path-attracting "tube" samples (``tube_width_rel``, ``tube_gain``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.errors import LearningError, ParameterError
from ...core.validation import finite_array, in_range, nonnegative, positive, positive_int
from ..mixture.gmm import GMMParams, fit_gmm
from .demos import as_demonstrations, bounding_box_diagonal, normal_directions
from .lpv import fit_system_matrices
from .lyapunov import fit_lyapunov_matrix, lyapunov_cosines
from .model import LpvDs

__all__ = ["DSParams", "fit"]


@dataclass(frozen=True)
class DSParams:
    """Parameters of :func:`fit`.

    Attributes
    ----------
    n_components : int
        Number of linear systems / Gaussians ``K``.
    velocity_weight : float
        Weight of the scaled velocities in the GMM's features (0: positions only).
    reg_covar_rel : float
        GMM covariance regularisation as a fraction of ``size`` (added: ``(reg_covar_rel size)^2``).
    rate_rel : float
        Guaranteed contraction rate ``r`` in units of ``median speed / size`` (> 0).
    max_condition : float
        Largest eigenvalue ratio of ``P`` (1 gives ``P = I``, the Euclidean distance).
    lyapunov_margin : float
        Cosine margin the fit of ``P`` asks for, in [0, 1).
    min_distance_rel, min_speed_rel : float
        A sample counts as at rest when it is slower than ``min_speed_rel`` times the median
        speed or nearer than ``min_distance_rel size`` to its demonstration's first sample. Rest
        samples (a start) are left out of every fit unless they are within
        ``min_distance_rel size`` of the goal; those near the goal are left out of the fit of
        ``P`` only (there the direction is noise).
    ridge_rel : float
        Ridge on the system matrices, relative to the normal matrix's mean diagonal.
    tube_width_rel, tube_gain : float
        Path-attracting samples for the least squares: every moving sample ``(x, v)`` is joined
        by ``(x +- w u, v -+ kappa w u)`` for each unit normal ``u`` of ``v``, with
        ``w = tube_width_rel size`` and ``kappa = tube_gain median speed / size`` (1/s), so the
        field also pulls a state that is off the path back towards it. 0 for either: off.
    smooth_window : int
        Savitzky-Golay window (odd samples, 0 = off) for velocities computed from times.
    max_iter : int
        Cap on the constrained least-squares iterations.
    seed : int
        Seed of the GMM's k-means initialisation.
    """

    n_components: int = 10
    velocity_weight: float = 0.0
    reg_covar_rel: float = 0.05
    rate_rel: float = 0.05
    max_condition: float = 100.0
    lyapunov_margin: float = 0.2
    min_distance_rel: float = 0.02
    min_speed_rel: float = 0.1
    ridge_rel: float = 1e-6
    tube_width_rel: float = 0.01
    tube_gain: float = 3.0
    smooth_window: int = 0
    max_iter: int = 2000
    seed: int = 0

    def __post_init__(self):
        positive_int("n_components", self.n_components)
        nonnegative("velocity_weight", self.velocity_weight)
        positive("reg_covar_rel", self.reg_covar_rel)
        positive("rate_rel", self.rate_rel)
        in_range("max_condition", self.max_condition, 1.0, 1e8)
        in_range("lyapunov_margin", self.lyapunov_margin, 0.0, 1.0, high_open=True)
        in_range("min_distance_rel", self.min_distance_rel, 0.0, 1.0, high_open=True)
        in_range("min_speed_rel", self.min_speed_rel, 0.0, 1.0, high_open=True)
        nonnegative("ridge_rel", self.ridge_rel)
        in_range("tube_width_rel", self.tube_width_rel, 0.0, 1.0)
        nonnegative("tube_gain", self.tube_gain)
        positive_int("smooth_window", self.smooth_window, minimum=0)
        positive_int("max_iter", self.max_iter)
        positive_int("seed", self.seed, minimum=0)


def fit(demos, params: DSParams = DSParams(), goal=None) -> LpvDs:
    """Learn a globally stable DS from ``demos`` (see :func:`.demos.as_demonstrations`).

    ``goal`` (D,) is the attractor (default: the mean of the demonstrations' last positions).

    Raises
    ------
    ParameterError
        Malformed demonstrations, params or goal.
    LearningError
        Demonstrations that do not move, or too few samples for ``n_components``.
    """
    if not isinstance(params, DSParams):
        raise ParameterError("params", params, "a DSParams")
    demos = as_demonstrations(demos, params.smooth_window)
    X = np.vstack([d.positions for d in demos])
    V = np.vstack([d.velocities for d in demos])
    n, d = X.shape
    g = np.mean([dm.positions[-1] for dm in demos], axis=0)
    if goal is not None:
        g = finite_array("goal", goal, (d,))
    start = np.mean([dm.positions[0] for dm in demos], axis=0)
    size = bounding_box_diagonal(np.vstack([X, g]))
    speed = np.linalg.norm(V, axis=1)
    v_med = float(np.median(speed))
    if not (size > 0.0 and v_med > 0.0):
        raise LearningError("the demonstrations do not move (zero extent or zero speed)")
    if n < 2 * params.n_components:
        raise LearningError(
            f"{n} samples are too few for n_components={params.n_components} (need >= {2 * params.n_components})"
        )
    # samples at rest away from the goal (a demonstration's start) ask for f = 0 there, which no
    # stable field can give, and crowd the GMM (minimum-jerk starts dwell): both fits leave them
    # out; those at rest near the goal are kept
    E = X - g
    dist = np.linalg.norm(E, axis=1)
    from_start = np.concatenate(
        [np.linalg.norm(dm.positions - dm.positions[0], axis=1) for dm in demos]
    )
    moving = (speed > params.min_speed_rel * v_med) & (from_start > params.min_distance_rel * size)
    used = moving | (dist <= params.min_distance_rel * size)
    if np.count_nonzero(used) < 2 * params.n_components:
        raise LearningError(
            f"{np.count_nonzero(used)} moving samples are too few for "
            f"n_components={params.n_components} (need >= {2 * params.n_components})"
        )
    # 2. mixing weights
    feats = X[used]
    if params.velocity_weight > 0.0:
        feats = np.hstack([feats, V[used] * (params.velocity_weight * size / v_med)])
    reg = (params.reg_covar_rel * size) ** 2
    gp = GMMParams(n_components=params.n_components, reg_covar=reg, seed=params.seed)
    joint = fit_gmm(feats, gp)
    gmm = joint.marginal(np.arange(d)) if feats.shape[1] > d else joint
    # 3. Lyapunov matrix
    keep = moving & (dist > params.min_distance_rel * size)
    if not np.any(keep):
        raise LearningError("no demonstration sample is both away from the goal and moving")
    P = fit_lyapunov_matrix(E[keep], V[keep], params.max_condition, params.lyapunov_margin)
    cos = lyapunov_cosines(P, E[keep], V[keep])
    # 4. system matrices
    rate = params.rate_rel * v_med / size
    model0 = LpvDs(
        gmm, np.broadcast_to(-rate * np.eye(d), (gmm.n_components, d, d)), P, g, start, size, rate
    )
    Xf, Vf = X[used], V[used]
    if d > 1 and params.tube_width_rel > 0.0 and params.tube_gain > 0.0:
        width = params.tube_width_rel * size
        kappa = params.tube_gain * v_med / size
        U = normal_directions(V[keep]).reshape(-1, d) * width  # (n (D-1), D)
        Xk = np.repeat(X[keep], d - 1, axis=0)
        Vk = np.repeat(V[keep], d - 1, axis=0)
        Xf = np.vstack([Xf, Xk + U, Xk - U])
        Vf = np.vstack([Vf, Vk - kappa * U, Vk + kappa * U])
    gamma = model0.weights(Xf)
    A, info = fit_system_matrices(gamma, Xf - g, Vf, P, rate, params.ridge_rel, params.max_iter)
    info.update(
        n_demos=len(demos),
        n_samples=n,
        n_used=int(np.count_nonzero(used)),
        lyapunov_violations=float(np.mean(cos >= 0.0)),
        speed_median=v_med,
    )
    return LpvDs(gmm, A, P, g, start, size, rate, info)
