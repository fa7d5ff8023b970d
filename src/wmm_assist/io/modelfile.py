"""Learned models as plain files: named float arrays plus a JSON header, in one ``.npz``.

The header records the model kind, its format version, its scalar parameters and a SHA-256 of the
arrays, so that a corrupt, truncated, edited or mismatched file is refused with a clear message
instead of being half-loaded. Files open with ``numpy.load`` in any Python session.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ModelFileError
from .atomic import atomic_write

FORMAT = "wmm-assist-model"
_HEADER = "__header__"


def _digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for key in sorted(arrays):
        a = np.ascontiguousarray(arrays[key])
        h.update(key.encode())
        h.update(str(a.dtype).encode())
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def save_model(
    path: str | Path,
    kind: str,
    version: int,
    arrays: dict[str, np.ndarray],
    params: dict[str, Any] | None = None,
) -> Path:
    """Write a model file; returns the path written (``.npz`` appended if missing).

    ``params`` must be JSON-serialisable (numbers, strings, lists, dicts).
    """
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    arrays = {k: np.asarray(v) for k, v in arrays.items()}
    if _HEADER in arrays:
        raise ValueError(f"array name {_HEADER!r} is reserved")
    header = {
        "format": FORMAT,
        "kind": kind,
        "version": int(version),
        "params": params or {},
        "sha256": _digest(arrays),
    }
    payload = dict(arrays)
    payload[_HEADER] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda fh: np.savez(fh, **payload))
    return path


def load_model(
    path: str | Path, kind: str, versions: tuple[int, ...] = (1,)
) -> tuple[dict[str, np.ndarray], dict[str, Any], int]:
    """Read a model file written by :func:`save_model`.

    Returns ``(arrays, params, version)``. Raises :class:`ModelFileError` when the file is missing,
    not a model file, of another ``kind``, of a version not in ``versions``, or corrupt.
    """
    path = Path(path)
    if not path.exists():
        raise ModelFileError(f"model file {path} does not exist")
    if path.is_dir():
        raise ModelFileError(f"{path} is a folder, not a wmm-assist model file (.npz)")
    with path.open("rb") as fh:
        magic = fh.read(4)
    if magic != b"PK\x03\x04":  # every .npz is a zip archive; anything else is not a model
        raise ModelFileError(
            f"{path} is not a wmm-assist model file ({_looks_like(magic, path)}); give the "
            "model.npz that 'wmm-assist learn' wrote"
        )
    try:
        with np.load(path, allow_pickle=False) as data:
            contents = {k: data[k] for k in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        # never repeat NumPy's advice to allow pickles: a model file holds none
        detail = type(exc).__name__ if "pickle" in str(exc) else f"{type(exc).__name__}: {exc}"
        raise ModelFileError(
            f"{path} is not a wmm-assist model file (not a readable .npz: {detail})"
        ) from exc
    raw = contents.pop(_HEADER, None)
    if raw is None:
        raise ModelFileError(f"model file {path} has no wmm-assist header")
    try:
        header = json.loads(bytes(raw.astype(np.uint8)).decode())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelFileError(f"model file {path} has a corrupt header") from exc
    if header.get("format") != FORMAT:
        raise ModelFileError(f"model file {path} is not a wmm-assist model")
    if header.get("kind") != kind:
        raise ModelFileError(
            f"model file {path} holds a {header.get('kind')!r} model, expected {kind!r}"
        )
    if header.get("version") not in versions:
        raise ModelFileError(
            f"model file {path} has format version {header.get('version')}, "
            f"this wmm-assist reads {list(versions)}"
        )
    if header.get("sha256") != _digest(contents):
        raise ModelFileError(f"model file {path} is corrupt: its checksum does not match")
    return contents, header.get("params", {}), int(header["version"])


def _looks_like(magic: bytes, path: Path) -> str:
    """A few words on what the file seems to be, from its first bytes."""
    if magic == b"PAR1":
        return "it is a Parquet file, e.g. a recording"
    if magic[:1] in (b"{", b"["):
        return "it looks like JSON text"
    if magic.startswith(b"\x93NUM"):
        return "it is a bare .npy array"
    if path.suffix.lower() in (".csv", ".txt", ".toml", ".yaml", ".yml"):
        return f"it is a {path.suffix.lower()} text file"
    return "it is not a .npz archive"
