"""Sensor fault models for the simulator, between :class:`SimulatedFTSensor` and the robot.

:class:`FaultySensor` wraps a :class:`~wmm_assist.sim.sensor.SimulatedFTSensor` (same
``reset``, ``wants_sample``, ``sample``, ``read``) and changes the samples it delivers while a
:class:`SensorFaultSpec` is active (``start <= stamp < end``, s). Kinds (sensor frame, the
wrench applied to the robot; ``axis`` 0-5 is ``f_x, f_y, f_z, tau_x, tau_y, tau_z``):

- ``nan_burst``: each new sample starts a burst of ``length`` NaN samples with probability
  ``rate`` (seeded by ``seed``);
- ``dropout``: no new sample is delivered (the last one before ``start`` is returned, its stamp
  ages);
- ``freeze``: the wrench stays at its value at ``start`` while the stamps stay fresh;
- ``saturate``: ``axis`` reads ``magnitude`` clipped to the sensor range, flag set when clipped;
- ``bias_drift``: ``axis`` gets a bias rising linearly from 0 at ``start`` to ``magnitude`` at
  ``end`` (``end`` finite), held at ``magnitude`` after ``end``;
- ``sign_flip``: ``axis`` negated (a miswired or remounted sensor);
- ``step``: ``axis`` offset by ``magnitude`` (e.g. 200 N);
- ``bag``: a bag of ``magnitude`` kg hung on the handle: its weight ``(0, 0, -9.81 m)`` in the
  world, rotated into the sensor frame with ``rotation()`` (the sensor's world rotation; the
  identity if none is given); its small moment about the sensor is ignored.

Configs give a list of plain dicts (``faults_from_dicts``), e.g.
``[{"kind": "freeze", "start": 8.0, "end": 20.0}]``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields

import numpy as np

from ..core.constants import GRAVITY
from ..core.errors import ConfigError, ParameterError
from ..core.types import WrenchSample
from ..core.validation import nonnegative, positive_int
from .sensor import SimulatedFTSensor

KINDS = ("nan_burst", "dropout", "freeze", "saturate", "bias_drift", "sign_flip", "step", "bag")


@dataclass(frozen=True)
class SensorFaultSpec:
    """One fault (module docstring). ``end`` may be ``inf`` except for ``bias_drift``."""

    kind: str
    start: float = 0.0
    end: float = math.inf
    axis: int = 0
    magnitude: float = 0.0
    rate: float = 0.05
    length: int = 1
    seed: int = 0

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ParameterError("kind", self.kind, f"one of {list(KINDS)}")
        nonnegative("start", self.start)
        if not (isinstance(self.end, int | float) and self.end > self.start):
            raise ParameterError("end", self.end, f"a time > start = {self.start} s (or inf)")
        if self.kind == "bias_drift" and not math.isfinite(self.end):
            raise ParameterError("end", self.end, "a finite time (the drift's end) for bias_drift")
        if isinstance(self.axis, bool) or not isinstance(self.axis, int) or not 0 <= self.axis < 6:
            raise ParameterError("axis", self.axis, "an integer in [0, 5]")
        if not math.isfinite(float(self.magnitude)):
            raise ParameterError("magnitude", self.magnitude, "a finite number")
        if self.kind == "bag":
            nonnegative("magnitude", self.magnitude)
        if not 0.0 <= float(self.rate) <= 1.0:
            raise ParameterError("rate", self.rate, "a probability in [0, 1]")
        positive_int("length", self.length)
        positive_int("seed", self.seed, minimum=0)

    def active(self, stamp: float) -> bool:
        return self.start <= stamp < self.end


def faults_from_dicts(entries: Sequence[Mapping]) -> tuple[SensorFaultSpec, ...]:
    """Faults from a config list of dicts; errors name the entry (``sensor_faults[i].key``)."""
    if isinstance(entries, Mapping | str) or not isinstance(entries, Sequence):
        raise ConfigError("sensor_faults", entries, "a list of fault entries")
    names = {f.name for f in fields(SensorFaultSpec)}
    out = []
    for i, e in enumerate(entries):
        if not isinstance(e, Mapping):
            raise ConfigError(f"sensor_faults[{i}]", e, "a dict with a 'kind'")
        extra = sorted(set(e) - names)
        if extra:
            raise ConfigError(
                f"sensor_faults[{i}].{extra[0]}", e[extra[0]], f"one of {sorted(names)}"
            )
        try:
            out.append(SensorFaultSpec(**dict(e)))
        except ParameterError as exc:
            raise ConfigError(f"sensor_faults[{i}].{exc.name}", exc.value, exc.allowed) from exc
        except TypeError as exc:
            raise ConfigError(f"sensor_faults[{i}]", e, "a dict with a 'kind'") from exc
    return tuple(out)


class FaultySensor:
    """A :class:`SimulatedFTSensor` with fault models applied to what it delivers."""

    def __init__(
        self,
        sensor: SimulatedFTSensor,
        faults: Sequence[SensorFaultSpec] = (),
        rotation: Callable[[], np.ndarray] | None = None,
    ):
        if not isinstance(sensor, SimulatedFTSensor):
            raise ParameterError("sensor", sensor, "a SimulatedFTSensor")
        self.inner = sensor
        self.faults = tuple(faults)
        for f in self.faults:
            if not isinstance(f, SensorFaultSpec):
                raise ParameterError("faults", f, "SensorFaultSpec entries")
        self.rotation = rotation
        self.config = sensor.config
        self.hardware = sensor.hardware
        self._range = np.array([*sensor.hardware.force_range, *sensor.hardware.torque_range])
        self.reset(0)

    def reset(self, seed: int | None = 0) -> None:
        self.inner.reset(seed)
        self._rngs = [np.random.default_rng(f.seed) for f in self.faults]
        self._burst = [0] * len(self.faults)
        self._frozen: list[np.ndarray | None] = [None] * len(self.faults)
        self._held: WrenchSample | None = None  # the last sample before a dropout
        self._last_in: WrenchSample | None = None
        self._out: WrenchSample | None = None

    def wants_sample(self, t: float) -> bool:
        return self.inner.wants_sample(t)

    def sample(self, t: float, true_wrench: np.ndarray) -> None:
        self.inner.sample(t, true_wrench)

    def read(self, t: float) -> WrenchSample | None:
        s = self.inner.read(t)
        if s is None:
            return None
        if s is self._last_in:
            return self._out
        self._last_in = s
        w = np.array(s.wrench, dtype=float)
        oor = bool(s.out_of_range)
        for i, f in enumerate(self.faults):
            if not f.active(s.stamp):
                if f.kind == "bias_drift" and s.stamp >= f.end:
                    w[f.axis] += f.magnitude
                if f.kind == "freeze":
                    self._frozen[i] = None
                continue
            k = f.kind
            if k == "dropout":
                self._out = self._held
                return self._out
            if k == "nan_burst":
                if self._burst[i] == 0 and self._rngs[i].random() < f.rate:
                    self._burst[i] = f.length
                if self._burst[i] > 0:
                    self._burst[i] -= 1
                    w[:] = math.nan
            elif k == "freeze":
                if self._frozen[i] is None:
                    self._frozen[i] = w.copy()
                w = self._frozen[i].copy()
            elif k == "saturate":
                r = self._range[f.axis]
                w[f.axis] = min(max(f.magnitude, -r), r)
                oor = oor or abs(f.magnitude) >= r
            elif k == "bias_drift":
                w[f.axis] += f.magnitude * (s.stamp - f.start) / (f.end - f.start)
            elif k == "sign_flip":
                w[f.axis] = -w[f.axis]
            elif k == "step":
                w[f.axis] += f.magnitude
            elif k == "bag":
                R = np.eye(3) if self.rotation is None else np.asarray(self.rotation(), float)
                w[:3] += R.T @ np.array([0.0, 0.0, -GRAVITY * f.magnitude])
        self._out = WrenchSample(s.stamp, w, oor)
        self._held = self._out
        return self._out
