"""Config files: TOML/YAML loading, dataclass building with dotted-key errors, TOML round trip."""

from __future__ import annotations

import enum
import math
import tomllib
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from wmm_assist.core.errors import ConfigError, ParameterError
from wmm_assist.core.validation import finite_array, in_range, positive, positive_int
from wmm_assist.io.config import dump_toml, from_mapping, load_config, to_mapping


class Mode(enum.Enum):
    VAC = "vac"
    CLASSIC = "classic"


@dataclass(frozen=True)
class Axis:
    inertia: float = 75.0
    damping: float = 150.0

    def __post_init__(self):
        positive("Axis.inertia", self.inertia)
        positive("damping", self.damping)


@dataclass(frozen=True)
class Walker:
    x: Axis = field(default_factory=Axis)
    yaw: Axis = field(default_factory=lambda: Axis(5.0, 10.0))
    gain: float = 2.0
    n_basis: int = 25
    coupling: bool = True
    load: Literal["downward", "magnitude"] = "downward"
    mode: Mode = Mode.VAC
    limits: tuple[float, float, float] = (0.5, 0.5, 1.0)
    weights: tuple[float, ...] = (1.0, 0.5)
    label: str = 'gait "A"\tline\n2'
    m_limit: float | None = None

    def __post_init__(self):
        in_range("gain", self.gain, 0.0, 10.0)
        positive_int("n_basis", self.n_basis)


@dataclass(frozen=True)
class Experiment:
    walker: Walker = field(default_factory=Walker)
    seed: int = 0
    duration: float = 20.0
    name: str = "vac"


@dataclass(frozen=True)
class WithArray:
    w: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        finite_array("w", self.w, (None,))


@dataclass(frozen=True)
class Required:
    mass: float


# -- loading files ---------------------------------------------------------------------------
def test_load_toml_and_yaml_agree(tmp_path):
    toml = tmp_path / "c.toml"
    toml.write_text(
        "seed = 3\n[walker]\ngain = 1e-3\nlimits = [1, 2, 3]\n[walker.x]\ninertia = 5\n"
    )
    yml = tmp_path / "c.yaml"
    yml.write_text("seed: 3\nwalker:\n  gain: 1e-3\n  limits: [1, 2, 3]\n  x:\n    inertia: 5\n")
    a, b = load_config(toml), load_config(yml)
    assert a == b == {"seed": 3, "walker": {"gain": 1e-3, "limits": [1, 2, 3], "x": {"inertia": 5}}}
    assert isinstance(b["walker"]["gain"], float)  # PyYAML alone would give the string '1e-3'
    exp = from_mapping(Experiment, a)
    assert exp.walker.x == Axis(5.0, 150.0) and exp.walker.limits == (1.0, 2.0, 3.0)
    assert exp == from_mapping(Experiment, b)


def test_yaml_special_floats_and_empty(tmp_path):
    yml = tmp_path / "c.yml"
    yml.write_text("a: .inf\nb: -.inf\nc: 1.5e+3\nd: 2\ne: '1e-3'\n")
    d = load_config(yml)
    assert d["a"] == math.inf and d["b"] == -math.inf and d["c"] == 1500.0
    assert d["d"] == 2 and isinstance(d["d"], int) and d["e"] == "1e-3"
    empty = tmp_path / "e.yaml"
    empty.write_text("")
    assert load_config(empty) == {}


