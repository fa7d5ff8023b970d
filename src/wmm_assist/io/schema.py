"""The recording schema: documented column names, units and frames, and checks against it.

:data:`SCHEMA` lists the columns a user recording may carry (others are allowed and kept);
:func:`validate_recording` checks a recording for a task mode (:data:`WALKER_REQUIRED`,
:data:`COMANIP_REQUIRED`) and names the file, column and row of the first problem;
:func:`with_tool_velocity` derives missing tool velocities by finite differences.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from ..core.errors import RecordingError
from .columns import (  # noqa: F401  (re-exported: the schema's public names)
    COMANIP_REQUIRED,
    PHASES,
    REQUIREMENTS,
    SCHEMA,
    SCHEMA_UNITS,
    WALKER_REQUIRED,
    ColumnSpec,
    _list,
)
from .recording import Recording
from .recording_files import load_recording


# -- validation ------------------------------------------------------------------------------
def validate_recording(
    rec: Recording | str | Path,
    required: Iterable[str | Sequence[str]] = (),
    *,
    kind: str | None = None,
    purpose: str | None = None,
) -> Recording:
    """Check a recording against requirements; return it (loaded, when given a path).

    Parameters
    ----------
    rec : Recording or path
        The recording, or a file to load first.
    required : iterable of str or tuple of str
        Columns that must be present and free of NaN/inf; a tuple means "at least one of".
    kind : {"walker", "comanip"}, optional
        Adds :data:`WALKER_REQUIRED` or :data:`COMANIP_REQUIRED` to ``required``.
    purpose : str, optional
        Words for the messages ("for a walker recording"); derived from ``kind`` when omitted.

    Raises
    ------
    RecordingError
        One line naming the file, the column and the row (data rows count from 1 below the
        header, as the text errors' file lines do; a CSV's line is named too): empty recording,
        missing column,
        non-finite value in a required column, ``t`` not strictly increasing, ``phase`` not a
        valid code, partial quaternion.
    """

    if not isinstance(rec, Recording):
        rec = load_recording(rec)
    reqs = list(required)
    if kind is not None:
        if kind not in REQUIREMENTS:
            raise RecordingError(
                f"unknown recording kind {kind!r}; expected one of {_list(REQUIREMENTS)}"
            )
        reqs = list(REQUIREMENTS[kind]) + reqs
        purpose = purpose or f"for a {kind} recording"
    why = f" (needed {purpose})" if purpose else ""
    label = rec._label()
    if len(rec) == 0:
        raise RecordingError(f"{label} is empty: it has no rows")
    checked: list[str] = []
    for req in reqs:
        options = (req,) if isinstance(req, str) else tuple(req)
        present = [c for c in options if c in rec]
        if not present:
            what = (
                f"no column {options[0]!r}"
                if len(options) == 1
                else f"none of the columns {list(options)}"
            )
            raise RecordingError(f"{label} has {what}{why}; columns present: {_list(rec.names)}")
        checked.extend(present)
    for name in dict.fromkeys(checked):
        bad = np.flatnonzero(~np.isfinite(rec[name]))
        if bad.size:
            more = f" (and {bad.size - 1} more rows)" if bad.size > 1 else ""
            raise RecordingError(
                f"{label}: required column {name!r} has {_word(rec[name][bad[0]])} at "
                f"{_at(rec, bad[0])}{more}; fill or cut those rows"
            )
    if "t" in rec:
        _check_time(label, rec["t"], rec)
    if "phase" in rec:
        p = rec["phase"]
        bad = np.flatnonzero(np.isfinite(p) & ~np.isin(p, list(PHASES)))
        if bad.size:
            raise RecordingError(
                f"{label}: column 'phase' has {p[bad[0]]} at {_at(rec, bad[0])}; "
                f"expected a code in {PHASES}"
            )
    quat = [n for n in ("tool_qw", "tool_qx", "tool_qy", "tool_qz") if n in rec]
    if quat and len(quat) != 4:
        raise RecordingError(
            f"{label} has only {quat} of the tool quaternion; give all of tool_qw..tool_qz or none"
        )
    return rec


def _at(rec: Recording, i) -> str:
    """Where data row ``i`` (0-based index) is, in the words of the text errors: rows count
    from 1 below the header and, for a CSV file, the file line (header = line 1) is named."""
    n = int(i) + 1
    path = getattr(rec, "path", None)
    csv = path is not None and str(path).lower().endswith(".csv")
    return f"data row {n} (line {n + 1} of the file)" if csv else f"data row {n}"


def _check_time(label: str, t: np.ndarray, rec: Recording) -> None:
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise RecordingError(f"{label}: column 't' has {_word(t[bad[0]])} at {_at(rec, bad[0])}")
    bad = np.flatnonzero(np.diff(t) <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise RecordingError(
            f"{label}: column 't' is not strictly increasing at {_at(rec, i)} "
            f"(t = {float(t[i - 1])!r} on the row before, then {float(t[i])!r}); "
            "sort or de-duplicate the rows"
        )


def with_tool_velocity(rec: Recording) -> Recording:
    """Return ``rec`` with ``tool_vx, tool_vy, tool_vz`` derived where missing.

    Velocities are second-order finite differences of ``tool_x/y/z`` over ``t``
    (``numpy.gradient``, exact for quadratic motion); ``metadata["derived"]`` says so. Columns
    already present are left unchanged.
    """
    todo = [a for a in "xyz" if f"tool_v{a}" not in rec]
    if not todo:
        return rec
    validate_recording(rec, ["t", *(f"tool_{a}" for a in todo)], purpose="to derive tool velocity")
    if len(rec) < 3:
        raise RecordingError(f"{rec._label()} needs >= 3 rows to derive tool velocity")
    t = rec["t"]
    new = {f"tool_v{a}": np.gradient(rec[f"tool_{a}"], t, edge_order=2) for a in todo}
    note = "finite differences of tool_{} over t (numpy.gradient, second order)"
    return rec.with_columns(
        new,
        units={k: "m/s" for k in new},
        notes={f"tool_v{a}": note.format(a) for a in todo},
    )


def _word(v: float) -> str:
    return "NaN" if math.isnan(v) else repr(float(v))
