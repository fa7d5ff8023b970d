"""``wmm-assist import-bag``: ROS 1/2 bags -> the recording schema."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..core.errors import ParameterError, RecordingError
from .app import (
    app,
)
from .outputs import OutputExistsError

#: Python words in the importer's hints -> the command line's words.
_CLI_WORDS = {"clock='bag'": "--clock bag", "(set joint_names)": "(set --joint-names)"}
_OPTIONS = {
    "wrench": "--wrench-topic",
    "joints": "--joint-topic",
    "odom": "--odom-topic",
    "tool_pose": "--tool-pose-topic",
}
_DEFAULTS = {"wrench": "/wrench", "joints": "/joint_states", "odom": "/odom", "tool_pose": ""}


def _topic(value: str | None, key: str, optional: list[str]) -> str | None:
    """The topic to import: None (not given) takes the default and may be absent from the bag."""
    if value is None:
        value = _DEFAULTS[key]
        if value:
            optional.append(value)
    return value or None


def _help(key: str, kind: str) -> str:
    default = _DEFAULTS[key]
    if not default:
        return f"{kind} topic to import (default: none)."
    return (
        f"{kind} topic [default: {default}, skipped with a notice if the bag lacks it; "
        "'' skips it; a topic you name must be in the bag]."
    )


@app.command("import-bag")
def import_bag(
    bag: Annotated[Path, typer.Argument(help="ROS 1 .bag, ROS 2 folder, .mcap or .db3.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Recording to write (.parquet/.csv).")],
    wrench_topic: Annotated[
        str | None, typer.Option(help=_help("wrench", "WrenchStamped"), show_default=False)
    ] = None,
    joint_topic: Annotated[
        str | None, typer.Option(help=_help("joints", "JointState"), show_default=False)
    ] = None,
    odom_topic: Annotated[
        str | None, typer.Option(help=_help("odom", "Odometry"), show_default=False)
    ] = None,
    tool_pose_topic: Annotated[
        str | None, typer.Option(help=_help("tool_pose", "PoseStamped (tool)"), show_default=False)
    ] = None,
    joint_names: Annotated[
        str,
        typer.Option(help="Comma-separated JointState names mapped to joint_1 .. joint_k."),
    ] = ",".join(f"joint_{i}" for i in range(1, 8)),  # GEN3_JOINT_NAMES
    clock: Annotated[str, typer.Option(help="'header' stamps or 'bag' receive times.")] = "header",
    force: Annotated[bool, typer.Option("--force", help="Replace an existing recording.")] = False,
) -> None:
    """Import a ROS bag into a recording.

    Topics left at their defaults are skipped, with a notice naming what the bag has, when the
    bag lacks them (a wrench-only bag imports); a topic named on the command line must exist.
    """
    from ..io.recording_files import sidecar_path
    from ..io.rosbag_import import MissingTopicError
    from ..io.rosbag_import import import_bag as _import

    if out.resolve() == bag.resolve() or bag.resolve() in out.resolve().parents:
        raise OutputExistsError(f"--out {out} would overwrite the bag {bag}")
    targets = [out] + ([sidecar_path(out)] if out.suffix.lower() == ".csv" else [])
    for p in targets:
        if p.exists() and not force:
            raise OutputExistsError(f"{p} exists already; choose another --out or pass --force")
    optional: list[str] = []
    names = tuple(n.strip() for n in joint_names.split(",") if n.strip())
    try:
        rec = _import(
            bag,
            wrench_topic=_topic(wrench_topic, "wrench", optional),
            joint_topic=_topic(joint_topic, "joints", optional),
            odom_topic=_topic(odom_topic, "odom", optional),
            tool_pose_topic=_topic(tool_pose_topic, "tool_pose", optional),
            joint_names=names,
            clock=clock,  # type: ignore[arg-type]  # validated by import_bag
            optional=optional,
        )
    except MissingTopicError as exc:
        raise RecordingError(exc.message(f"pass {_OPTIONS[exc.key]} '' to skip it")) from exc
    except RecordingError as exc:
        text = str(exc)
        for python, words in _CLI_WORDS.items():
            text = text.replace(python, words)
        raise RecordingError(text) from exc
    except ParameterError as exc:
        if exc.name == "joint_names":
            raise ParameterError("--joint-names", joint_names, exc.allowed) from exc
        raise
    for topic, notice in rec.metadata.get("source", {}).get("skipped_topics", {}).items():
        typer.echo(f"notice: topic {topic} {notice}", err=True)
    rec.save(out, overwrite=force)
    t = rec["t"] if "t" in rec else None
    span = f", {t[-1] - t[0]:.2f} s" if t is not None and len(t) else ""
    typer.echo(f"{out}: {len(rec)} rows{span}, columns {', '.join(rec.names)}")
