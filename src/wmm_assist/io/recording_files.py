"""Recording files: Parquet (metadata in the schema) or CSV with a JSON sidecar; atomic writes,
versioned headers, errors that name the file, column and line."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np

from ..core.errors import RecordingError
from .atomic import atomic_write
from .recording import Recording

FORMAT = "wmm-assist-recording"
VERSION = 1
_META_KEY = b"wmm_assist"
_SUFFIXES = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv"}


def save_recording(
    rec: Recording, path: str | Path, *, format: str | None = None, overwrite: bool = False
) -> Path:
    """Write ``rec`` to ``path`` as Parquet or CSV and return the path.

    The format comes from ``format`` (``"parquet"`` or ``"csv"``) or the suffix (``.parquet``,
    ``.pq``, ``.csv``). A CSV gets its metadata and events in ``<path>.meta.json``. Existing files
    are refused unless ``overwrite=True``; files are written to a temporary name and moved into
    place, so a failed write leaves no half file.
    """
    path = Path(path)
    fmt = _format(path, format)
    if not rec.names:
        raise RecordingError("the recording has no columns; nothing to save")
    targets = [path] if fmt == "parquet" else [path, sidecar_path(path)]
    if not overwrite:
        for p in targets:
            if p.exists():
                raise RecordingError(f"{p} exists already; pass overwrite=True to replace it")
    path.parent.mkdir(parents=True, exist_ok=True)
    header = {
        "format": FORMAT,
        "version": VERSION,
        "metadata": rec.metadata,
        "events": [list(e) for e in rec.events],
    }
    if fmt == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table({n: pa.array(rec[n], type=pa.float64()) for n in rec.names})
        table = table.replace_schema_metadata({_META_KEY: json.dumps(header).encode()})
        atomic_write(path, lambda fh: pq.write_table(table, fh))
    else:
        text = _csv_text(rec)
        atomic_write(path, lambda fh: fh.write(text.encode()))
        meta_text = json.dumps({**header, "columns": rec.names}, indent=2) + "\n"
        atomic_write(sidecar_path(path), lambda fh: fh.write(meta_text.encode()))
    return path


def sidecar_path(path: str | Path) -> Path:
    """The metadata file next to a CSV recording: ``<path>.meta.json``."""
    path = Path(path)
    return path.with_name(path.name + ".meta.json")


def _csv_text(rec: Recording) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(rec.names)
    # repr is the shortest text that parses back to the same float64; NaN is an empty cell.
    cols = [_cells(rec[n]) for n in rec.names]
    buf.writelines(",".join(row) + "\n" for row in zip(*cols, strict=True))
    return buf.getvalue()


def _cells(values: np.ndarray) -> list[str]:
    cells = list(map(float.__repr__, values.tolist()))
    for i in np.flatnonzero(np.isnan(values)).tolist():
        cells[i] = ""
    return cells


# -- loading ---------------------------------------------------------------------------------
def load_recording(path: str | Path, *, format: str | None = None) -> Recording:
    """Read a Parquet or CSV recording.

    Every column is kept and read as float64 (integer and boolean columns are converted, empty
    cells and nulls become NaN); a column that is not numeric is refused. Files written by other
    tools load too, with whatever metadata they carry (none for a CSV without sidecar).

    Raises
    ------
    RecordingError
        When the file is missing, of unknown format, unreadable, empty, or holds text cells.
    """
    path = Path(path)
    fmt = _format(path, format)
    if not path.exists():
        raise RecordingError(f"recording {path} does not exist")
    if path.is_dir():
        raise RecordingError(f"recording {path} is a directory, expected a .{fmt} file")
    if path.stat().st_size == 0:
        raise RecordingError(f"recording {path} is empty (0 bytes)")
    columns, header = _read_parquet(path) if fmt == "parquet" else _read_csv(path)
    if header is not None and header.get("format") not in (None, FORMAT):
        raise RecordingError(f"recording {path}: metadata has unknown format {header['format']!r}")
    version = VERSION if header is None else header.get("version", VERSION)
    if not isinstance(version, int) or version > VERSION:
        raise RecordingError(
            f"recording {path} has format version {version!r}, "
            f"this wmm-assist reads versions up to {VERSION}"
        )
    header = header or {}
    if not isinstance(header.get("metadata", {}), dict):
        raise RecordingError(f"recording {path}: its metadata is not a JSON object")
    try:
        rec = Recording(columns, header.get("metadata", {}), header.get("events", ()))
    except RecordingError as exc:
        raise RecordingError(f"recording {path}: {exc}") from exc
    rec.path = path
    return rec


def _format(path: Path, format: str | None) -> str:
    if format is not None:
        if format not in ("parquet", "csv"):
            raise RecordingError(f"unknown recording format {format!r}; use 'parquet' or 'csv'")
        return format
    fmt = _SUFFIXES.get(path.suffix.lower())
    if fmt is None:
        raise RecordingError(
            f"unknown recording format {path.suffix or '(no suffix)'!r} for {path}; "
            f"use one of {', '.join(sorted(_SUFFIXES))} or pass format="
        )
    return fmt


def _read_parquet(path: Path) -> tuple[dict[str, np.ndarray], dict | None]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except (pa.ArrowException, OSError) as exc:
        raise RecordingError(f"recording {path} is not a readable Parquet file ({exc})") from exc
    names = table.column_names
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise RecordingError(f"recording {path} has duplicate column names {dup}")
    columns: dict[str, np.ndarray] = {}
    for name in names:
        col = table.column(name)
        typ = col.type
        if not (pa.types.is_floating(typ) or pa.types.is_integer(typ) or pa.types.is_boolean(typ)):
            raise RecordingError(
                f"recording {path}: column {name!r} is not numeric (Arrow type {typ}); "
                "every column must hold numbers"
            )
        try:
            as_float = col.cast(pa.float64())  # a safe cast: refuses inexact integers
        except pa.ArrowInvalid as exc:
            raise RecordingError(
                f"recording {path}: column {name!r} does not fit float64 exactly ({exc})"
            ) from exc
        columns[name] = np.asarray(as_float.to_numpy(zero_copy_only=False), dtype=np.float64)
    raw = (table.schema.metadata or {}).get(_META_KEY)
    header = None
    if raw is not None:
        try:
            header = json.loads(raw.decode())
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise RecordingError(f"recording {path} has corrupt wmm-assist metadata") from exc
    return columns, header


def _read_csv(path: Path) -> tuple[dict[str, np.ndarray], dict | None]:
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise RecordingError(f"recording {path} is not UTF-8 text ({exc})") from exc
    if not text.strip():
        raise RecordingError(f"recording {path} is empty (no header row)")
    rows = csv.reader(io.StringIO(text))
    names = [name.strip() for name in next(rows)]  # "t, fx" as spreadsheets write it
    if not names:
        raise RecordingError(f"recording {path}: line 1 is blank; it must be the header row")
    for i, name in enumerate(names):
        if not name.strip():
            raise RecordingError(f"recording {path}: header cell {i + 1} is empty")
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise RecordingError(f"recording {path} has duplicate column names {dup}")
    columns = _csv_fast(text, names)
    if columns is None:
        columns = _csv_slow(path, rows, names)
    side = sidecar_path(path)
    header = None
    if side.exists():
        try:
            header = json.loads(side.read_text())
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise RecordingError(f"metadata file {side} is not valid JSON ({exc})") from exc
        if not isinstance(header, dict):
            raise RecordingError(f"metadata file {side} must hold a JSON object")
    return columns, header


def _csv_fast(text: str, names: list[str]) -> dict[str, np.ndarray] | None:
    """Parse with pyarrow (exact float64 parsing); None when anything is off."""
    import pyarrow as pa
    import pyarrow.csv as pc

    try:
        table = pc.read_csv(
            io.BytesIO(text.encode()),
            read_options=pc.ReadOptions(column_names=names, skip_rows=1),
            convert_options=pc.ConvertOptions(
                column_types={n: pa.float64() for n in names},
                null_values=[""],
                strings_can_be_null=False,
            ),
        )
    except pa.ArrowException:
        return None
    return {n: table.column(n).to_numpy(zero_copy_only=False).astype(np.float64) for n in names}


def _csv_slow(path: Path, rows, names: list[str]) -> dict[str, np.ndarray]:
    """Parse cell by cell, to name the line and column of the first bad cell."""
    values: list[list[float]] = [[] for _ in names]
    for line_no, row in enumerate(rows, start=2):
        if not row:
            continue
        if len(row) != len(names):
            raise RecordingError(
                f"recording {path}: line {line_no} has {len(row)} cells, "
                f"the header has {len(names)}"
            )
        for j, cell in enumerate(row):
            cell = cell.strip()
            if not cell:
                values[j].append(math.nan)
                continue
            try:
                values[j].append(float(cell))
            except ValueError:
                raise RecordingError(
                    f"recording {path}: column {names[j]!r} on line {line_no} holds {cell!r}, "
                    "which is not a number"
                ) from None
    return {n: np.array(v, dtype=np.float64) for n, v in zip(names, values, strict=True)}


# -- helpers ---------------------------------------------------------------------------------
