"""Safety: the input guard, composable monitors (one hazard each), the latched stop with its
brake profile and soft start, the walking-assistance motion limits, and the supervisor that
composes them (docs/safety.md)."""

from .base import Action, Monitor, MonitorFault, Observation, parse_vector
from .comanip import (
    GripLoss,
    GripLossParams,
    RateLimiter,
    ToolForceLimit,
    ToolForceParams,
    TorqueSaturation,
    TorqueSaturationParams,
)
from .falls import (
    FallParams,
    FallPatterns,
    MeasuredMotion,
    MeasuredMotionParams,
    UserProfile,
)
from .guard import (
    AXIA80_RANGE,
    AXIA80_WALKER_RANGE,
    Fault,
    GuardedCommand,
    Mode,
    SafetyGuard,
    SafetyLimits,
)
from .input import (
    BiasDrift,
    BiasDriftParams,
    FrozenSignal,
    FrozenSignalParams,
    SampleValidity,
    SensorRange,
    SensorRangeParams,
    Staleness,
    StalenessParams,
)
from .limits import EMERGENCY_DECEL
from .motion import MotionLimiter, PullGovernorParams, WalkerMotionLimits, wheel_limit_scale
from .presence import HandsOffTimeout, HandsOffTimeoutParams, HandsOnDetector, HandsOnParams
from .stop import BrakeParams, LatchedStop, RegripParams, RegripReset, StopState
from .supervisor import FAULT_CODES, SafeCommand, Supervisor, first_fault_time
from .walker import WALKER_SENSOR_RANGE, WalkerSafety, WalkerSafetyParams, walker_monitors

__all__ = [
    "AXIA80_RANGE",
    "AXIA80_WALKER_RANGE",
    "Action",
    "BiasDrift",
    "BiasDriftParams",
    "BrakeParams",
    "EMERGENCY_DECEL",
    "FAULT_CODES",
    "FallParams",
    "FallPatterns",
    "Fault",
    "FrozenSignal",
    "FrozenSignalParams",
    "GripLoss",
    "GripLossParams",
    "GuardedCommand",
    "HandsOffTimeout",
    "HandsOffTimeoutParams",
    "HandsOnDetector",
    "HandsOnParams",
    "LatchedStop",
    "MeasuredMotion",
    "MeasuredMotionParams",
    "Mode",
    "Monitor",
    "MonitorFault",
    "MotionLimiter",
    "Observation",
    "PullGovernorParams",
    "RateLimiter",
    "RegripParams",
    "RegripReset",
    "SafeCommand",
    "SafetyGuard",
    "SafetyLimits",
    "SampleValidity",
    "SensorRange",
    "SensorRangeParams",
    "Staleness",
    "StalenessParams",
    "StopState",
    "Supervisor",
    "ToolForceLimit",
    "ToolForceParams",
    "TorqueSaturation",
    "TorqueSaturationParams",
    "UserProfile",
    "WALKER_SENSOR_RANGE",
    "WalkerMotionLimits",
    "WalkerSafety",
    "WalkerSafetyParams",
    "first_fault_time",
    "parse_vector",
    "walker_monitors",
    "wheel_limit_scale",
]
