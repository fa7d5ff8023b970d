"""A streaming log that survives a crash: rows appended per tick, flushed at least every second.

The choice: an **Arrow IPC stream** file (``<name>.arrows``) while running, converted to the
project's Parquet :class:`~wmm_assist.io.recording.Recording` on :meth:`StreamingLog.close`.
A Parquet file is readable only once its footer is written, so a writer killed mid-run (SIGKILL,
power cut of the process) would leave nothing readable; an IPC stream is a schema message
followed by self-contained record-batch messages, readable without any footer. Each flush writes
one batch (the rows since the last flush, the events since the last flush in the batch's custom
metadata) and flushes the file to the operating system, so a crash loses at most the rows of one
flush interval; :func:`read_stream` reads every complete batch and drops a torn last one.

The columns are the caller's (the runtime uses :data:`~wmm_assist.runtime.columns.ROBOT_COLUMNS`
plus ``ctrl_<key>`` signals and its own ``rt_`` columns), all float64, so that the result opens
with :func:`~wmm_assist.io.recording.load_recording` and the Recording API.

Cost per row: one column write into a preallocated (n_columns, capacity) buffer and a clock read;
a flush (about 0.1-1 ms for a second at 1 kHz) runs in the caller's thread.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import RecordingError
from ..core.validation import in_range
from ..io.recording import Recording
from ..io.recording_files import FORMAT, VERSION

STREAM_SUFFIX = ".arrows"
_META_KEY = b"wmm_assist_stream"
_EVENTS_KEY = b"events"


class StreamingLog:
    """Append rows, flush them as Arrow IPC record batches, end with a Parquet Recording.

    Parameters
    ----------
    path : path
        The finished recording (``.parquet``); the stream is written beside it as
        ``<path without suffix>.arrows``. Neither may exist unless ``overwrite``.
    columns : sequence of str
        Column names, in order (distinct); every row gives one float per column.
    metadata : dict, optional
        JSON-serialisable facts stored with the stream and in the recording.
    flush_interval_s : float
        Longest time (s, in (0, 1]) between flushes, measured with ``clock``.
    max_rows : int
        A flush also happens when this many rows are buffered.
    clock : callable
        Monotonic time in s (default :func:`time.perf_counter`).
    overwrite : bool
    keep_stream : bool
        Keep the ``.arrows`` file after :meth:`close` (default: removed once the recording is
        saved).

    Use ``append(values)`` per row, ``add_event(t, name, detail)``, ``close()``; or as a context
    manager.
    """

    def __init__(
        self,
        path: str | Path,
        columns: Sequence[str],
        *,
        metadata: Mapping[str, Any] | None = None,
        flush_interval_s: float = 1.0,
        max_rows: int = 4096,
        clock: Callable[[], float] = time.perf_counter,
        overwrite: bool = False,
        keep_stream: bool = False,
    ):
        import pyarrow as pa

        self.path = Path(path)
        if self.path.suffix.lower() not in (".parquet", ".pq"):
            raise RecordingError(f"a streaming log ends as Parquet: {self.path} needs .parquet")
        self.stream_path = stream_path(self.path)
        names = list(columns)
        if not names or len(set(names)) != len(names) or not all(isinstance(n, str) for n in names):
            raise RecordingError(f"log columns must be distinct non-empty strings, got {names}")
        self.columns = names
        self.flush_interval_s = in_range(
            "flush_interval_s", flush_interval_s, 0.0, 1.0, low_open=True
        )
        self.max_rows = max(1, int(max_rows))
        self.metadata = json.loads(json.dumps(dict(metadata or {})))
        self.keep_stream = keep_stream
        for p in (self.path, self.stream_path):
            if p.exists() and not overwrite:
                raise RecordingError(f"{p} exists already; pass overwrite=True to replace it")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._pa = pa
        header = {"format": FORMAT, "version": VERSION, "metadata": self.metadata}
        self._schema = pa.schema(
            [pa.field(n, pa.float64()) for n in names],
            metadata={_META_KEY: json.dumps(header).encode()},
        )
        self._file = open(self.stream_path, "wb")  # noqa: SIM115 (closed in close())
        self._writer = pa.ipc.new_stream(self._file, self._schema)
        self._file.flush()
        self._buf = np.empty((len(names), self.max_rows))
        self._n = 0
        self._events: list[tuple[float, str, str]] = []
        self._clock = clock
        self._last_flush = clock()
        self.rows_written = 0  # rows in flushed batches
        self.flushes = 0
        self.closed = False
        self.recording: Recording | None = None

    # -- writing -------------------------------------------------------------------------------
    def append(self, values: Sequence[float]) -> None:
        """Add one row (values in column order); flushes when due."""
        self._buf[:, self._n] = values
        self._n += 1
        if self._n >= self.max_rows or self._clock() - self._last_flush >= self.flush_interval_s:
            self.flush()

    def add_event(self, t: float, name: str, detail: str = "") -> None:
        """Record an event (t in s); it is written with the next flush."""
        t = float(t)
        if not math.isfinite(t):
            raise RecordingError(f"event time must be finite, got {t!r}")
        self._events.append((t, str(name), str(detail)))

    def add_events(self, events: Iterable[Sequence[Any]]) -> None:
        for t, name, detail in events:
            self.add_event(t, name, detail)

    def flush(self) -> None:
        """Write the buffered rows and events as one batch and hand the file to the OS."""
        if self.closed:
            return
        self._last_flush = self._clock()
        if self._n == 0 and not self._events:
            return
        pa = self._pa
        n = self._n
        arrays = [pa.array(self._buf[i, :n]) for i in range(len(self.columns))]
        batch = pa.RecordBatch.from_arrays(arrays, schema=self._schema)
        meta = {_EVENTS_KEY: json.dumps(self._events).encode()} if self._events else None
        self._writer.write_batch(batch, custom_metadata=meta)
        self._file.flush()
        self._n = 0
        self._events = []
        self.rows_written += n
        self.flushes += 1

    def close(
        self, extra_events: Iterable[Sequence[Any]] = (), metadata: Mapping[str, Any] | None = None
    ) -> Recording:
        """Flush, end the stream, save the Parquet recording (``metadata`` added to the
        stream's) and return it; a second call returns the same recording."""
        if self.closed:
            return self.recording
        self.add_events(extra_events)
        self.flush()
        self._writer.close()
        self._file.close()
        self.closed = True
        rec = read_stream(self.stream_path)
        if metadata:
            rec = Recording(rec.columns, {**rec.metadata, **metadata}, rec.events)
        rec.save(self.path, overwrite=True)
        if not self.keep_stream:
            os.unlink(self.stream_path)
        rec.path = self.path
        self.recording = rec
        return rec

    def __enter__(self) -> StreamingLog:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def stream_path(path: str | Path) -> Path:
    """The stream file of a log whose recording is ``path``: the same name ending ``.arrows``."""
    return Path(path).with_suffix(STREAM_SUFFIX)


def read_stream(path: str | Path) -> Recording:
    """Read an Arrow IPC stream written by :class:`StreamingLog` into a :class:`Recording`, even
    when its writer was killed: every complete batch is kept, a torn last one is dropped (the
    numbers of rows and batches and whether a torn batch was dropped go into
    ``metadata["stream"]``).

    ``path`` may be the ``.arrows`` file or the log's ``.parquet`` name.
    """
    import pyarrow as pa

    path = Path(path)
    if path.suffix.lower() != STREAM_SUFFIX:
        path = stream_path(path)
    if not path.exists():
        raise RecordingError(f"log stream {path} does not exist")
    with pa.memory_map(str(path), "r") as source:
        try:
            reader = pa.ipc.open_stream(source)
        except (pa.ArrowInvalid, OSError) as exc:
            raise RecordingError(f"log stream {path} has no readable schema ({exc})") from exc
        schema = reader.schema
        batches, events = [], []
        torn = False
        while True:
            try:
                batch, custom = reader.read_next_batch_with_custom_metadata()
            except StopIteration:
                break
            except (pa.ArrowInvalid, OSError):
                torn = True  # a batch cut short by a crash
                break
            batches.append(batch)
            if custom is not None and _EVENTS_KEY in custom:
                events += [tuple(e) for e in json.loads(custom[_EVENTS_KEY].decode())]
        table = pa.Table.from_batches(batches, schema=schema)
        columns = {n: table.column(n).to_numpy().astype(np.float64) for n in schema.names}
    raw = (schema.metadata or {}).get(_META_KEY)
    header = json.loads(raw.decode()) if raw is not None else {}
    meta = dict(header.get("metadata", {}))
    meta["stream"] = {"rows": table.num_rows, "batches": len(batches), "torn_batch_dropped": torn}
    rec = Recording(columns, meta, events)
    return rec
