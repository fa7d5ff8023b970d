"""A file that is not a model is named as such; the message never suggests allow_pickle."""

import numpy as np
import pytest

from wmm_assist.core.errors import ModelFileError
from wmm_assist.io.modelfile import load_model, save_model
from wmm_assist.io.recording import Recording


@pytest.mark.parametrize(
    ("name", "write", "words"),
    [
        ("rec.parquet", lambda p: Recording({"t": [0.0, 1.0]}).save(p), "Parquet file"),
        ("rec.csv", lambda p: p.write_text("t,fx\n0,1\n"), ".csv text file"),
        ("a.npy", lambda p: np.save(p, np.arange(3)), "bare .npy array"),
        ("m.json", lambda p: p.write_text('{"a": 1}'), "JSON"),
    ],
)
def test_not_a_model_file(tmp_path, name, write, words):
    path = tmp_path / name
    write(path)
    with pytest.raises(ModelFileError) as err:
        load_model(path, "gait-model")
    msg = str(err.value)
    assert "is not a wmm-assist model file" in msg and words in msg
    assert "pickle" not in msg.lower()


def test_a_pickled_npz_is_refused_without_pickle_advice(tmp_path):
    path = tmp_path / "obj.npz"
    np.savez(path, obj=np.array([{"a": 1}], dtype=object))
    with pytest.raises(ModelFileError) as err:
        load_model(path, "gait-model")
    assert "not a wmm-assist model file" in str(err.value)
    assert "allow_pickle" not in str(err.value)


def test_round_trip_still_loads(tmp_path):
    path = save_model(tmp_path / "m.npz", "gait-model", 1, {"w": np.arange(4.0)}, {"k": 1})
    arrays, params, version = load_model(path, "gait-model")
    assert arrays["w"].tolist() == [0.0, 1.0, 2.0, 3.0] and params == {"k": 1} and version == 1
