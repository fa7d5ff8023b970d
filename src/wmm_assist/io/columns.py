"""The recording's documented columns: names, SI units and frames, and the requirement lists of
each task mode. Plain data; :mod:`.recording` and :mod:`.schema` both read it."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class ColumnSpec:
    """One column of the recording schema: name, SI unit and meaning."""

    name: str
    unit: str
    description: str


def _spec(names: Iterable[str], unit: str, description: str) -> tuple[ColumnSpec, ...]:
    return tuple(ColumnSpec(n, unit, description) for n in names)


#: The documented columns of a user recording. Other columns are allowed and kept as they are.
SCHEMA: tuple[ColumnSpec, ...] = (
    ColumnSpec("t", "s", "time, strictly increasing"),
    *_spec(("base_x", "base_y"), "m", "base position, world frame"),
    ColumnSpec("base_yaw", "rad", "base heading about world z, unwrapped"),
    *_spec(("tool_x", "tool_y", "tool_z"), "m", "tool (end-effector) position, world frame"),
    *_spec(("tool_qw", "tool_qx", "tool_qy", "tool_qz"), "1", "tool orientation quaternion, world"),
    *_spec(("tool_vx", "tool_vy", "tool_vz"), "m/s", "tool linear velocity, world frame"),
    *_spec(("fx", "fy", "fz"), "N", "force the person applies to the robot, world frame, z up"),
    *_spec(("tx", "ty", "tz"), "N m", "torque the person applies to the robot, world frame"),
    *_spec((f"joint_{i}" for i in range(1, 8)), "rad", "arm joint position"),
    *_spec(("base_vx", "base_vy"), "m/s", "base linear velocity, base frame"),
    ColumnSpec("base_wz", "rad/s", "base yaw rate"),
    ColumnSpec("phase", "1", "co-manipulation step code: 0 rest, 1 lift, 2 carry, 3 lower"),
)
SCHEMA_UNITS: dict[str, str] = {c.name: c.unit for c in SCHEMA}

#: Phase codes of the ``phase`` column.
PHASES: dict[int, str] = {0: "rest", 1: "lift", 2: "carry", 3: "lower"}

#: Requirement lists for :func:`validate_recording`; a tuple entry means "any one of these".
WALKER_REQUIRED: tuple[str | tuple[str, ...], ...] = ("t", ("base_x", "tool_x"), "fx", "fz")
COMANIP_REQUIRED: tuple[str | tuple[str, ...], ...] = ("t", "tool_x", "tool_y", "tool_z", "fz")
REQUIREMENTS = {"walker": WALKER_REQUIRED, "comanip": COMANIP_REQUIRED}


def _list(names: Iterable[str]) -> str:
    names = list(names)
    return ", ".join(names) if names else "(none)"
