"""``wmm-assist import-bag``: ROS 1/2 bags -> the recording schema."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import (
    app,
)
from .outputs import OutputExistsError


def _topic(value: str) -> str | None:
    return value or None


@app.command("import-bag")
def import_bag(
    bag: Annotated[Path, typer.Argument(help="ROS 1 .bag, ROS 2 folder, .mcap or .db3.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Recording to write (.parquet/.csv).")],
    wrench_topic: Annotated[
        str, typer.Option(help="WrenchStamped topic ('' to skip).")
    ] = "/wrench",
    joint_topic: Annotated[
        str, typer.Option(help="JointState topic ('' to skip).")
    ] = "/joint_states",
    odom_topic: Annotated[str, typer.Option(help="Odometry topic ('' to skip).")] = "/odom",
    tool_pose_topic: Annotated[
        str, typer.Option(help="PoseStamped topic of the tool ('' to skip).")
    ] = "",
    clock: Annotated[str, typer.Option(help="'header' stamps or 'bag' receive times.")] = "header",
    force: Annotated[bool, typer.Option("--force", help="Replace an existing recording.")] = False,
) -> None:
    """Import a ROS bag into a recording."""
    from ..io.recording_files import sidecar_path
    from ..io.rosbag_import import import_bag as _import

    if out.resolve() == bag.resolve() or bag.resolve() in out.resolve().parents:
        raise OutputExistsError(f"--out {out} would overwrite the bag {bag}")
    targets = [out] + ([sidecar_path(out)] if out.suffix.lower() == ".csv" else [])
    for p in targets:
        if p.exists() and not force:
            raise OutputExistsError(f"{p} exists already; choose another --out or pass --force")
    rec = _import(
        bag,
        wrench_topic=_topic(wrench_topic),
        joint_topic=_topic(joint_topic),
        odom_topic=_topic(odom_topic),
        tool_pose_topic=_topic(tool_pose_topic),
        clock=clock,  # type: ignore[arg-type]  # validated by import_bag
    )
    rec.save(out, overwrite=force)
    t = rec["t"] if "t" in rec else None
    span = f", {t[-1] - t[0]:.2f} s" if t is not None and len(t) else ""
    typer.echo(f"{out}: {len(rec)} rows{span}, columns {', '.join(rec.names)}")
