"""Safety: the input guard around every admittance controller (bad wrench -> controlled stop,
rate and speed limits, resume rules) and the safety constants the skills and backends share."""

from .guard import (
    AXIA80_RANGE,
    AXIA80_WALKER_RANGE,
    Fault,
    GuardedCommand,
    Mode,
    SafetyGuard,
    SafetyLimits,
)
from .limits import EMERGENCY_DECEL

__all__ = [
    "AXIA80_RANGE",
    "AXIA80_WALKER_RANGE",
    "EMERGENCY_DECEL",
    "Fault",
    "GuardedCommand",
    "Mode",
    "SafetyGuard",
    "SafetyLimits",
]
