"""tasks: controllers that compose the control, learning and robot layers."""

from .walker import MODES as WALKER_MODES
from .walker import WalkerController, learn_from_recordings

__all__ = ["WALKER_MODES", "WalkerController", "learn_from_recordings"]
