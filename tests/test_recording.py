"""Recordings: exact Parquet/CSV round trips, refusal of bad files, the append builder."""

import csv
import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import RecordingError
from wmm_assist.io.recording import Recording, RecordingBuilder
from wmm_assist.io.recording_files import load_recording, save_recording, sidecar_path

FORMATS = ["parquet", "csv"]


def _bits(a):
    """Bit patterns, with every NaN mapped to one pattern."""
    a = np.where(np.isnan(a), np.nan, a)
    return a.view(np.int64)


def _awkward_floats(n, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n) * 10.0 ** rng.integers(-300, 300, n)
    special = [0.0, -0.0, 5e-324, -2.2250738585072014e-308, 1.7976931348623157e308, 0.1, 1 / 3]
    special += [np.inf, -np.inf, np.nan]
    return np.concatenate([x, special])


def _sample(n=200):
    x = _awkward_floats(n)
    t = np.cumsum(np.full(x.shape[0], 0.001))
    return Recording.from_columns(
        {"t": t, "fx": x, "weird name, with comma": x[::-1].copy(), "fz": np.sin(t)},
        metadata={"source": "unit test", "config": {"walker": {"gain": 2.0, "mode": "vac"}}},
        events=[(0.05, "start", ""), (0.1, "phase", 'lift "quoted"\nnewline')],
    )


@pytest.mark.parametrize("fmt", FORMATS)
def test_round_trip_is_bit_exact(tmp_path, fmt):
    rec = _sample()
    path = rec.save(tmp_path / f"rec.{fmt}")
    back = load_recording(path)
    assert back == rec
    assert back.names == rec.names
    for n in rec.names:
        assert np.array_equal(_bits(back[n]), _bits(rec[n])), n
    assert back.metadata["source"] == "unit test"
    assert back.metadata["units"]["fx"] == "N"
    assert back.events == rec.events
    assert back.path == path


@settings(max_examples=30, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=0, max_size=30),
    st.sampled_from(FORMATS),
)
def test_round_trip_property(tmp_path, values, fmt):
    rec = Recording.from_columns({"a": values, "b": values[::-1]})
    path = rec.save(tmp_path / f"p.{fmt}", overwrite=True)
    back = load_recording(path)
    assert back == rec
    assert np.array_equal(_bits(back["a"]), _bits(rec["a"]))


