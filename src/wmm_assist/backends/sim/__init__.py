"""The simulated WMM as a :class:`wmm_assist.core.types.Robot` (:mod:`.robot`) and the
simulation that runs a controller against it with the simulated people (:mod:`.runner`)."""

from .robot import ServoConfig, SimRobot
from .runner import Contact, Rates, Simulation

__all__ = ["Contact", "Rates", "ServoConfig", "SimRobot", "Simulation"]
