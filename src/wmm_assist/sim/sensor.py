"""The simulated Axia80 wrist F/T sensor: sampling rate, latency, noise, bias, range.

MuJoCo's force/torque sensors report the wrench the parent body exerts on the tool side. The
project's convention is the wrench the environment (a person, a payload) applies *to the robot*,
so the reading is negated. It stays in the sensor frame (site ``ft_sensor``), like the real
sensor's output; :mod:`wmm_assist.backends.sim.robot` rotates it and removes the tool's own weight.

Defaults: noise sigma 0.2 N / 0.05 Nm (the third-party Axia80 simulation model named in
``robot/spec.py``), rate 100 Hz (one sample per control tick), latency 2 ms (OURS, typical of Ethernet F/T sensors); ranges
+-500 N (x, y), +-900 N (z), +-20 Nm (ATI).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ..core.types import WrenchSample
from ..core.validation import finite_array, nonnegative, positive
from ..robot.spec import ForceTorqueSensor


@dataclass(frozen=True)
class SensorConfig:
    """Sampling and error model of the F/T sensor."""

    rate_hz: float = 100.0
    latency_s: float = 0.002
    force_noise_N: float = 0.2
    torque_noise_Nm: float = 0.05
    bias: tuple[float, float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def __post_init__(self):
        positive("sensor.rate_hz", self.rate_hz)
        nonnegative("sensor.latency_s", self.latency_s)
        nonnegative("sensor.force_noise_N", self.force_noise_N)
        nonnegative("sensor.torque_noise_Nm", self.torque_noise_Nm)
        finite_array("sensor.bias", self.bias, (6,))


@dataclass
class SimulatedFTSensor:
    """Samples true wrenches at ``rate_hz`` and delivers them ``latency_s`` later."""

    config: SensorConfig = field(default_factory=SensorConfig)
    hardware: ForceTorqueSensor = field(default_factory=ForceTorqueSensor)

    def __post_init__(self):
        self._range = np.array([*self.hardware.force_range, *self.hardware.torque_range])
        self._sigma = np.array([self.config.force_noise_N] * 3 + [self.config.torque_noise_Nm] * 3)
        self._bias = np.asarray(self.config.bias, dtype=float)
        self._range_list = self._range.tolist()
        self._period = 1.0 / self.config.rate_hz
        self.reset(0)

    def reset(self, seed: int | None = 0) -> None:
        self._rng = np.random.default_rng(seed)
        self._noise = np.empty((0, 6))  # noise drawn in blocks: same stream, fewer calls
        self._noise_i = 0
        self._queue: deque[WrenchSample] = deque()
        self._next_sample = 0.0
        self._latest: WrenchSample | None = None

    def wants_sample(self, t: float) -> bool:
        return t + 1e-12 >= self._next_sample

    def sample(self, t: float, true_wrench: np.ndarray) -> None:
        """Record the true wrench (6,) at time t (applied-to-robot convention, sensor frame)."""
        if self._noise_i >= len(self._noise):
            self._noise = self._sigma * self._rng.standard_normal((512, 6))
            self._noise_i = 0
        w = true_wrench + self._bias
        w += self._noise[self._noise_i]  # in place on the new array: the same sum, one less
        self._noise_i += 1
        w0, w1, w2, w3, w4, w5 = w.tolist()
        r0, r1, r2, r3, r4, r5 = self._range_list
        oor = (
            abs(w0) > r0
            or abs(w1) > r1
            or abs(w2) > r2
            or abs(w3) > r3
            or abs(w4) > r4
            or abs(w5) > r5
        )
        if oor:
            w = np.clip(w, -self._range, self._range)
        self._queue.append(WrenchSample(t, w, oor))
        self._next_sample += self._period
        if self._next_sample < t:
            self._next_sample = t + self._period

    def read(self, t: float) -> WrenchSample | None:
        """The newest sample delivered by time t (None before the first)."""
        lat = self.config.latency_s
        while self._queue and self._queue[0].stamp + lat <= t + 1e-12:
            self._latest = self._queue.popleft()
        return self._latest
