"""Set-up of the Fig 11 experiment: a stumble, a recovery and a release (Sec. 7.2)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ...core.errors import ParameterError
from ...core.validation import positive
from ...sim.faults import SensorFaultSpec
from ..walker_dmp.config import DmpConfig


@dataclass(frozen=True)
class EmergencyConfig:
    """Set-up of the Fig 11 experiment.

    Parameters
    ----------
    setup : DmpConfig
        User, controllers and the learning phase (the gait is learned first).
    stumble_time, stumble_force, stumble_duration : float
        The stumble: at 8 s, 52 N, held 0.5 s (s, N, s); the user stops walking with it.
    regrip_time, regrip_pause : float
        The reset gesture of the latched stop (docs/safety.md): at ``regrip_time`` the user lets
        go for ``regrip_pause`` s, takes hold again and stands still (s).
    go_time, release_time, duration : float
        The user walks on at ``go_time`` (after the reset), lets go at ``release_time``; run
        length (s).
    seed : int
    compare_variants : bool
        Also run the barrier-only and literal-release variants (informational metrics).
    release_sweep : tuple of float
        Extra release times (s, each after ``go_time``): the scenario is rerun letting go at
        each, with the default re-anchoring and the paper's literal release, for the spread of the drift
        (``drift_sweep_*`` metrics, informational); ``()`` skips it.
    sensor_faults : tuple of SensorFaultSpec
        Fault models of the simulated F/T sensor (:mod:`wmm_assist.sim.faults`) for every run
        of the experiment; default none.
    """

    setup: DmpConfig = field(default_factory=DmpConfig)
    stumble_time: float = 8.0
    stumble_force: float = 52.0
    stumble_duration: float = 0.5
    regrip_time: float = 9.0
    regrip_pause: float = 0.5
    go_time: float = 11.0
    release_time: float = 18.0
    duration: float = 24.0
    seed: int = 5
    compare_variants: bool = True
    release_sweep: tuple[float, ...] = (16.0, 17.0, 18.0, 19.0, 20.0)
    sensor_faults: tuple[SensorFaultSpec, ...] = ()

    def __post_init__(self):
        for name in ("stumble_time", "stumble_force", "stumble_duration", "regrip_time",
                     "regrip_pause", "go_time", "release_time", "duration"):  # fmt: skip
            positive(name, getattr(self, name))
        if not self.stumble_time + self.stumble_duration < self.regrip_time:
            raise ParameterError("regrip_time", self.regrip_time, "after the stumble ends")
        # the gesture: the pause, 0.3 s let go counted inside it, then 1 s held still
        if not self.regrip_time + self.regrip_pause + 1.0 < self.go_time < self.release_time:
            raise ParameterError(
                "go_time",
                self.go_time,
                f"after the re-grip is held ({self.regrip_time + self.regrip_pause + 1.0} s) "
                "and before release_time",
            )
        if not self.release_time + 2.0 <= self.duration:
            raise ParameterError("duration", self.duration, ">= release_time + 2 s")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", self.seed, "an integer >= 0")
        sweep = tuple(float(r) for r in self.release_sweep)
        if any(not (r > self.go_time and r < 1e4) for r in sweep):
            raise ParameterError(
                "release_sweep", self.release_sweep, f"times > go_time={self.go_time} s"
            )
        object.__setattr__(self, "release_sweep", sweep)
        faults = tuple(self.sensor_faults)
        for f in faults:
            if not isinstance(f, SensorFaultSpec):
                raise ParameterError("sensor_faults", self.sensor_faults, "SensorFaultSpec entries")
        object.__setattr__(self, "sensor_faults", faults)

    def timeline(self) -> list:
        """The user's events: stumble (and stop walking), the re-grip that resets the latched
        stop, walk on (``go``), let go (``release``)."""
        return [
            (self.stumble_time, "stumble",
             {"force": self.stumble_force, "duration": self.stumble_duration}),
            (self.stumble_time, "stop"),
            (self.regrip_time, "regrip", {"pause": self.regrip_pause}),
            (self.go_time, "go"),
            (self.release_time, "release"),
        ]  # fmt: skip

    def quick(self) -> EmergencyConfig:
        """Short horizons for tests."""
        return replace(
            self, setup=self.setup.quick(), stumble_time=4.0, regrip_time=4.8, go_time=6.5,
            release_time=10.0, duration=13.0, release_sweep=(9.0,),
        )  # fmt: skip


CONFIG_CLASS = EmergencyConfig
