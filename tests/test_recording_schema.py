"""The recording schema: validation messages and derived tool velocity."""

import numpy as np
import pytest

from wmm_assist.core.errors import RecordingError
from wmm_assist.io.recording import Recording
from wmm_assist.io.schema import (
    COMANIP_REQUIRED,
    SCHEMA,
    SCHEMA_UNITS,
    validate_recording,
    with_tool_velocity,
)


def _walker(n=5, **extra):
    t = np.arange(n) * 0.01
    cols = {"t": t, "base_x": 0.1 * t, "fx": np.ones(n), "fz": -np.ones(n), **extra}
    return Recording.from_columns(cols)


def test_schema_names_are_unique_and_units_si():
    names = [c.name for c in SCHEMA]
    assert len(names) == len(set(names))
    assert {"t", "fx", "tz", "joint_7", "phase", "tool_qw"} <= set(names)
    assert SCHEMA_UNITS["fx"] == "N" and SCHEMA_UNITS["tx"] == "N m"
    assert SCHEMA_UNITS["base_yaw"] == "rad" and SCHEMA_UNITS["tool_vx"] == "m/s"


def test_valid_walker_and_comanip_recordings_pass():
    rec = _walker()
    assert validate_recording(rec, kind="walker") is rec
    tool = Recording.from_columns(
        {"t": [0.0, 1.0], "tool_x": [0.0, 1.0], "fx": [0, 0], "fz": [1, 2]}
    )
    validate_recording(tool, kind="walker")  # tool_x stands in for base_x
    n = 4
    co = {c: np.zeros(n) for c in COMANIP_REQUIRED}
    co["t"] = np.arange(n, dtype=float)
    co["phase"] = np.array([0, 1, 2, 3.0])
    validate_recording(Recording.from_columns(co), kind="comanip")


def test_missing_column_lists_present_columns():
    rec = Recording.from_columns({"t": [0.0, 1.0], "fx": [0.0, 0.0], "fz": [0.0, 0.0]})
    with pytest.raises(RecordingError) as err:
        validate_recording(rec, kind="walker")
    msg = str(err.value)
    assert "none of the columns ['base_x', 'tool_x'] (needed for a walker recording)" in msg
    assert msg.endswith("columns present: t, fx, fz")
    assert "\n" not in msg
    with pytest.raises(RecordingError, match="no column 'tool_z' .needed for a comanip"):
        validate_recording(
            Recording.from_columns({"t": [0.0], "tool_x": [0], "tool_y": [0], "fz": [0]}),
            kind="comanip",
        )


def test_empty_recording():
    rec = Recording.from_columns({"t": [], "fx": []})
    with pytest.raises(RecordingError, match="is empty: it has no rows"):
        validate_recording(rec, kind="walker")


def test_nan_in_required_column_names_column_and_row():
    fz = -np.ones(5)
    fz[[2, 4]] = np.nan
    rec = _walker(fz=fz)
    with pytest.raises(
        RecordingError, match=r"column 'fz' has NaN at data row 3 \(and 1 more rows\)"
    ):
        validate_recording(rec, kind="walker")
    # NaN in a column nobody requires is fine
    validate_recording(_walker(fy=np.full(5, np.nan)), kind="walker")


def test_time_must_increase_strictly():
    rec = Recording.from_columns({"t": [0.0, 0.1, 0.1, 0.3], "fz": [0, 0, 0, 0]})
    with pytest.raises(
        RecordingError, match=r"not strictly increasing at data row 3 \(t = 0.1 on the row before"
    ):
        validate_recording(rec, ["t"])


def test_phase_codes_and_partial_quaternion():
    with pytest.raises(RecordingError, match="column 'phase' has 7.0 at data row 2"):
        validate_recording(_walker(n=2, phase=np.array([0.0, 7.0])), kind="walker")
    with pytest.raises(RecordingError, match="only .'tool_qw', 'tool_qx'. of the tool quaternion"):
        validate_recording(_walker(n=2, tool_qw=np.ones(2), tool_qx=np.zeros(2)), kind="walker")


def test_nan_rows_and_text_errors_count_alike(tmp_path):
    """A NaN in a CSV names the same file line a text error on that cell would."""
    good = "t,base_x,fx,fz\n0.0,0.0,1.0,-1.0\n0.1,0.0,1.0,-1.0\n"
    nan = tmp_path / "nan.csv"
    nan.write_text(good + "0.2,0.0,1.0,nan\n")
    with pytest.raises(RecordingError, match=r"'fz' has NaN at data row 3 \(line 4 of the file\)"):
        validate_recording(nan, kind="walker")
    text = tmp_path / "text.csv"
    text.write_text(good + "0.2,0.0,1.0,abc\n")
    with pytest.raises(RecordingError, match=r"column 'fz' on line 4 holds 'abc'"):
        validate_recording(text, kind="walker")


def test_path_input_and_unknown_kind(tmp_path):
    with pytest.raises(RecordingError, match=r"missing\.parquet does not exist"):
        validate_recording(tmp_path / "missing.parquet", kind="walker")
    path = _walker().save(tmp_path / "w.parquet")
    rec = validate_recording(path, kind="walker")
    assert rec.path == path
    with pytest.raises(RecordingError, match="unknown recording kind 'rowing'"):
        validate_recording(rec, kind="rowing")


def test_derived_tool_velocity_is_exact_for_quadratic_motion():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.005, 0.02, 40))  # non-uniform sampling
    a = np.array([0.3, -1.2, 0.7])
    v0 = np.array([0.1, 0.0, -0.5])
    pos = {f"tool_{c}": v0[i] * t + 0.5 * a[i] * t**2 for i, c in enumerate("xyz")}
    rec = Recording.from_columns({"t": t, **pos, "fz": np.zeros_like(t)})
    out = with_tool_velocity(rec)
    for i, c in enumerate("xyz"):
        np.testing.assert_allclose(out[f"tool_v{c}"], v0[i] + a[i] * t, rtol=0, atol=1e-10)
    assert "finite differences of tool_x" in out.metadata["derived"]["tool_vx"]
    assert out.unit("tool_vz") == "m/s"
    assert "derived" not in rec.metadata  # the input is not changed


def test_existing_velocity_is_kept():
    t = np.linspace(0, 1, 5)
    given = np.full(5, 42.0)
    rec = Recording.from_columns({"t": t, "tool_x": t, "tool_y": t, "tool_z": t, "tool_vx": given})
    out = with_tool_velocity(rec)
    np.testing.assert_array_equal(out["tool_vx"], given)
    np.testing.assert_allclose(out["tool_vy"], 1.0)
    assert set(out.metadata["derived"]) == {"tool_vy", "tool_vz"}