def test_load_errors(tmp_path):
    with pytest.raises(ConfigError, match="expected an existing file"):
        load_config(tmp_path / "none.toml")
    with pytest.raises(ConfigError, match=r"expected a file ending in \.toml, \.yaml or \.yml"):
        load_config(tmp_path / "c.ini")
    bad = tmp_path / "bad.toml"
    bad.write_text("[walker\ngain = 1\n")
    with pytest.raises(ConfigError, match=r"expected valid TOML \(.*line 1"):
        load_config(bad)
    bad = tmp_path / "bad.yaml"
    bad.write_text("walker: [1, 2\n")
    with pytest.raises(ConfigError, match="expected valid YAML"):
        load_config(bad)
    lst = tmp_path / "list.yaml"
    lst.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="a mapping of keys to values at top level"):
        load_config(lst)
    nonstr = tmp_path / "keys.yaml"
    nonstr.write_text("walker:\n  1: 2\n")
    with pytest.raises(ConfigError, match=r"walker\.1 = 1 is not allowed: expected a string key"):
        load_config(nonstr)


# -- from_mapping ----------------------------------------------------------------------------
def test_defaults_and_conversion():
    assert from_mapping(Experiment, {}) == Experiment()
    exp = from_mapping(
        Experiment,
        {
            "walker": {"gain": 3, "mode": "classic", "weights": [1, 2, 3], "m_limit": 0.4},
            "duration": 5,
        },
    )
    assert exp.walker.gain == 3.0 and isinstance(exp.walker.gain, float)
    assert exp.walker.mode is Mode.CLASSIC
    assert exp.walker.weights == (1.0, 2.0, 3.0)
    assert exp.walker.m_limit == 0.4 and exp.duration == 5.0
    arr = from_mapping(WithArray, {"w": [1, 2.5]}).w
    assert isinstance(arr, np.ndarray) and arr.dtype == float
    np.testing.assert_array_equal(arr, [1.0, 2.5])


def test_unknown_key_lists_valid_keys():
    with pytest.raises(ConfigError) as err:
        from_mapping(Experiment, {"walker": {"x": {"inertai": 5.0}}})
    e = err.value
    assert e.name == "walker.x.inertai"
    assert str(e) == (
        "walker.x.inertai = 5.0 is not allowed: expected a known key of walker.x: inertia, damping"
    )
    with pytest.raises(ConfigError, match="known key of Experiment: walker, seed, duration, name"):
        from_mapping(Experiment, {"sede": 1})
    with pytest.raises(ConfigError, match=r"^exp\.sede = 1 .* known key of exp: walker"):
        from_mapping(Experiment, {"sede": 1}, prefix="exp")


def test_dataclass_validation_is_relabelled_with_the_dotted_key():
    with pytest.raises(ConfigError) as err:
        from_mapping(Experiment, {"walker": {"gain": 12.0}})
    e = err.value
    assert isinstance(e, ParameterError)
    assert (e.name, e.value) == ("walker.gain", 12.0)
    assert str(e) == "walker.gain = 12.0 is not allowed: expected a number in [0.0, 10.0]"
    # "Axis.inertia" (class-qualified by the validator) becomes the dotted key
    with pytest.raises(ConfigError, match=r"^walker\.yaw\.inertia = -1\.0 .* > 0$"):
        from_mapping(Experiment, {"walker": {"yaw": {"inertia": -1}}})
    with pytest.raises(ConfigError, match=r"^cfg\.walker\.x\.damping = 0\.0"):
        from_mapping(Experiment, {"walker": {"x": {"damping": 0.0}}}, prefix="cfg.")
    with pytest.raises(ConfigError, match=r"^w = .* finite values"):
        from_mapping(WithArray, {"w": [1.0, float("nan")]})


