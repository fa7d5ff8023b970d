"""Configuration files (TOML or YAML) to and from frozen parameter dataclasses.

- :func:`load_config` reads a ``.toml`` (``tomllib``) or ``.yaml``/``.yml`` (PyYAML) file into a
  dict.
- :func:`from_mapping` builds a (nested) dataclass from a dict: unknown keys are refused with the
  list of valid keys, values are converted as the field types say (lists to tuples or arrays),
  and the dataclass's own validation errors come back labelled with the dotted key.
- :func:`to_mapping` turns a dataclass back into plain dicts, lists and numbers, and
  :func:`dump_toml` writes such a dict as TOML that loads back to the same values.

Every error is a :class:`~wmm_assist.core.errors.ConfigError` whose ``name`` is the dotted key.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math
import re
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ConfigError, ParameterError

_SUFFIXES = {".toml": "toml", ".yaml": "yaml", ".yml": "yaml"}


# -- reading files ---------------------------------------------------------------------------
def load_config(path: str | Path) -> dict[str, Any]:
    """Read a TOML or YAML configuration file into a dict (a mapping at top level).

    Raises
    ------
    ConfigError
        Missing file, unknown suffix, a syntax error (with the parser's message), a top level
        that is not a mapping, or a YAML key that is not a string.
    """
    path = Path(path)
    kind = _SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise ConfigError("config file", str(path), "a file ending in .toml, .yaml or .yml")
    if not path.is_file():
        raise ConfigError("config file", str(path), "an existing file")
    text = path.read_text(encoding="utf-8")
    if kind == "toml":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError("config file", str(path), f"valid TOML ({exc})") from exc
    else:
        data = _load_yaml(path, text)
    return data


def _load_yaml(path: Path, text: str) -> dict[str, Any]:
    import yaml

    try:
        data = yaml.load(text, Loader=_yaml_loader())  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        detail = " ".join(str(exc).split())
        raise ConfigError("config file", str(path), f"valid YAML ({detail})") from exc
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError("config file", str(path), "a mapping of keys to values at top level")
    _check_keys(data, "")
    return data


def _check_keys(data: Any, prefix: str) -> None:
    if isinstance(data, dict):
        for key, value in data.items():
            if not isinstance(key, str):
                raise ConfigError(f"{prefix}{key!r}", key, "a string key (quote it in YAML)")
            _check_keys(value, f"{prefix}{key}.")
    elif isinstance(data, list):
        for i, value in enumerate(data):
            _check_keys(value, f"{prefix}[{i}].")


# YAML 1.1 (PyYAML) reads ``1e-3`` as a string; accept the float forms TOML and YAML 1.2 accept.
_YAML_FLOAT = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


@functools.cache
def _yaml_loader() -> type:
    """A SafeLoader whose float resolver also accepts ``1e-3`` (built once)."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    Loader.yaml_implicit_resolvers = {
        k: [r for r in v if r[0] != "tag:yaml.org,2002:float"]
        for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    Loader.add_implicit_resolver("tag:yaml.org,2002:float", _YAML_FLOAT, list("-+0123456789."))
    return Loader


# -- mapping -> dataclass --------------------------------------------------------------------
def from_mapping(cls: type, mapping: Mapping[str, Any], prefix: str = "") -> Any:
    """Build dataclass ``cls`` from ``mapping``, recursing into nested dataclass fields.

    Parameters
    ----------
    cls : dataclass type
        The (frozen) parameter dataclass to build.
    mapping : mapping of str to value
        Keys are field names; absent keys take the field default.
    prefix : str
        Dotted path of ``mapping`` inside the file (e.g. ``"walker"``), used in messages.

    Raises
    ------
    ConfigError
        ``name`` is the dotted key: an unknown key (the message lists the valid keys), a value
        of the wrong type, a missing required key, or a value the dataclass rejects (its
        :class:`ParameterError` relabelled with the dotted key).
    """
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise TypeError(f"from_mapping needs a dataclass type, got {cls!r}")
    dotted = prefix + "." if prefix and not prefix.endswith(".") else prefix
    where = dotted[:-1] or cls.__name__
    if not isinstance(mapping, Mapping):
        raise ConfigError(where, mapping, f"a table of keys for {cls.__name__}")
    fields = [f for f in dataclasses.fields(cls) if f.init]
    valid = [f.name for f in fields]
    for key in mapping:
        if key not in valid:
            raise ConfigError(
                f"{dotted}{key}",
                mapping[key],
                f"a known key of {where}: {', '.join(valid)}",
            )
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, Any] = {}
    for f in fields:
        name = f"{dotted}{f.name}"
        if f.name in mapping:
            kwargs[f.name] = _convert(hints.get(f.name, Any), mapping[f.name], name)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(name, None, "a value (this key is required)")
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except ParameterError as exc:
        local = str(exc.name)
        own = cls.__name__ + "."
        if local.startswith(own):  # validators often name "ClassName.field"
            local = local[len(own) :]
        raise ConfigError(f"{dotted}{local}", exc.value, exc.allowed) from exc
    except (ValueError, TypeError) as exc:
        raise ConfigError(where, dict(mapping), f"valid {cls.__name__} settings ({exc})") from exc