def test_csv_is_plain_numbers_and_agrees_with_numpy(tmp_path):
    t = np.linspace(0.0, 1.0, 11)
    rec = Recording.from_columns({"t": t, "fz": -9.81 * t**2})
    path = rec.save(tmp_path / "r.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == "t,fz"
    rows = list(csv.reader(lines[1:]))
    assert all(len(r) == 2 for r in rows) and len(rows) == 11
    # an independent parser reads the same numbers
    arr = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(arr[:, 0], t)
    np.testing.assert_array_equal(arr[:, 1], -9.81 * t**2)
    side = json.loads(sidecar_path(path).read_text())
    assert side["columns"] == ["t", "fz"] and side["metadata"]["units"]["fz"] == "N"


def test_parquet_metadata_is_in_the_schema(tmp_path):
    rec = _sample(5)
    path = rec.save(tmp_path / "r.parquet")
    table = pq.read_table(path)
    assert table.column_names == rec.names
    assert all(pa.types.is_float64(c.type) for c in table.columns)
    header = json.loads(table.schema.metadata[b"wmm_assist"])
    assert header["metadata"]["source"] == "unit test"
    assert header["events"][0] == [0.05, "start", ""]


@pytest.mark.parametrize("fmt", FORMATS)
def test_refuses_to_overwrite(tmp_path, fmt):
    rec = _sample(3)
    path = rec.save(tmp_path / f"r.{fmt}")
    before = path.read_bytes()
    other = Recording.from_columns({"t": [0.0, 1.0]})
    with pytest.raises(RecordingError, match="exists already; pass overwrite=True"):
        other.save(path)
    assert path.read_bytes() == before
    other.save(path, overwrite=True)
    assert load_recording(path) == other


def test_csv_refuses_when_only_the_sidecar_exists(tmp_path):
    path = tmp_path / "r.csv"
    sidecar_path(path).write_text("{}")
    with pytest.raises(RecordingError, match=r"r\.csv\.meta\.json exists already"):
        _sample(3).save(path)
    assert not path.exists()


def test_foreign_parquet_keeps_every_column(tmp_path):
    path = tmp_path / "foreign.parquet"
    table = pa.table(
        {
            "t": pa.array([0.0, 0.5, 1.0]),
            "count": pa.array([1, 2, 3], type=pa.int32()),
            "flag": pa.array([True, False, True]),
            "fz": pa.array([1.0, None, 3.0]),
        }
    )
    pq.write_table(table, path)
    rec = load_recording(path)
    assert rec.names == ["t", "count", "flag", "fz"]
    np.testing.assert_array_equal(rec["count"], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(rec["flag"], [1.0, 0.0, 1.0])
    assert np.isnan(rec["fz"][1]) and rec["fz"][2] == 3.0
    assert rec["count"].dtype == np.float64


def test_foreign_csv_without_sidecar(tmp_path):
    path = tmp_path / "lab.csv"
    path.write_text("t,fx,fz\n0,1.5,2\n0.01, 2.5 ,\n\n0.02,1e-3,-inf\n")
    rec = load_recording(path)
    assert rec.names == ["t", "fx", "fz"]
    np.testing.assert_array_equal(rec["fx"], [1.5, 2.5, 1e-3])
    assert np.isnan(rec["fz"][1]) and rec["fz"][2] == -np.inf
    assert rec.metadata == {"units": {"t": "s", "fx": "N", "fz": "N"}}


# -- corrupted and wrong files ---------------------------------------------------------------
def test_truncated_parquet(tmp_path):
    path = _sample(50).save(tmp_path / "r.parquet")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(RecordingError, match=r"r\.parquet is not a readable Parquet file"):
        load_recording(path)


def test_parquet_with_text_column(tmp_path):
    path = tmp_path / "r.parquet"
    pq.write_table(pa.table({"t": [0.0, 1.0], "label": ["a", "b"]}), path)
    with pytest.raises(RecordingError, match=r"column 'label' is not numeric \(Arrow type string"):
        load_recording(path)


def test_csv_text_cell_names_column_and_line(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("t,fx,fz\n0,1,2\n0.1,1,2\n0.2,oops,2\n")
    with pytest.raises(RecordingError, match=r"column 'fx' on line 4 holds 'oops', which is not"):
        load_recording(path)


def test_csv_ragged_line(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("t,fx\n0,1\n0.1\n")
    with pytest.raises(RecordingError, match="line 3 has 1 cells, the header has 2"):
        load_recording(path)


@pytest.mark.parametrize("content", ["", "\n\n"])
def test_empty_csv(tmp_path, content):
    path = tmp_path / "r.csv"
    path.write_text(content)
    with pytest.raises(RecordingError, match=r"r\.csv is empty"):
        load_recording(path)


def test_empty_parquet_file(tmp_path):
    path = tmp_path / "r.parquet"
    path.write_bytes(b"")
    with pytest.raises(RecordingError, match=r"is empty \(0 bytes\)"):
        load_recording(path)


def test_duplicate_and_empty_header_cells(tmp_path):
    path = tmp_path / "dup.csv"
    path.write_text("t,fx,fx\n0,1,2\n")
    with pytest.raises(RecordingError, match=r"duplicate column names \['fx'\]"):
        load_recording(path)
    path = tmp_path / "blank.csv"
    path.write_text("t,,fz\n0,1,2\n")
    with pytest.raises(RecordingError, match="header cell 2 is empty"):
        load_recording(path)


def test_corrupt_sidecar(tmp_path):
    path = _sample(3).save(tmp_path / "r.csv")
    sidecar_path(path).write_text("{not json")
    with pytest.raises(RecordingError, match=r"meta\.json is not valid JSON"):
        load_recording(path)


def test_missing_file_and_unknown_format(tmp_path):
    with pytest.raises(RecordingError, match=r"nope\.csv does not exist"):
        load_recording(tmp_path / "nope.csv")
    with pytest.raises(RecordingError, match=r"unknown recording format '\.xlsx'"):
        load_recording(tmp_path / "data.xlsx")
    with pytest.raises(RecordingError, match="unknown recording format 'hdf5'"):
        save_recording(_sample(3), tmp_path / "x.parquet", format="hdf5")


def test_newer_version_refused(tmp_path):
    path = _sample(3).save(tmp_path / "r.csv")
    side = json.loads(sidecar_path(path).read_text())
    side["version"] = 99
    sidecar_path(path).write_text(json.dumps(side))
    with pytest.raises(RecordingError, match="format version 99"):
        load_recording(path)


# -- the container ---------------------------------------------------------------------------
def test_constructor_checks():
    with pytest.raises(RecordingError, match="column 'b' has 2 rows, the others have 3"):
        Recording({"a": [1, 2, 3], "b": [1, 2]})
    with pytest.raises(RecordingError, match="must be 1-D"):
        Recording({"a": [[1, 2]]})
    with pytest.raises(RecordingError, match="column 'a' is not numeric"):
        Recording({"a": ["x", "y"]})
    with pytest.raises(RecordingError, match="JSON-serialisable"):
        Recording({"a": [1.0]}, metadata={"obj": object()})
    with pytest.raises(RecordingError, match="event time must be finite"):
        Recording({"a": [1.0]}, events=[(np.nan, "x", "")])
    rec = Recording({"t": [0.0, 1.0], "fx": [2.0, 3.0]})
    with pytest.raises(RecordingError, match="has no column 'fy'; columns present: t, fx"):
        rec["fy"]
    np.testing.assert_array_equal(rec.stack(["fx", "t"]), [[2.0, 0.0], [3.0, 1.0]])


def test_columns_are_copied():
    src = np.array([1.0, 2.0])
    rec = Recording({"a": src})
    src[0] = 99.0
    assert rec["a"][0] == 1.0


def test_user_units_are_kept():
    rec = Recording({"fx": [1.0], "custom": [2.0]}, metadata={"units": {"fx": "kgf"}})
    assert rec.unit("fx") == "kgf"  # the user's unit wins over the schema's
    assert rec.unit("custom") is None


# -- the builder -----------------------------------------------------------------------------
def test_builder_matches_from_columns_and_grows_geometrically():
    names = ["t", "fx", "fz"]
    b = RecordingBuilder(names, capacity=1)
    capacities = set()
    rows = np.random.default_rng(1).standard_normal((1000, 3))
    for i, row in enumerate(rows):
        if i % 2:
            b.append(dict(zip(names, row, strict=True)))
        else:
            b.append(row)
        capacities.add(b._buf.shape[0])
    b.add_event(0.5, "switch", "delta1")
    rec = b.build({"source": "sim"})
    expected = Recording.from_columns(
        {n: rows[:, i] for i, n in enumerate(names)}, {"source": "sim"}, [(0.5, "switch", "delta1")]
    )
    assert rec == expected
    # doubling: 1, 2, 4, ..., 1024 -> 11 allocations for 1000 rows (amortised O(1) appends)
    assert sorted(capacities) == [2**k for k in range(11)]
    b.append(rows[0])  # the builder stays usable after build()
    assert len(b) == 1001 and len(rec) == 1000


def test_builder_extend_and_errors():
    b = RecordingBuilder(["a", "b"], capacity=2)
    b.extend(np.arange(10.0).reshape(5, 2))
    b.append({"b": -1.0, "a": -2.0})
    rec = b.build()
    np.testing.assert_array_equal(rec["a"], [0, 2, 4, 6, 8, -2])
    np.testing.assert_array_equal(rec["b"], [1, 3, 5, 7, 9, -1])
    with pytest.raises(RecordingError, match=r"missing \['b'\], unknown \['c'\]"):
        b.append({"a": 1.0, "c": 2.0})
    with pytest.raises(RecordingError, match=r"row has shape \(3,\)"):
        b.append([1.0, 2.0, 3.0])
    with pytest.raises(RecordingError, match="distinct"):
        RecordingBuilder(["a", "a"])
    assert len(b) == 6  # failed appends add nothing


@pytest.mark.parametrize("fmt", FORMATS)
def test_saved_recordings_are_readable_by_others(tmp_path, fmt):
    import os
    import stat

    old = os.umask(0o022)
    try:
        path = save_recording(Recording({"t": [0.0, 1.0]}), tmp_path / f"r.{fmt}")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp file left
