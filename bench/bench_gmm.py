"""GMM fit, GMR query and virtual-spring force, side by side with scikit-learn and gmr.

- ``gmm_fit``: EM on 2000 x 4 carrying-like demonstration data (x, y, xdot, ydot), K = 12, against
  ``sklearn.mixture.GaussianMixture`` with the same tol / max_iter / reg_covar / seed and
  k-means initialisation. The mean log-likelihoods of both fits are printed.
- ``gmr_query``: one position (x, y) -> velocity (xdot, ydot) query, K = 12, against
  ``gmr.GMM.predict`` on the same mixture.
- ``gmr_batch``: 1000 queries at once, same peer.
- ``spring_force``: eq 25 for one position z (K = 10), no peer.
"""

from __future__ import annotations

import numpy as np

from harness import Case
from wmm_assist.learning.mixture.gmm import GMMParams, fit_gmm
from wmm_assist.learning.mixture.gmr import GMR
from wmm_assist.learning.mixture.springs import fit_stiffness

N_DEMOS, N_PER_DEMO, K = 4, 500, 12
TOL, MAX_ITER, REG, SEED = 1e-3, 100, 1e-6, 0


def carry_demonstrations(seed: int = 0) -> np.ndarray:
    """Four noisy minimum-jerk carries to about (0.9, -1.35) m: rows (x, y, xdot, ydot)."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(N_DEMOS):
        T = rng.uniform(4.0, 6.0)
        s = np.linspace(0.0, 1.0, N_PER_DEMO)
        goal = np.array([0.9, -1.35]) * rng.uniform(0.95, 1.05, 2)
        pos = goal * (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None]
        vel = goal * ((30 * s**2 - 60 * s**3 + 30 * s**4) / T)[:, None]
        rows.append(np.hstack([pos, vel]) + rng.normal(0.0, 0.005, (N_PER_DEMO, 4)))
    return np.vstack(rows)


def lift_demonstrations(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Vertical position z (m) and demonstrator force (N) of four 16 cm lifts."""
    rng = np.random.default_rng(seed)
    s = np.tile(np.linspace(0.0, 1.0, 400), 4)
    z = 0.16 * (10 * s**3 - 15 * s**4 + 6 * s**5) + rng.normal(0.0, 0.002, s.size)
    f = 5.0 + 40.0 * np.sin(np.pi * s) + rng.normal(0.0, 0.5, s.size)
    return z, f


def cases() -> list[Case]:
    from gmr import GMM as PeerGMM
    from sklearn.mixture import GaussianMixture as SkGMM

    X = carry_demonstrations()
    params = GMMParams(n_components=K, reg_covar=REG, tol=TOL, max_iter=MAX_ITER, seed=SEED)

    def ours_fit():
        return fit_gmm(X, params)

    def sk_fit():
        return SkGMM(
            n_components=K,
            covariance_type="full",
            tol=TOL,
            reg_covar=REG,
            max_iter=MAX_ITER,
            init_params="kmeans",
            random_state=SEED,
        ).fit(X)

    model, sk = ours_fit(), sk_fit()
    ll_ours, ll_sk = model.score(X), float(sk.score(X))
    print(
        f"gmm_fit data {X.shape}, K={K}: mean log-likelihood ours {ll_ours:.5f} "
        f"({model.n_iter_} it, converged {model.converged_}), scikit-learn {ll_sk:.5f} "
        f"({sk.n_iter_} it); relative difference {abs(ll_ours - ll_sk) / abs(ll_sk):.2%}",
        flush=True,
    )

    gmr = GMR(model, [0, 1], [2, 3])
    peer = PeerGMM(
        K,
        priors=np.array(model.priors),
        means=np.array(model.means),
        covariances=np.array(model.covariances),
    )
    x = X[700, :2] + 0.002
    x_peer = x[None, :]
    idx = np.array([0, 1])
    Q = X[::2, :2][:1000]
    diff = float(np.max(np.abs(gmr.predict(Q) - peer.predict(idx, Q))))
    print(f"gmr vs gmr.GMM.predict on 1000 queries: max |difference| {diff:.2e} m/s", flush=True)

    z, f = lift_demonstrations()
    lift = fit_gmm(np.column_stack([z, f]), GMMParams(n_components=10, seed=SEED))
    spring = fit_stiffness(lift, np.column_stack([z, f]), [0], f)
    zq = np.array([0.07])

    return [
        Case(
            "gmm_fit",
            ours_fit,
            unit="us",
            peer="sklearn GaussianMixture",
            peer_fn=sk_fit,
            repeats=10,
        ),
        Case(
            "gmr_query",
            lambda: gmr.query(x),
            unit="us",
            peer="gmr GMM.predict",
            peer_fn=lambda: peer.predict(idx, x_peer),
            repeats=5000,
        ),
        Case(
            "gmr_batch",
            lambda: gmr.predict(Q),
            unit="us",
            peer="gmr GMM.predict (1000)",
            peer_fn=lambda: peer.predict(idx, Q),
            repeats=400,
        ),
        Case("spring_force", lambda: spring.force(zq), unit="us", repeats=5000),
    ]
