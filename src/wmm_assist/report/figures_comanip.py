"""Figures of the ``comanip`` experiment (paper Figs 15-20), one PNG each (matplotlib, Agg).

:func:`make_figures` takes, per mass key (``"1kg"``...), the learned model, the demonstrations,
their splits, the reproduction recording and the reproduction controller.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Ellipse  # noqa: E402

from ..learning.mixture.gmm import GaussianMixture  # noqa: E402
from ..skills.comanip import STEPS, step_data  # noqa: E402

_STEP_COLORS = {"lift": "tab:green", "carry": "tab:blue", "lower": "tab:orange"}


def _ellipse(ax, mean, cov, **kw) -> None:
    vals, vecs = np.linalg.eigh(cov)
    vals = np.maximum(vals, 0.0)
    angle = float(np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1])))
    w, h = 2.0 * 2.0 * np.sqrt(vals[1]), 2.0 * 2.0 * np.sqrt(vals[0])  # 2 sigma
    ax.add_patch(Ellipse(mean, w, h, angle=angle, fill=False, **kw))


def _gmm_2d(ax, gmm: GaussianMixture, i: int, j: int, color: str) -> None:
    for k in range(gmm.n_components):
        mu = gmm.means[k, [i, j]]
        cov = gmm.covariances[k][np.ix_([i, j], [i, j])]
        _ellipse(ax, mu, cov, color=color, lw=1.0)
        ax.plot(*mu, "+", color=color, ms=6)


def fig15_demonstrations(key: str, demos, splits, path: Path) -> Path:
    """Fig 15: tool displacement and demonstrator vertical force vs time, all demos."""
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for n, (rec, sp) in enumerate(zip(demos, splits, strict=True)):
        t = np.asarray(rec["t"])
        for a, ls in zip("xyz", ("-", "--", ":"), strict=True):
            d = np.asarray(rec[f"tool_{a}"]) - rec[f"tool_{a}"][0]
            axes[0].plot(t, d, ls, color=f"C{n}", lw=1.1, label=f"demo {n + 1} {a}" if n < 1 else
                         None)  # fmt: skip
        axes[1].plot(t, rec["demonstrator_fz"], color=f"C{n}", lw=1.0, label=f"demo {n + 1}")
        if n == 0:
            for s in STEPS:
                ta, tb = sp.times[s]
                for ax in axes:
                    ax.axvspan(ta, tb, color=_STEP_COLORS[s], alpha=0.08)
    axes[0].set_ylabel("tool displacement (m)\n(solid x, dashed y, dotted z)")
    axes[1].set_ylabel("demonstrator force f_z (N)")
    axes[1].set_xlabel("time (s)")
    axes[0].legend(fontsize=7, ncol=3)
    axes[1].legend(fontsize=7, ncol=4)
    axes[0].set_title(
        f"Demonstrations, {key} (shaded: automatic split, demo 1: lift / carry / lower)"
    )
    for ax in axes:
        ax.grid(alpha=0.3)
    return _save(fig, path)


def fig16_lift_lower_models(key: str, skill, demos, splits, path: Path) -> Path:
    """Fig 16: GMM in (dz, f_z) for lift and lower, and each Gaussian's weighted eq-25
    contribution ``w_k(z) K_k (mu_k - z)`` (their sum is ``f_est``). A least-squares ``K_k``
    (eq 26) of a Gaussian with little weight over the data is ill-conditioned (it can be
    thousands of N/m either sign); such Gaussians contribute large forces of opposite sign that
    cancel in the sum, which the bottom row shows."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    for col, step in enumerate(("lift", "lower")):
        ax = axes[0, col]
        for rec, sp in zip(demos, splits, strict=True):
            X = step_data(rec, sp, step)
            ax.plot(X[:, 0], X[:, 2], ".", ms=1.5, color="0.6")
        lo, hi = skill.spring_ranges[col]
        _gmm_2d(ax, skill.gmm(step), 0, 2, _STEP_COLORS[step])
        pad = 0.1 * (hi - lo)
        zz = np.linspace(lo - pad, hi + pad, 200)
        ax.set_xlim(zz[0], zz[-1])
        ax.plot(zz, [skill.f_est(step, z) for z in zz], "k-", lw=1.5,
                label="f_est(z), eq 25 (dz clamped to the data)")  # fmt: skip
        ax.set_xlabel("vertical displacement dz (m)")
        ax.set_ylabel("demonstrator force f_z (N)")
        ax.set_title(f"{step}: data, GMM (2 sigma), f_est")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        ax = axes[1, col]
        spring = skill.spring(step)
        w = spring.gmm.responsibilities(zz[:, None])  # eq-25 weights w_k(z), (N, K)
        contrib = w * spring.stiffness * (spring.gmm.means[:, 0] - zz[:, None])  # N
        for k in range(w.shape[1]):
            ax.plot(zz, contrib[:, k], lw=1.0,
                    label=f"k={k + 1}: K={spring.stiffness[k]:.0f} N/m")  # fmt: skip
        ax.plot(zz, contrib.sum(axis=1), "k--", lw=1.2, label="sum = f_est")
        worst = int(np.argmax(np.abs(spring.stiffness)))
        ax.text(0.02, 0.03, f"largest |K|: k={worst + 1}, {spring.stiffness[worst]:.0f} N/m, "
                f"peak weight {w[:, worst].max():.2f}", transform=ax.transAxes, fontsize=7,
                va="bottom")  # fmt: skip
        ax.set_xlabel("vertical displacement dz (m)")
        ax.set_ylabel("w_k(z) K_k (mu_k - z) (N)")
        ax.set_title(f"{step}: each Gaussian's eq-25 contribution")
        ax.legend(fontsize=6, ncol=2, loc="upper right")
        ax.grid(alpha=0.3)
    fig.suptitle(f"Lift and lower models, {key}")
    return _save(fig, path)


