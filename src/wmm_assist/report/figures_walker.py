"""Figures of the walker experiments (paper Figs 6, 7, 8, 10, 11), matplotlib with Agg.

Each function takes recordings (and a learned model where needed), writes one PNG and returns
its path. Axes carry units; positions are the base's along world x (m).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..io.recording import Recording  # noqa: E402
from ..learning.dmp.gait import segment_gaits  # noqa: E402
from ..learning.dmp.gait_model import GaitModel  # noqa: E402

DPI = 120


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def fig6_coupling(
    proposed: Recording, conventional: Recording, lean_time: float, path: Path
) -> Path:
    """Fig 6: forces (f_x, f_z) and base position vs time, proposed vs conventional VAC."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    for col, (rec, title) in enumerate(
        ((proposed, "proposed VAC (with G_xz)"), (conventional, "conventional VAC"))
    ):
        t = rec["t"]
        ax = axes[0, col]
        ax.plot(t, rec["ctrl_fx_base"], label="$f_x$ (push)")
        ax.plot(t, rec["ctrl_fz_base"], label="$f_z$ (vertical)")
        ax.axvline(lean_time, color="k", ls=":", lw=1, label=f"lean harder ({lean_time:g} s)")
        ax.set_ylabel("force on the handles (N)")
        ax.set_title(title)
        ax.legend(loc="lower left", fontsize=8)
        ax.grid(alpha=0.3)
        ax = axes[1, col]
        ax.plot(t, rec["base_x"] - rec["base_x"][0], label="walker position x")
        ax.axvline(lean_time, color="k", ls=":", lw=1)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("position (m)")
        ax.legend(loc="upper left", fontsize=8)
        ax.grid(alpha=0.3)
    return _save(fig, path)


