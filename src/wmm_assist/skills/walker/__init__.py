"""The smart walker: VAC modes (eqs 4-5) and the cooperative-DMP walker (Algorithms 1, 2)."""

from .controller import (
    MODES,
    WalkerController,
    WalkerDmpOptions,
    default_vac_params,
    learn_from_recordings,
    learn_user_profile,
    load_model,
)

__all__ = [
    "MODES",
    "WalkerController",
    "WalkerDmpOptions",
    "default_vac_params",
    "learn_from_recordings",
    "learn_user_profile",
    "load_model",
]