def fig17_carry_model(key: str, skill, demos, splits, path: Path) -> Path:
    """Fig 17: carrying GMM in x-xdot and y-ydot with the data."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, (i, j, name) in zip(axes, ((0, 2, "x"), (1, 3, "y")), strict=True):
        for rec, sp in zip(demos, splits, strict=True):
            X = step_data(rec, sp, "carry")
            ax.plot(X[:, i], X[:, j], ".", ms=1.5, color="0.6")
        _gmm_2d(ax, skill.carry_gmm, i, j, _STEP_COLORS["carry"])
        ax.set_xlabel(f"carry displacement d{name} (m)")
        ax.set_ylabel(f"velocity d{name}/dt (m/s)")
        ax.set_title(f"carry GMM, {name} (2 sigma ellipses)")
        ax.grid(alpha=0.3)
    fig.suptitle(f"Carrying model, {key}")
    return _save(fig, path)


def fig18_trajectories(learned: dict, config, path: Path) -> Path:
    """Fig 18: reproduced tool displacement vs time with the targets."""
    tg = config.targets
    fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    for n, (key, (_, _, _, rep, _)) in enumerate(learned.items()):
        t = np.asarray(rep["t"])
        for ax, a in zip(axes, "xyz", strict=True):
            ax.plot(t, np.asarray(rep[f"tool_{a}"]) - rep[f"tool_{a}"][0], color=f"C{n}",
                    label=key)  # fmt: skip
    for ax, a, lines in zip(axes, "xyz", ((tg[1],), (tg[2],), (tg[0], tg[0] - tg[3])),
                            strict=True):  # fmt: skip
        for v in lines:
            ax.axhline(v, color="k", ls="--", lw=0.8)
        ax.set_ylabel(f"{a} displacement (m)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title("Reproduction: tool trajectory (dashed: targets)")
    axes[2].set_xlabel("time (s)")
    return _save(fig, path)


def fig19_forces(learned: dict, path: Path) -> Path:
    """Fig 19: reproduced f_est vs the demonstrated force, by vertical displacement."""
    keys = list(learned)
    fig, axes = plt.subplots(len(keys), 2, figsize=(11, 3.2 * len(keys)), squeeze=False)
    for r, key in enumerate(keys):
        skill, demos, splits, rep, _ = learned[key]
        for c, (step, code) in enumerate((("lift", 1.0), ("lower", 3.0))):
            ax = axes[r, c]
            for n, (rec, sp) in enumerate(zip(demos, splits, strict=True)):
                a, b = sp.bounds(step)
                dz = np.abs(np.asarray(rec["tool_z"][a:b]) - rec["tool_z"][a])
                ax.plot(dz, rec["demonstrator_fz"][a:b], color="0.6", lw=0.8,
                        label="demonstrations" if n == 0 else None)  # fmt: skip
            m = np.flatnonzero(np.asarray(rep["ctrl_mode"]) == code)
            if m.size:
                dz = np.abs(np.asarray(rep["tool_z"][m]) - rep["tool_z"][m[0]])
                ax.plot(dz, rep["ctrl_f_est"][m], color="tab:red", lw=1.5,
                        label="reproduced f_est")  # fmt: skip
            # |dz|: both steps start at 0 and grow, so lift and lower share one axis direction
            ax.set_xlabel(f"|dz| since the {step} began (m; lower: distance moved down)")
            ax.set_ylabel("vertical force (N)")
            ax.set_title(f"{key}, {step}")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    fig.suptitle("Demonstrator force: demonstrated vs reproduced (eq 25)")
    return _save(fig, path)


def fig20_velocity_profiles(learned: dict, path: Path) -> Path:
    """Fig 20: GMR position-velocity profiles of the carry vs the demonstrations."""
    keys = list(learned)
    fig, axes = plt.subplots(len(keys), 2, figsize=(11, 3.2 * len(keys)), squeeze=False)
    for r, key in enumerate(keys):
        skill, demos, splits, rep, _ = learned[key]
        m = np.flatnonzero(np.asarray(rep["ctrl_mode"]) == 2.0)
        for c, a in enumerate("xy"):
            ax = axes[r, c]
            for n, (rec, sp) in enumerate(zip(demos, splits, strict=True)):
                X = step_data(rec, sp, "carry")
                ax.plot(X[:, c], X[:, 2 + c], color="0.6", lw=0.8,
                        label="demonstrations" if n == 0 else None)  # fmt: skip
            if m.size:
                d = np.asarray(rep[f"tool_{a}"][m]) - rep[f"tool_{a}"][m[0]]
                ax.plot(d, rep[f"tool_v{a}"][m], color="tab:red", lw=1.4, label="reproduced")
                ax.plot(d, rep[f"ctrl_v{a}_cmd"][m], color="tab:purple", lw=1.0, ls="--",
                        label="commanded (GMR + convergence)")  # fmt: skip
            ax.set_xlabel(f"carry displacement d{a} (m)")
            ax.set_ylabel("velocity (m/s)")
            ax.set_title(f"{key}, {a}")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    fig.suptitle("Carry: position-velocity profiles (GMR, eq 27)")
    return _save(fig, path)


def make_figures(learned: dict, config, out_dir: Path) -> list[Path]:
    """All six figures; Figs 15-17 for the heaviest mass run (Fig 15 is 5 kg in the paper)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    keys = list(learned)
    first = keys[0]
    heavy = keys[-1]
    skill, demos, splits, _, _ = learned[first]
    hs, hd, hsp, _, _ = learned[heavy]
    return [
        fig15_demonstrations(heavy, hd, hsp, out_dir / "fig15_demonstrations.png"),
        fig16_lift_lower_models(first, skill, demos, splits, out_dir / "fig16_lift_lower.png"),
        fig17_carry_model(first, skill, demos, splits, out_dir / "fig17_carry_gmm.png"),
        fig18_trajectories(learned, config, out_dir / "fig18_reproduction.png"),
        fig19_forces(learned, out_dir / "fig19_forces.png"),
        fig20_velocity_profiles(learned, out_dir / "fig20_velocity_profiles.png"),
    ]


def _save(fig, path: Path) -> Path:
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