def rollout_gait(model: GaitModel, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """One gait reproduced by the learned DMP (eqs 10-11 with the training attractor).

    Starts from the averaged gait's initial position and velocity; returns times (s) and
    positions (m), shape (n,) each.
    """
    dp = model.params
    tau, a, b = dp.tau, dp.alpha_n, dp.beta_n
    s = np.linspace(0.0, model.t_demo, n)
    h = s[1] - s[0]
    md = model.m_demo
    sd = np.linspace(0.0, model.t_demo, md.size)
    v0 = float(np.gradient(md, sd)[0])
    f = model.forcing(s)
    if model.attractor == "moving":
        g = model.m_dot_ave * (s + tau / b)
    else:
        g = np.full(n, md[-1])
    m = np.empty(n)
    m[0], z = float(md[0]), tau * v0
    sub = 10
    for k in range(n - 1):  # explicit sub-stepped Euler; fine for a figure
        mk = m[k]
        for j in range(sub):
            gj = g[k] + (g[k + 1] - g[k]) * j / sub
            fj = f[k] + (f[k + 1] - f[k]) * j / sub
            z += h / sub * (a * (b * (gj - mk) - z) + fj) / tau
            mk += h / sub * z / tau
        m[k + 1] = mk
    return s, m


def fig7_gaits(demos: Sequence[Recording], model: GaitModel, path: Path, segment=None) -> Path:
    """Fig 7: (a) demonstrated trajectories; (b) the segmented gaits, resampled to one length,
    overlaid with their mean and the learned stride."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    u = np.linspace(0.0, 1.0, model.m_demo.size)
    n_gaits = 0
    for i, rec in enumerate(demos):
        t, x = rec["t"], rec["base_x"] - rec["base_x"][0]
        ax1.plot(t, x, label=f"demonstration {i + 1}")
        seg = segment_gaits(t, x, rec["base_vx"], segment)
        for t0, t1 in seg.bounds:
            ax1.axvline(t0, color="0.8", lw=0.6)
            g = np.interp(t0 + u * (t1 - t0), t, x) - np.interp(t0, t, x)
            ax2.plot(u * model.t_demo, g, color="0.6", lw=0.8)
            n_gaits += 1
    ax1.set_xlabel("time (s)")
    ax1.set_ylabel("walker position (m)")
    ax1.set_title("(a) demonstrated trajectories (grey: gait boundaries)")
    ax1.legend(fontsize=8)
    ax1.grid(alpha=0.3)
    ax2.plot(u * model.t_demo, model.m_demo, "k", lw=2, label="mean gait $m_{demo}$")
    s, m = rollout_gait(model)
    ax2.plot(s, m, "r:", lw=2.5, label="learned stride (DMP)")
    ax2.plot([], [], color="0.6", lw=0.8, label=f"{n_gaits} segmented gaits")
    ax2.set_xlabel("time in gait (s)")
    ax2.set_ylabel("position in gait (m)")
    ax2.set_title(
        f"(b) gaits: $T_{{demo}}$ = {model.t_demo:.3f} s, "
        f"$\\dot m_{{ave}}$ = {model.m_dot_ave:.4f} m/s"
    )
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    return _save(fig, path)


def attractor_trajectories(rec: Recording, m_dot_ave: float) -> dict[str, np.ndarray]:
    """The two moving origins of Fig 8: ``int m_dot_ave dt`` and ``int xdot_f dt`` (while
    Delta1 = 1), both from the DMP's start position (m)."""
    t = rec["t"]
    dt = np.diff(t, prepend=t[0])
    d1 = np.nan_to_num(rec["ctrl_dmp_delta1"])
    m0 = rec["base_x"][0]
    ave = m0 + np.cumsum(d1 * m_dot_ave * dt)
    xf = m0 + np.cumsum(d1 * rec["ctrl_vac_vx"] * dt)
    return {"ave": ave, "xf": xf}


def fig8_attractors(rec: Recording, model: GaitModel, path: Path) -> Path:
    """Fig 8: the moving attractor g, its two parts and the walker position."""
    t = rec["t"]
    tr = attractor_trajectories(rec, model.m_dot_ave)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    ax1.plot(t, tr["ave"], "--", label=r"$\int \dot m_{ave}\,dt$ (learned pace)")
    ax1.plot(t, tr["xf"], "-.", label=r"$\int \dot x_f\,dt$ (user's force, VAC)")
    ax1.plot(t, rec["ctrl_dmp_g"], label=r"attractor $g(\dot x_f)$ (eq 17)")
    ax1.plot(t, rec["base_x"], "k", lw=1.5, label="walker position")
    ax1.set_ylabel("position (m)")
    ax1.set_title("cooperative DMP in the personalisation phase")
    ax1.legend(fontsize=8)
    ax1.grid(alpha=0.3)
    ax2.plot(t, rec["ctrl_dmp_g"] - rec["base_x"], label="g - walker position (m, left)")
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("attractor lead g - walker position (m)", color="tab:blue")
    ax2.grid(alpha=0.3)
    ax3 = ax2.twinx()  # a velocity gets its own axis, never a shared "m, m/s"
    ax3.plot(t, rec["ctrl_vac_vx"], color="tab:orange", label=r"$\dot x_f$ (m/s, right)")
    ax3.set_ylabel(r"VAC velocity $\dot x_f$ (m/s)", color="tab:orange")
    lines = ax2.get_lines() + ax3.get_lines()
    ax2.legend(lines, [ln.get_label() for ln in lines], fontsize=8, loc="lower right")
    return _save(fig, path)


def fig10_compare(vac: Recording, dmp: Recording, path: Path) -> Path:
    """Fig 10: position, traction force and power for the VAC alone and the cooperative DMP."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for rec, label in ((vac, "VAC only"), (dmp, "cooperative DMP")):
        t = rec["t"]
        fx = rec["ctrl_fx_base"]
        axes[0].plot(t, rec["base_x"] - rec["base_x"][0], label=label)
        axes[1].plot(t, fx, label=label)
        axes[2].plot(t, fx * rec["base_vx"], label=label)
    axes[0].set_ylabel("position (m)")
    axes[1].set_ylabel("traction force $f_x$ (N)")
    axes[2].set_ylabel("power $f_x v_x$ (W)")
    axes[2].set_xlabel("time (s)")
    for ax in axes:
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    return _save(fig, path)


def fig11_emergency(
    rec: Recording,
    path: Path,
    trigger: float,
    stopped: float,
    release: float | None = None,
    barrier_only: Recording | None = None,
) -> Path:
    """Fig 11: position, forces, switches and speed around a stumble and a release; with
    ``barrier_only`` (the same scenario without the emergency brake) its speed is overlaid."""
    t = rec["t"]
    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    axes[0].plot(t, rec["base_x"] - rec["base_x"][0], "k", label="walker position")
    axes[0].set_ylabel("position (m)")
    axes[1].plot(t, rec["ctrl_fx_base"], label="$f_x$")
    axes[1].plot(t, rec["ctrl_fz_base"], label="$f_z$")
    axes[1].set_ylabel("force (N)")
    axes[2].step(t, rec["ctrl_dmp_delta1"], where="post", label=r"$\Delta_1$")
    axes[2].step(t, rec["ctrl_dmp_delta2"], where="post", label=r"$\Delta_2$ (emergency)")
    axes[2].set_ylabel("switch")
    axes[3].plot(t, np.hypot(rec["base_vx"], rec["base_vy"]), label="base speed")
    if barrier_only is not None:
        axes[3].plot(
            barrier_only["t"], np.hypot(barrier_only["base_vx"], barrier_only["base_vy"]),
            "--", lw=1, label="base speed, barrier only (no brake)",
        )  # fmt: skip
    axes[3].set_ylabel("speed (m/s)")
    axes[3].set_xlabel("time (s)")
    for ax in axes:
        ax.axvline(trigger, color="r", ls=":", lw=1)
        if np.isfinite(stopped):
            ax.axvline(stopped, color="g", ls=":", lw=1)
        if release is not None:
            ax.axvline(release, color="b", ls=":", lw=1)
        ax.grid(alpha=0.3)
    axes[0].plot([], [], "r:", label=f"f_z threshold crossed ({trigger:.2f} s)")
    axes[0].plot([], [], "g:", label=f"standing still ({stopped:.2f} s)")
    if release is not None:
        axes[0].plot([], [], "b:", label=f"user lets go ({release:.2f} s)")
    for ax in axes:
        ax.legend(fontsize=8, loc="upper left")
    return _save(fig, path)
