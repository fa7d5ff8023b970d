"""Set-up of the Fig 6 comparison (Sec. 7.2): proposed against conventional VAC."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ...control.walker_vac import WalkerVacParams
from ...core.errors import ParameterError
from ...core.validation import positive
from ...sim.people.walker_user import WalkerUserParams


@dataclass(frozen=True)
class CouplingConfig:
    """Set-up of the Fig 6 comparison (defaults: Sec. 7.2).

    Parameters
    ----------
    user : WalkerUserParams
        The simulated user (fixed defaults).
    proposed, conventional : WalkerVacParams
        The two controllers (paper parameters; the conventional one without G_xz, G_yz).
    lean_time : float
        When the user starts leaning harder, s.
    lean_load : float
        Vertical load they lean with afterwards, N.
    lean_ramp : float
        Duration of the load ramp, s.
    duration : float
        Length of each run, s.
    speed_from : float
        Start of the "before" window (skips the start-up), s.
    settle : float
        Time after ``lean_time`` before the "after" window starts, s.
    seed : int
    """

    user: WalkerUserParams = field(default_factory=WalkerUserParams)
    proposed: WalkerVacParams = field(default_factory=WalkerVacParams.paper)
    conventional: WalkerVacParams = field(default_factory=WalkerVacParams.conventional)
    lean_time: float = 9.8
    lean_load: float = 35.0
    lean_ramp: float = 0.5
    duration: float = 20.0
    speed_from: float = 3.0
    settle: float = 2.5
    seed: int = 0

    def __post_init__(self):
        for name in ("lean_time", "lean_load", "duration", "speed_from", "settle"):
            positive(name, getattr(self, name))
        if not 0.0 <= self.lean_ramp <= self.settle:
            raise ParameterError("lean_ramp", self.lean_ramp, f"in [0, settle={self.settle}] s")
        if not self.speed_from < self.lean_time:
            raise ParameterError("speed_from", self.speed_from, f"< lean_time={self.lean_time}")
        if not self.lean_time + self.settle + 1.0 <= self.duration:
            raise ParameterError(
                "duration",
                self.duration,
                f">= lean_time + settle + 1 = {self.lean_time + self.settle + 1.0} s",
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", self.seed, "an integer >= 0")

    def windows(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The "before" and "after" speed windows (s)."""
        return (self.speed_from, self.lean_time), (self.lean_time + self.settle, self.duration)

    def quick(self) -> CouplingConfig:
        """Short horizons for tests (same physics)."""
        return replace(self, lean_time=4.5, duration=9.0, speed_from=2.0, settle=2.0)


CONFIG_CLASS = CouplingConfig