@pytest.mark.parametrize(
    ("mapping", "name", "allowed"),
    [
        ({"seed": 1.5}, "seed", "an integer"),
        ({"seed": True}, "seed", "an integer"),
        ({"duration": "long"}, "duration", "a number"),
        ({"duration": False}, "duration", "a number"),
        ({"name": 3}, "name", "a string"),
        ({"walker": 3}, "walker", "a table of keys for Walker"),
        ({"walker": {"coupling": "yes"}}, "walker.coupling", "true or false"),
        ({"walker": {"load": "up"}}, "walker.load", "one of 'downward', 'magnitude'"),
        ({"walker": {"mode": "fast"}}, "walker.mode", "one of 'vac', 'classic'"),
        ({"walker": {"limits": [1, 2]}}, "walker.limits", "a list of 3 items"),
        ({"walker": {"limits": 1.0}}, "walker.limits", "a list"),
        ({"walker": {"weights": [1, "a"]}}, "walker.weights[1]", "a number"),
        ({"walker": {"m_limit": "x"}}, "walker.m_limit", "a number"),
        ({"walker": {"n_basis": 0}}, "walker.n_basis", "an integer >= 1"),
    ],
)
def test_bad_values_name_key_value_and_range(mapping, name, allowed):
    with pytest.raises(ConfigError) as err:
        from_mapping(Experiment, mapping)
    assert err.value.name == name
    assert err.value.allowed == allowed
    assert str(err.value).startswith(f"{name} = ")


def test_required_key():
    with pytest.raises(ConfigError, match=r"^mass = None .*\(this key is required\)$"):
        from_mapping(Required, {})
    assert from_mapping(Required, {"mass": 2}).mass == 2.0
    with pytest.raises(TypeError):
        from_mapping(dict, {})


# -- to_mapping / dump_toml ------------------------------------------------------------------
def test_config_round_trip_through_toml_text():
    exp = Experiment(
        walker=Walker(gain=0.1, weights=(1 / 3, -0.0, 1e-300), mode=Mode.CLASSIC, m_limit=0.25),
        seed=7,
        duration=12.5,
        name="über run",
    )
    text = dump_toml(to_mapping(exp))
    assert "[walker.x]" in text and 'mode = "classic"' in text
    back = from_mapping(Experiment, tomllib.loads(text))
    assert back == exp
    assert math.copysign(1.0, back.walker.weights[1]) == -1.0


def test_defaults_round_trip_with_unset_optional(tmp_path):
    exp = Experiment()
    text = dump_toml(to_mapping(exp))
    assert "# m_limit is not set" in text
    path = tmp_path / "defaults.toml"
    path.write_text(text)
    assert from_mapping(Experiment, load_config(path)) == exp


def test_to_mapping_is_plain_data():
    m = to_mapping(WithArray(np.array([1.0, 2.0])))
    assert m == {"w": [1.0, 2.0]} and type(m["w"][0]) is float
    m = to_mapping(Experiment())
    assert m["walker"]["limits"] == [0.5, 0.5, 1.0] and m["walker"]["mode"] == "vac"
    assert to_mapping({"a": np.int64(3), "b": (np.float32(0.5),)}) == {"a": 3, "b": [0.5]}


def test_dump_toml_refuses_what_toml_cannot_hold():
    with pytest.raises(TypeError, match="set"):
        dump_toml({"a": {1, 2}})
    with pytest.raises(TypeError, match="None inside a list"):
        dump_toml({"a": [1, None]})
    assert dump_toml({}) == ""


_keys = st.text(min_size=1, max_size=8)
_scalars = (
    st.booleans()
    | st.integers(-(2**63), 2**63 - 1)
    | st.floats(allow_nan=False)
    | st.text(max_size=12)
)
_values = st.recursive(
    _scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(_keys, inner, max_size=3),
    max_leaves=12,
)


@given(st.dictionaries(_keys, _values, max_size=5))
def test_dump_toml_is_read_back_by_tomllib(mapping):
    assert tomllib.loads(dump_toml(mapping)) == mapping


def test_dump_toml_nan_and_quoted_keys():
    text = dump_toml({"a.b": float("nan"), "with space": {"x": -math.inf}})
    back = tomllib.loads(text)
    assert math.isnan(back["a.b"]) and back["with space"] == {"x": -math.inf}


def test_dump_toml_quotes_a_key_with_a_trailing_newline():
    for mapping in ({"0\n": {}}, {"0\n": []}, {"a": {"b\n": 1}}):
        assert tomllib.loads(dump_toml(mapping)) == mapping
