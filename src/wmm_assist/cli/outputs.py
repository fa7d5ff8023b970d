"""Outputs that cannot be lost, and interruptions that say so.

A run writes into ``DIR.incomplete`` next to ``--out DIR`` and moves it into place only when it
is complete. ``--force`` replaces a previous result whole: the old ``DIR`` is kept as
``DIR.previous`` until the new one is in place, so the two never mix. An interrupted or failed
run leaves ``DIR.incomplete`` with a ``status.json`` saying what finished; Ctrl-C (SIGINT) or
SIGTERM ends the command with ``error: interrupted after <what finished>; partial results in
DIR.incomplete`` and exit code 130.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

from ..core.errors import WmmAssistError

STATUS_FILE = "status.json"


class OutputExistsError(WmmAssistError):
    """An output directory or file exists already (and ``--force`` was not given)."""

    exit_code = 7


class Interrupted(BaseException):  # noqa: N818  (not an error of the user's: a request to stop)
    """SIGINT or SIGTERM arrived. A ``BaseException``, so that the ``except Exception`` of a
    reproduction that goes on past one experiment's failure does not swallow it."""

    exit_code = 130

    def __init__(self, message: str = "interrupted"):
        super().__init__(message)
        self.message = message


def _raise_interrupted(signum: int, frame: Any) -> None:
    raise Interrupted(f"interrupted by {signal.Signals(signum).name}")


def install_interrupt_handlers() -> None:
    """SIGINT and SIGTERM raise :class:`Interrupted` (in the main thread only)."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            signal.signal(sig, _raise_interrupted)
        except ValueError:  # not the main thread (e.g. a test runner's worker thread)
            return


def check_out_dir(out: Path, *, force: bool, inputs: Sequence[Path] = ()) -> None:
    """Refuse an ``out`` that would clobber something: an existing file, a non-empty directory
    without ``force``, or (even with ``force``) a directory holding one of the ``inputs``."""
    if not out.exists():
        return
    if not out.is_dir():
        raise OutputExistsError(f"--out {out} is an existing file; give a directory")
    if not any(out.iterdir()):
        return
    if not force:
        raise OutputExistsError(
            f"output directory {out} exists and is not empty; choose another --out "
            "or pass --force to replace it (the old one is kept until the new one is complete)"
        )
    root = out.resolve()
    for p in inputs:
        if Path(p).resolve().is_relative_to(root):
            raise OutputExistsError(
                f"output directory {out} holds the input {p}; choose another --out"
            )


class StagedDir:
    """``with StagedDir(out, force=...) as stage:`` write into ``stage.path``; on a clean exit
    it moves into ``out`` (see the module docstring). ``stage.done(what)`` records progress in
    ``status.json``."""

    def __init__(self, out: Path, *, force: bool, inputs: Sequence[Path] = (), command: str = ""):
        check_out_dir(out, force=force, inputs=inputs)
        self.final = out
        self.path = out.with_name(out.name + ".incomplete")
        self.previous = out.with_name(out.name + ".previous")
        if self.path.exists():
            if not force:
                raise OutputExistsError(
                    f"{self.path} holds the partial results of an interrupted run; remove it "
                    "or pass --force to replace it"
                )
            shutil.rmtree(self.path) if self.path.is_dir() else self.path.unlink()
        self.path.mkdir(parents=True)
        self.finished: list[str] = []
        self.command = command
        self.started = datetime.now().astimezone().isoformat(timespec="seconds")
        self._write_status("running")

    def done(self, what: str) -> None:
        """Record that ``what`` (an experiment, a figure set...) is complete."""
        self.finished.append(what)
        self._write_status("running")

    def finished_text(self) -> str:
        return ", ".join(self.finished) if self.finished else "nothing had finished"

    def _write_status(self, state: str, error: str | None = None) -> None:
        doc = {
            "state": state,
            "command": self.command,
            "started": self.started,
            "finished": self.finished,
        }
        if error:
            doc["error"] = error
        tmp = self.path / (STATUS_FILE + ".tmp")
        tmp.write_text(json.dumps(doc, indent=2) + "\n")
        os.replace(tmp, self.path / STATUS_FILE)

    def commit(self) -> Path:
        """Move the complete result into place (the old one kept until then)."""
        self._write_status("complete")
        if self.previous.exists():
            shutil.rmtree(self.previous)
        had_old = self.final.exists()
        if had_old:
            self.final.rename(self.previous)
        self.path.rename(self.final)
        if had_old:
            shutil.rmtree(self.previous)
        return self.final

    def __enter__(self) -> StagedDir:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc is None:
            self.commit()
            return False
        if isinstance(exc, Interrupted | KeyboardInterrupt):
            self._write_status("interrupted")
            raise Interrupted(
                f"interrupted after {self.finished_text()}; partial results in {self.path}"
            ) from None
        self._write_status("failed", f"{type(exc).__name__}: {exc}")
        return False