def _convert(tp: Any, value: Any, name: str) -> Any:
    """Convert ``value`` to type ``tp``; ConfigError naming ``name`` when it does not fit."""
    if tp is Any or tp is object:
        return value
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin is typing.Union or origin is types.UnionType:
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(arg, value, name)
            except ConfigError as exc:
                errors.append(exc.allowed)
        raise ConfigError(name, value, " or ".join(errors))
    if origin is typing.Literal:
        if value in args and all(type(value) is type(a) for a in args if a == value):
            return value
        raise ConfigError(name, value, "one of " + ", ".join(repr(a) for a in args))
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        return from_mapping(tp, value, name)
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        for member in tp:
            if value == member.value or value == member.name:
                return member
        raise ConfigError(name, value, "one of " + ", ".join(repr(m.value) for m in tp))
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(name, value, "true or false")
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise ConfigError(name, value, "an integer")
    if tp is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
        raise ConfigError(name, value, "a number")
    if tp is str:
        if isinstance(value, str):
            return value
        raise ConfigError(name, value, "a string")
    if tp is np.ndarray or origin is np.ndarray:
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ConfigError(name, value, "an array of numbers") from exc
        if arr.dtype == object or any(isinstance(v, bool | str) for v in _flat(value)):
            raise ConfigError(name, value, "an array of numbers")
        return arr
    if origin is tuple or tp is tuple:
        return _convert_tuple(args, value, name)
    if origin is list or tp is list:
        if not isinstance(value, list | tuple):
            raise ConfigError(name, value, "a list")
        item = args[0] if args else Any
        return [_convert(item, v, f"{name}[{i}]") for i, v in enumerate(value)]
    if origin in (dict, Mapping) or tp is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(name, value, "a table")
        item = args[1] if len(args) == 2 else Any
        return {k: _convert(item, v, f"{name}.{k}") for k, v in value.items()}
    return value


def _convert_tuple(args: tuple, value: Any, name: str) -> tuple:
    if not isinstance(value, list | tuple):
        raise ConfigError(name, value, "a list")
    if not args:
        return tuple(value)
    if len(args) == 2 and args[1] is Ellipsis:
        return tuple(_convert(args[0], v, f"{name}[{i}]") for i, v in enumerate(value))
    if len(value) != len(args):
        raise ConfigError(name, value, f"a list of {len(args)} items")
    return tuple(
        _convert(a, v, f"{name}[{i}]") for i, (a, v) in enumerate(zip(args, value, strict=True))
    )


def _flat(value: Any):
    if isinstance(value, list | tuple):
        for v in value:
            yield from _flat(v)
    else:
        yield value


# -- dataclass -> mapping --------------------------------------------------------------------
def to_mapping(obj: Any) -> Any:
    """Plain dicts/lists/numbers/strings for a dataclass instance (recursively).

    Only fields that ``__init__`` takes are written, so ``from_mapping(type(obj),
    to_mapping(obj)) == obj``. Tuples and arrays become lists, enums their value, NumPy scalars
    Python numbers.
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_mapping(getattr(obj, f.name)) for f in dataclasses.fields(obj) if f.init}
    if isinstance(obj, Mapping):
        return {str(k): to_mapping(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_mapping(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, enum.Enum):
        return to_mapping(obj.value)
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj


# -- TOML writer -----------------------------------------------------------------------------
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def dump_toml(mapping: Mapping[str, Any]) -> str:
    """Write a nested dict of numbers, strings, bools and lists as TOML text.

    Sub-dicts become ``[tables]``; dicts inside lists become inline tables. A key whose value
    is None is left out (TOML has no null) and shown as a comment. ``tomllib.loads`` of the
    result gives back ``mapping`` (floats exactly, via ``repr``).

    Raises
    ------
    TypeError
        For values TOML cannot hold here (e.g. dates, sets, objects).
    """
    lines: list[str] = []
    _emit_table(mapping, [], lines)
    return "\n".join(lines) + ("\n" if lines else "")


def _emit_table(table: Mapping[str, Any], path: list[str], lines: list[str]) -> None:
    subtables = []
    for key, value in table.items():
        if not isinstance(key, str):
            raise TypeError(f"TOML keys must be strings, got {key!r}")
        value = to_mapping(value)
        if isinstance(value, Mapping):
            subtables.append((key, value))
        elif value is None:
            lines.append(f"# {_key(key)} is not set")
        else:
            lines.append(f"{_key(key)} = {_value(value)}")
    for key, value in subtables:
        sub = [*path, key]
        if lines:
            lines.append("")
        lines.append("[" + ".".join(_key(k) for k in sub) + "]")
        _emit_table(value, sub, lines)


def _key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _string(key)


def _value(value: Any) -> str:
    value = to_mapping(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        items = []
        for k, v in value.items():
            if v is None:
                raise TypeError(f"TOML cannot hold None inside an inline table (key {k!r})")
            items.append(f"{_key(str(k))} = {_value(v)}")
        return "{" + ", ".join(items) + "}"
    if value is None:
        raise TypeError("TOML cannot hold None inside a list")
    raise TypeError(f"TOML cannot hold {type(value).__name__} value {value!r}")


_ESCAPES = {
    '"': '\\"',
    "\\": "\\\\",
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
}


def _string(text: str) -> str:
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'
