"""The project's exception hierarchy.

Every error a user can act on derives from :class:`WmmAssistError`; the command line prints its
message on one line and exits with :attr:`WmmAssistError.exit_code`.
"""

from __future__ import annotations

from typing import Any


class WmmAssistError(Exception):
    """Base class of the errors the project raises on purpose."""

    exit_code = 1


class ParameterError(WmmAssistError, ValueError):
    """A parameter or argument is out of its allowed range.

    The message names the parameter, the value given and what is allowed.
    """

    exit_code = 2

    def __init__(self, name: str, value: Any, allowed: str):
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"{name} = {_short(value)} is not allowed: expected {allowed}")


class ConfigError(ParameterError):
    """A configuration key has a bad value (name is the dotted key)."""


class ModelFileError(WmmAssistError, ValueError):
    """A learned-model file is missing, corrupt, of another kind or of an unknown version."""

    exit_code = 3


class RecordingError(WmmAssistError, ValueError):
    """A recording is missing, empty, or lacks a required column."""

    exit_code = 4


class LearningError(WmmAssistError, ValueError):
    """Learning cannot proceed from the data given (e.g. too few gaits, rank-deficient fit)."""

    exit_code = 5


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
