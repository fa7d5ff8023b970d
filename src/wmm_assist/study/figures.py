"""Figures of one person of a study, drawn from the recordings its scenarios saved (the
report's "worst people")."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def _shade_stops(ax, rec, label: str) -> None:
    """Grey spans where the walker is stopping or stopped (DMP latch or safety guard)."""
    from .walker import _stop_flag

    t = np.asarray(rec["t"])
    flag = _stop_flag(rec).astype(int)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], flag, [0]])))
    for k, (a, b) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
        ax.axvspan(t[a], t[min(b, t.size - 1)], color="0.85", zorder=0,
                   label=label if k == 0 else None)  # fmt: skip


def walker_figure(record_dir: Path, params: dict[str, Any]):
    """Four panels: handle force of the VAC and DMP walks, their speeds against the intent, the
    speed change, and the stumble / release run."""
    from matplotlib.figure import Figure

    from ..io.recording import Recording

    def load(name):
        p = record_dir / f"{name}.parquet"
        return Recording.load(p) if p.is_file() else None

    fig = Figure(figsize=(10, 6.5))
    axes = fig.subplots(2, 2)
    vac, dmp = load("vac_walk"), load("dmp_walk")
    ax = axes[0, 0]
    for rec, label in ((vac, "VAC"), (dmp, "DMP")):
        if rec is not None:
            ax.plot(rec["t"], rec["ctrl_fx_base"], lw=0.8, label=label)
    if dmp is not None:
        _shade_stops(ax, dmp, "DMP walker stopped")
    ax.axhline(-10.0, color="#c0392b", ls="--", lw=1, label="pull goal -10 N")
    ax.set(xlabel="time (s)", ylabel="handle force f_x (N)", title="walks: user's push")
    ax.legend(fontsize=7)
    ax = axes[0, 1]
    for rec, label in ((vac, "VAC"), (dmp, "DMP")):
        if rec is not None:
            ax.plot(rec["t"], rec["base_vx"], lw=0.8, label=f"walker ({label})")
    if dmp is not None:
        ax.plot(dmp["t"], dmp["user_v_intended"], "k:", lw=0.8, label="intended")
    ax.set(xlabel="time (s)", ylabel="speed (m/s)", title="walks: speed")
    ax.legend(fontsize=7)
    ax = axes[1, 0]
    rec = load("speed_change")
    if rec is not None:
        ax.plot(rec["t"], rec["base_vx"], lw=0.8, label="walker")
        ax.plot(rec["t"], rec["user_v_intended"], "k:", lw=0.8, label="intended")
        ax.legend(fontsize=7)
    ax.set(xlabel="time (s)", ylabel="speed (m/s)", title="speed change")
    ax = axes[1, 1]
    rec = load("stumble_release")
    if rec is not None:
        ax.plot(
            rec["t"], np.hypot(rec["base_vx"], rec["base_vy"]), lw=0.8, label="base speed (m/s)"
        )
        ax2 = ax.twinx()
        ax2.plot(rec["t"], rec["ctrl_fz_base"], color="#aa7733", lw=0.6, label="f_z (N)")
        ax2.set_ylabel("handle force f_z (N)")
        ax.legend(fontsize=7, loc="upper left")
    ax.set(xlabel="time (s)", ylabel="speed (m/s)", title="stumble, recovery, release")
    summary = ", ".join(
        f"{k} {params[k]:.3g}"
        for k in ("mean_speed", "gait_period", "arm_stiffness", "arm_damping", "body_mass")
        if isinstance(params.get(k), int | float)
    )
    fig.suptitle(summary, fontsize=9)
    fig.tight_layout()
    return fig


def comanip_figure(record_dir: Path, params: dict[str, Any]):
    """The reproduction: tool displacement per axis and the controller's mode, and the
    demonstrations' vertical tool position."""
    from matplotlib.figure import Figure

    from ..io.recording import Recording

    fig = Figure(figsize=(10, 3.6))
    a1, a2 = fig.subplots(1, 2)
    rep_path = record_dir / "reproduction.parquet"
    if rep_path.is_file():
        rep = Recording.load(rep_path)
        for axis in ("x", "y", "z"):
            a1.plot(rep["t"], rep[f"tool_{axis}"] - rep[f"tool_{axis}"][0], label=f"tool {axis}")
        if "ctrl_mode" in rep:
            a1b = a1.twinx()
            a1b.plot(rep["t"], rep["ctrl_mode"], "k:", lw=0.8)
            a1b.set_ylabel("mode (1 lift, 2 carry, 3 lower)")
        a1.legend(fontsize=7)
    a1.set(xlabel="time (s)", ylabel="displacement (m)", title="reproduction")
    for p in sorted(record_dir.glob("demo_*.parquet")):
        d = Recording.load(p)
        a2.plot(d["t"], d["tool_z"], lw=0.8, label=p.stem)
    a2.set(xlabel="time (s)", ylabel="tool z (m)", title="demonstrations")
    a2.legend(fontsize=7)
    mass = params.get("object_mass")
    fig.suptitle(f"object {mass:.2f} kg" if isinstance(mass, float) else "", fontsize=9)
    fig.tight_layout()
    return fig
