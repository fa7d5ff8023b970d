"""The streaming log: rows flushed as Arrow IPC batches at least every flush interval; a writer
killed with SIGKILL leaves every flushed row readable; close() gives a Parquet Recording."""

import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from test_runtime_fakes import FakeClock
from wmm_assist.core.errors import ParameterError, RecordingError
from wmm_assist.io import load_recording
from wmm_assist.runtime.columns import ROBOT_COLUMNS
from wmm_assist.runtime.log import StreamingLog, read_stream, stream_path

COLS = ["t", "fx", "ctrl_k"]


def test_flush_by_clock_and_by_rows(tmp_path):
    clock = FakeClock(0.0)
    log = StreamingLog(tmp_path / "a.parquet", COLS, flush_interval_s=0.5, max_rows=8, clock=clock)
    for k in range(5):
        log.append([k * 0.1, 2.0 * k, k])
        clock.now += 0.1
    assert log.rows_written == 0  # 0.4 s since the start: nothing flushed yet
    log.append([0.5, 10.0, 5])  # 0.5 s: due
    assert log.rows_written == 6 and log.flushes == 1
    for k in range(6, 14):  # 8 rows without the clock moving: the row limit flushes
        log.append([k * 0.1, 2.0 * k, k])
    assert log.rows_written == 14
    # what a reader sees now, while the writer is still open
    mid = read_stream(log.stream_path)
    np.testing.assert_array_equal(mid["ctrl_k"], np.arange(14.0))
    log.add_event(0.3, "runtime:x", "detail")
    log.append([1.4, 28.0, 14])
    rec = log.close(metadata={"extra": 1})
    assert not log.stream_path.exists()  # removed once the recording is saved
    back = load_recording(tmp_path / "a.parquet")
    assert back == rec
    np.testing.assert_array_equal(back["fx"], 2.0 * np.arange(15.0))
    assert back.events == [(0.3, "runtime:x", "detail")]
    assert back.metadata["extra"] == 1 and back.metadata["stream"]["rows"] == 15
    assert back.unit("fx") == "N"  # schema units filled in: the columns are the schema's


def test_refuses_existing_files_and_bad_parameters(tmp_path):
    path = tmp_path / "b.parquet"
    StreamingLog(path, COLS).close()
    with pytest.raises(RecordingError, match="exists"):
        StreamingLog(path, COLS)
    StreamingLog(path, COLS, overwrite=True).close()
    with pytest.raises(RecordingError, match=r"\.parquet"):
        StreamingLog(tmp_path / "b.csv", COLS)
    with pytest.raises(RecordingError, match="distinct"):
        StreamingLog(tmp_path / "c.parquet", ["t", "t"])
    with pytest.raises(ParameterError, match="flush_interval_s"):
        StreamingLog(tmp_path / "d.parquet", COLS, flush_interval_s=2.0)


def test_torn_last_batch_is_dropped(tmp_path):
    log = StreamingLog(tmp_path / "c.parquet", COLS, keep_stream=True, max_rows=10)
    for k in range(30):
        log.append([k, k, k])
    log.flush()
    size_two = None
    raw = log.stream_path.read_bytes()
    log.close()
    # cut the file inside the third batch, as a crash in the middle of a write would
    cut = tmp_path / "cut.arrows"
    for size in range(len(raw) - 1, 0, -1):
        cut.write_bytes(raw[:size])
        rec = read_stream(cut)
        if len(rec) == 20:
            size_two = size
            break
    assert size_two is not None
    assert rec.metadata["stream"]["torn_batch_dropped"]
    np.testing.assert_array_equal(rec["t"], np.arange(20.0))


CHILD = textwrap.dedent(
    """
    import sys
    from wmm_assist.runtime.log import StreamingLog
    cols = ["t", "fx", "ctrl_k"]
    log = StreamingLog(sys.argv[1], cols, flush_interval_s=0.02, max_rows=100000)
    flushed = 0
    k = 0
    while True:
        log.append([k * 0.001, 3.0 * k, float(k)])
        k += 1
        if log.rows_written != flushed:
            flushed = log.rows_written
            print(flushed, flush=True)
    """
)


def test_rows_survive_sigkill_of_the_writer(tmp_path):
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    path = tmp_path / "killed.parquet"
    proc = subprocess.Popen(
        [sys.executable, str(script), str(path)], stdout=subprocess.PIPE, text=True
    )
    try:
        reported = [int(proc.stdout.readline()) for _ in range(5)]
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    assert not path.exists()  # never closed: only the stream is there
    rec = read_stream(stream_path(path))
    n = len(rec)
    assert n >= reported[-1] > 0  # every row the writer had flushed before the kill
    k = np.arange(n, dtype=float)
    np.testing.assert_array_equal(rec["ctrl_k"], k)  # a prefix of the rows, in order, intact
    np.testing.assert_array_equal(rec["fx"], 3.0 * k)
    # and it saves as an ordinary recording
    rec.save(tmp_path / "recovered.parquet")
    assert len(load_recording(tmp_path / "recovered.parquet")) == n


def test_robot_columns_are_the_recording_schema():
    from wmm_assist.io.schema import SCHEMA_UNITS

    documented = [c for c in ROBOT_COLUMNS if c in SCHEMA_UNITS]
    # every robot column but the commanded rates and torques is a documented schema column
    rest = set(ROBOT_COLUMNS) - set(documented)
    assert all(c.startswith(("tau_", "wheel_", "cmd_joint_")) for c in rest)
    assert len(ROBOT_COLUMNS) == len(set(ROBOT_COLUMNS))
    from test_runtime_fakes import make_state
    from wmm_assist.core.types import Command
    from wmm_assist.runtime.columns import robot_values

    values = robot_values(make_state(1.5), Command(np.arange(4.0), np.arange(7.0)))
    assert len(values) == len(ROBOT_COLUMNS)
    row = dict(zip(ROBOT_COLUMNS, values, strict=True))
    assert row["t"] == 1.5 and row["wheel_RR"] == 3.0 and row["cmd_joint_7"] == 6.0
    assert np.isnan(row["fz"])  # no wrench sample yet
