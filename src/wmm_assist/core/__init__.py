"""The ground floor: shared types (Robot protocol, RobotState, Command, WrenchSample,
Controller), the error hierarchy and parameter validation. Imports nothing else of the project."""

from .errors import (
    ConfigError,
    LearningError,
    ModelFileError,
    ParameterError,
    RecordingError,
    WmmAssistError,
)
from .types import Command, Controller, Robot, RobotState, WrenchSample

__all__ = [
    "Command",
    "ConfigError",
    "Controller",
    "LearningError",
    "ModelFileError",
    "ParameterError",
    "RecordingError",
    "Robot",
    "RobotState",
    "WmmAssistError",
    "WrenchSample",
]
