"""Figures of the ``capability`` experiment (paper Figs 12-13, and the optimisation history).

Each function takes the experiment's series (:class:`~wmm_assist.io.recording.Recording`) and
writes one PNG (matplotlib, Agg backend); :func:`make_figures` writes all three.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..io.recording import Recording  # noqa: E402

_COLORS = {"initial": "tab:blue", "final": "tab:red"}


def _base_outline(base, size, bottom, view: str) -> tuple[np.ndarray, np.ndarray]:
    """Outline of the chassis box in the side (x-z) or top (x-y) view, m."""
    x, y, yaw = base
    hl, hw, h = size[0] / 2, size[1] / 2, size[2]
    c, s = math.cos(yaw), math.sin(yaw)
    corners = np.array([[hl, hw], [hl, -hw], [-hl, -hw], [-hl, hw], [hl, hw]])
    world = np.column_stack((x + c * corners[:, 0] - s * corners[:, 1],
                             y + s * corners[:, 0] + c * corners[:, 1]))  # fmt: skip
    if view == "top":
        return world[:, 0], world[:, 1]
    lo, hi = world[:, 0].min(), world[:, 0].max()
    return np.array([lo, hi, hi, lo, lo]), np.array(
        [bottom, bottom, bottom + h, bottom + h, bottom]
    )


def plot_configurations(conf: Recording, path: Path) -> Path:
    """Fig 12: initial vs optimised configuration, side view (x-z) and top view (x-y)."""
    meta = conf.metadata
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8))
    for ax, view, (a, b) in ((axes[0], "side", ("x", "z")), (axes[1], "top", ("x", "y"))):
        for name in ("initial", "final"):
            col = _COLORS[name]
            ox, oy = _base_outline(meta[f"{name}_base"], meta["chassis_size"],
                                   meta["chassis_bottom"], view)  # fmt: skip
            ax.plot(ox, oy, color=col, lw=1.2, ls="--")
            ax.plot(conf[f"{name}_{a}"][1:], conf[f"{name}_{b}"][1:], "-o", color=col, ms=4,
                    label=f"{name} configuration")  # fmt: skip
        tx, tb = conf[f"final_{a}"][-2], conf[f"final_{b}"][-2]
        ax.plot([tx], [tb], marker="*", ms=14, color="k", ls="none", label="tool (held)")
        ax.set_xlabel(f"world {a} (m)")
        ax.set_ylabel(f"world {b} (m)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.set_title("side view (x-z)" if view == "side" else "top view (x-y)")
    axes[0].axhline(0.0, color="0.4", lw=0.8)
    axes[0].legend(loc="upper left", fontsize=8)
    fig.suptitle("WMM configuration before and after null-space optimisation (cf. paper Fig 12)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_joint_torques(holds: Mapping[str, Recording], limits, path: Path) -> Path:
    """Fig 13: joint torques over time for both configurations, limits dashed (joints 1-4) and
    dotted (joints 5-7), payload shaded."""
    limits = np.asarray(limits, dtype=float)
    fig, axes = plt.subplots(2, 1, figsize=(10, 7.5), sharex=True)
    cmap = plt.get_cmap("tab10")
    for ax, name in zip(axes, ("initial", "final"), strict=True):
        rec = holds[name]
        t = rec["t"]
        m = rec["payload_kg"]
        _shade_payload(ax, t, m)
        for i in range(7):
            ax.plot(t, rec[f"tau_{i + 1}"], color=cmap(i), lw=1.1, label=f"joint {i + 1}")
        for lim, ls in ((limits[0], "--"), (limits[4], ":")):
            ax.axhline(lim, color="k", ls=ls, lw=0.8)
            ax.axhline(-lim, color="k", ls=ls, lw=0.8)
        ax.set_ylabel("joint torque (Nm)")
        ax.set_ylim(-1.25 * limits[0], 1.3 * limits[0])  # room above the limit for the labels
        ax.set_title(
            f"{name} configuration (limits: dashed {limits[0]:g} Nm joints 1-4, "
            f"dotted {limits[4]:g} Nm joints 5-7)"
        )
        ax.grid(alpha=0.3)
        if t[-1] < holds["final"]["t"][-1] - 0.1:
            ax.axvline(t[-1], color="tab:red", lw=1.0)
            ax.text(t[-1], 0.0, " run stopped (sag)", color="tab:red", fontsize=8)
    axes[0].legend(ncol=4, fontsize=8, loc="lower left")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Arm joint torques with payloads at the tool (shaded, mass in kg; cf. Fig 13)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _shade_payload(ax, t, mass) -> None:
    on = mass > 0
    if not on.any():
        return
    edges = np.flatnonzero(np.diff(np.concatenate(([0], on.astype(int), [0]))))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        t0, t1 = t[a], t[min(b, len(t) - 1)]
        ax.axvspan(t0, t1, color="0.85", zorder=0)
        # in axes coordinates above the +limit line (the y range leaves 1.25..1.3 x limit)
        ax.text(0.5 * (t0 + t1), 0.985, f"payload {mass[a:b].max():g} kg", ha="center",
                va="top", transform=ax.get_xaxis_transform(), fontsize=8,
                bbox={"facecolor": "0.85", "edgecolor": "none", "pad": 1.0})  # fmt: skip


def plot_optimisation(hist: Recording, path: Path) -> Path:
    """sigma, sigma1, sigma2, weighted torque and tool drift over the optimisation."""
    t = hist["t"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    ax = axes[0]
    ax.plot(t, hist["sigma"], color="k", label="sigma = w1 sigma1 - w2 sigma2")
    ax.plot(t, hist["sigma1"], color="tab:blue", label="sigma1 (eq 7), 1/m^2")
    ax.plot(t, hist["sigma2"], color="tab:orange", label="sigma2 (eq 8), N^2/rho")
    ax.set_ylabel("cost (-)")
    ax.legend(fontsize=8)
    ax = axes[1]
    mass = hist.metadata.get("metric_mass_kg", 1.0)
    ax.plot(t, hist["weighted_torque"], color="tab:green",
            label=f"weighted joint torque, {mass:g} kg at the tool")  # fmt: skip
    ax.set_ylabel("weighted torque (Nm)")
    ax.legend(fontsize=8)
    ax = axes[2]
    ax.plot(t, 1e3 * hist["pos_drift"], color="tab:purple", label="tool position drift")
    ax.plot(t, 1e3 * hist["rot_drift"], color="tab:brown", label="tool rotation drift (mrad)")
    ax.set_ylabel("drift (mm, mrad)")
    ax.set_xlabel("optimisation time (s)")
    ax.legend(fontsize=8)
    for a in axes:
        a.grid(alpha=0.3)
    fig.suptitle("Null-space optimisation of the force capability (eqs 6-9)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def make_figures(series: Mapping[str, Recording], config, limits, out_dir: Path) -> list[Path]:
    """All three figures into ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    holds = {"initial": series["hold_initial"], "final": series["hold_final"]}
    return [
        plot_configurations(series["configurations"], out_dir / "fig12_configurations.png"),
        plot_joint_torques(holds, limits, out_dir / "fig13_joint_torques.png"),
        plot_optimisation(series["optimisation"], out_dir / "optimisation_history.png"),
    ]
