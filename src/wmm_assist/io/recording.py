"""Recordings: named float64 columns of equal length, plus metadata and events.

A :class:`Recording` is what the simulator logs, what a robot-lab import produces and what the
learning code reads. It saves to Parquet (metadata in the Arrow schema metadata) or CSV (a header
row and plain numbers; metadata in a sidecar ``<file>.meta.json``), and both round trips are exact
in float64. Loading never drops a column; saving never overwrites a file unless asked to.

The column names, units and frames of user recordings are in :mod:`wmm_assist.io.schema`
(documented in ``docs/recording-schema.md``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import RecordingError
from .columns import SCHEMA_UNITS, _list


class Recording:
    """Named 1-D float64 columns of equal length, with metadata and events.

    Parameters
    ----------
    columns : mapping of str to array_like, each shape (n_rows,)
        Column values; converted to float64 (copied).
    metadata : dict, optional
        JSON-serialisable facts about the recording (``source``, ``config``, ``units``, ...).
        ``metadata["units"]`` maps column names to units; units of schema columns that are not
        given are filled in from :data:`SCHEMA`.
    events : iterable of (t, name, detail), optional
        Time-stamped annotations: ``t`` in s (finite), ``name`` and ``detail`` strings.

    Attributes
    ----------
    path : pathlib.Path or None
        The file this recording was loaded from (not part of the saved data).
    """

    __hash__ = None  # mutable arrays inside

    def __init__(
        self,
        columns: Mapping[str, Any],
        metadata: Mapping[str, Any] | None = None,
        events: Iterable[Sequence[Any]] | None = None,
    ):
        cols: dict[str, np.ndarray] = {}
        n_rows: int | None = None
        for name, values in columns.items():
            if not isinstance(name, str) or not name:
                raise RecordingError(f"column names must be non-empty strings, got {name!r}")
            try:
                arr = np.array(values, dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise RecordingError(f"column {name!r} is not numeric ({exc})") from exc
            if arr.ndim != 1:
                raise RecordingError(f"column {name!r} must be 1-D, got shape {arr.shape}")
            if n_rows is None:
                n_rows = arr.shape[0]
            elif arr.shape[0] != n_rows:
                raise RecordingError(
                    f"column {name!r} has {arr.shape[0]} rows, the others have {n_rows}"
                )
            cols[name] = arr
        meta = _json_copy(dict(metadata or {}), "metadata")
        units = meta.get("units", {})
        if not isinstance(units, dict):
            raise RecordingError(f"metadata['units'] must be a dict, got {type(units).__name__}")
        filled = {n: SCHEMA_UNITS[n] for n in cols if n in SCHEMA_UNITS and n not in units}
        if filled:
            meta["units"] = {**units, **filled}
        self._columns = cols
        self.metadata: dict[str, Any] = meta
        self.events: list[tuple[float, str, str]] = [_event(e) for e in (events or ())]
        self.path: Path | None = None

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def from_columns(
        cls,
        columns: Mapping[str, Any],
        metadata: Mapping[str, Any] | None = None,
        events: Iterable[Sequence[Any]] | None = None,
    ) -> Recording:
        """Build a recording from ``{name: values}`` (same as the constructor)."""
        return cls(columns, metadata, events)

    def with_columns(
        self,
        columns: Mapping[str, Any],
        units: Mapping[str, str] | None = None,
        notes: Mapping[str, str] | None = None,
    ) -> Recording:
        """Return a copy with ``columns`` added or replaced.

        ``units`` are recorded in ``metadata["units"]``; ``notes`` (how a column was made) in
        ``metadata["derived"]``.
        """
        meta = _json_copy(self.metadata, "metadata")
        if units:
            meta["units"] = {**meta.get("units", {}), **units}
        if notes:
            meta["derived"] = {**meta.get("derived", {}), **notes}
        out = Recording({**self._columns, **columns}, meta, self.events)
        out.path = self.path
        return out

    # -- access ------------------------------------------------------------------------------
    @property
    def names(self) -> list[str]:
        """Column names, in order."""
        return list(self._columns)

    @property
    def columns(self) -> dict[str, np.ndarray]:
        """The columns (a new dict of the stored arrays; do not resize them)."""
        return dict(self._columns)

    @property
    def n_rows(self) -> int:
        """Number of rows (0 for a recording without columns)."""
        return len(self)

    def __len__(self) -> int:
        for arr in self._columns.values():
            return int(arr.shape[0])
        return 0

    def __contains__(self, name: object) -> bool:
        return name in self._columns

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._columns[name]
        except KeyError:
            raise RecordingError(
                f"{self._label()} has no column {name!r}; columns present: {_list(self.names)}"
            ) from None

    def stack(self, names: Sequence[str]) -> np.ndarray:
        """Columns ``names`` side by side, array of shape (n_rows, len(names))."""
        return np.column_stack([self[n] for n in names]) if names else np.empty((len(self), 0))

    def unit(self, name: str) -> str | None:
        """Unit of column ``name`` from the metadata, or None when unknown."""
        return self.metadata.get("units", {}).get(name)

    def __eq__(self, other: object) -> bool:
        """Exact equality of columns (names, order, bits up to NaN), metadata and events."""
        if not isinstance(other, Recording):
            return NotImplemented
        return (
            self.names == other.names
            and all(
                np.array_equal(a, b, equal_nan=True)
                for a, b in zip(self._columns.values(), other._columns.values(), strict=True)
            )
            and self.metadata == other.metadata
            and self.events == other.events
        )

    def __repr__(self) -> str:
        return f"Recording({len(self)} rows, columns={self.names}, events={len(self.events)})"

    def _label(self) -> str:
        return f"recording {self.path}" if self.path is not None else "recording"

    # -- files -------------------------------------------------------------------------------
    def save(self, path: str | Path, *, format: str | None = None, overwrite: bool = False) -> Path:
        """Write to ``path`` (see :func:`save_recording`)."""
        from .recording_files import save_recording

        return save_recording(self, path, format=format, overwrite=overwrite)

    @classmethod
    def load(cls, path: str | Path, *, format: str | None = None) -> Recording:
        """Read from ``path`` (see :func:`load_recording`)."""
        from .recording_files import load_recording

        return load_recording(path, format=format)


class RecordingBuilder:
    """Append-friendly buffer that becomes a :class:`Recording`.

    Rows go into a preallocated (capacity, n_columns) float64 buffer that doubles when full, so
    :meth:`append` is amortised O(1).

    Parameters
    ----------
    columns : sequence of str
        Column names, in order; every row gives a value for each.
    capacity : int
        Initial number of rows reserved.
    """

    def __init__(self, columns: Sequence[str], capacity: int = 1024):
        names = list(columns)
        if not names or len(set(names)) != len(names):
            raise RecordingError(f"builder columns must be distinct and non-empty, got {names}")
        for n in names:
            if not isinstance(n, str) or not n:
                raise RecordingError(f"column names must be non-empty strings, got {n!r}")
        self._names = names
        self._index = {n: i for i, n in enumerate(names)}
        self._buf = np.empty((max(int(capacity), 1), len(names)))
        self._n = 0
        self.events: list[tuple[float, str, str]] = []

    @property
    def names(self) -> list[str]:
        """Column names, in order."""
        return list(self._names)

    def __len__(self) -> int:
        return self._n

    def _reserve(self, extra: int) -> None:
        need = self._n + extra
        if need > self._buf.shape[0]:
            cap = max(need, 2 * self._buf.shape[0])
            grown = np.empty((cap, self._buf.shape[1]))
            grown[: self._n] = self._buf[: self._n]
            self._buf = grown

    def append(self, row: Mapping[str, float] | Sequence[float] | np.ndarray) -> None:
        """Add one row: a dict with exactly the builder's columns, or values in column order."""
        self._reserve(1)
        if isinstance(row, Mapping):
            if len(row) != len(self._names) or any(k not in self._index for k in row):
                self._bad_keys(row)
            dst = self._buf[self._n]
            for key, value in row.items():
                dst[self._index[key]] = value
        else:
            arr = np.asarray(row, dtype=np.float64)
            if arr.shape != (len(self._names),):
                raise RecordingError(
                    f"row has shape {arr.shape}, expected ({len(self._names)},) for {self._names}"
                )
            self._buf[self._n] = arr
        self._n += 1

    def extend(self, rows: np.ndarray) -> None:
        """Add many rows at once, array of shape (k, n_columns) in column order."""
        arr = np.asarray(rows, dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1] != len(self._names):
            raise RecordingError(f"rows have shape {arr.shape}, expected (k, {len(self._names)})")
        self._reserve(arr.shape[0])
        self._buf[self._n : self._n + arr.shape[0]] = arr
        self._n += arr.shape[0]

    def add_event(self, t: float, name: str, detail: str = "") -> None:
        """Record an event at time ``t`` (s)."""
        self.events.append(_event((t, name, detail)))

    def build(self, metadata: Mapping[str, Any] | None = None) -> Recording:
        """Copy the rows so far into a new :class:`Recording` (the builder stays usable)."""
        data = self._buf[: self._n]
        return Recording({n: data[:, i] for i, n in enumerate(self._names)}, metadata, self.events)

    def _bad_keys(self, row: Mapping[str, Any]) -> None:
        missing = [n for n in self._names if n not in row]
        unknown = [k for k in row if k not in self._index]
        raise RecordingError(
            f"row keys do not match the builder columns: missing {missing}, unknown {unknown}"
        )


# -- saving ----------------------------------------------------------------------------------
def _event(e: Sequence[Any]) -> tuple[float, str, str]:
    try:
        t, name, detail = e
    except (TypeError, ValueError):
        raise RecordingError(f"an event is (t, name, detail), got {e!r}") from None
    if isinstance(t, bool) or not isinstance(t, int | float | np.floating | np.integer):
        raise RecordingError(f"event time must be a number, got {t!r}")
    if not math.isfinite(float(t)):
        raise RecordingError(f"event time must be finite, got {t!r}")
    if not isinstance(name, str) or not isinstance(detail, str):
        raise RecordingError(f"event name and detail must be strings, got {name!r}, {detail!r}")
    return (float(t), name, detail)


def _json_copy(value: dict, what: str) -> dict:
    try:
        return json.loads(json.dumps(value))
    except (TypeError, ValueError) as exc:
        raise RecordingError(f"{what} must be JSON-serialisable ({exc})") from exc
