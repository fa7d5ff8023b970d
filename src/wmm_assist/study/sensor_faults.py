"""Sensor fault models in the population studies (docs/study.md, docs/safety.md).

Config keys of ``wmm-assist study walker`` and ``study comanip``:

- ``sensor_faults``: a list of fault entries, the schema of the walker-emergency experiment
  (:func:`~wmm_assist.sim.faults.faults_from_dicts`; e.g. ``[{kind = "freeze", start = 8.0}]``,
  times in s from the start of each run); default ``[]``: no faults, the results unchanged;
- ``sensor_fault_scenarios``: the scenarios whose runs get the faults; default: every scenario
  that runs an assistance controller (not the learning walks or demonstrations, which, as in
  the walker-emergency experiment, are made with a healthy sensor; name ``learn`` or
  ``demonstrations`` to fault them too).

The rows of a faulted run get (results are numbers) ``sensor_faults_configured`` (how many
fault entries), ``faults_raised`` (how many distinct fault codes the run raised),
``first_fault_code`` (its number in :data:`~wmm_assist.safety.supervisor.FAULT_CODES`, the
log's ``safety_fault``; ``len(FAULT_CODES)`` for a co-manipulation input stop outside it, NaN
if none), ``first_fault_time_s`` (s from the run's start, NaN if none) and ``fault_<code>`` =
1 for every code raised (e.g. ``fault_frozen``, ``fault_stale``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from contextlib import contextmanager

from ..core.errors import ConfigError

KEYS = ("sensor_faults", "sensor_fault_scenarios")
_NOT_FAULTS = ("safety:reset", "safety:resumed", "safety:torque_range")


class FaultPlan:
    """Which runs of a study get which sensor faults (module docstring)."""

    def __init__(self, faults=(), scenarios: Sequence[str] = ()):
        self.faults = tuple(faults)
        self.scenarios = frozenset(scenarios) if self.faults else frozenset()

    @classmethod
    def from_config(cls, cfg: dict, all_scenarios: Sequence[str], learning: Sequence[str]):
        """From the study config; ``learning``: the scenarios left out by default."""
        from ..sim.faults import faults_from_dicts

        faults = faults_from_dicts(cfg.get("sensor_faults") or [])
        names = cfg.get("sensor_fault_scenarios")
        if names is None:
            names = [s for s in all_scenarios if s not in learning]
        if isinstance(names, str) or not isinstance(names, Sequence):
            raise ConfigError("sensor_fault_scenarios", names, f"a list among {all_scenarios}")
        bad = [s for s in names if s not in all_scenarios]
        if bad:
            raise ConfigError("sensor_fault_scenarios", bad, f"names among {list(all_scenarios)}")
        return cls(faults, names)

    def applies(self, *scenarios: str) -> bool:
        return any(s in self.scenarios for s in scenarios)

    @contextmanager
    def on(self, robot, scene, *scenarios: str):
        """The robot's F/T sensor with the faults while the block runs (restored after), if
        any of ``scenarios`` is faulted; else unchanged."""
        if not self.applies(*scenarios):
            yield
            return
        from ..sim.faults import FaultySensor

        healthy = robot.sensor
        site = scene.site["ft_sensor"]
        data = robot.data
        robot.sensor = FaultySensor(
            healthy, self.faults, rotation=lambda: data.site_xmat[site].reshape(3, 3)
        )
        try:
            yield
        finally:
            robot.sensor = healthy

    def columns(self, rec, *scenarios: str) -> dict:
        """The fault columns of a row from the run ``rec`` ({} if the run was not faulted)."""
        if not self.applies(*scenarios):
            return {}
        from ..safety.supervisor import FAULT_CODES

        codes, first_t = raised(rec.events)
        out = {
            "sensor_faults_configured": float(len(self.faults)),
            "faults_raised": float(len(codes)),
            "first_fault_code": float(FAULT_CODES.get(codes[0], len(FAULT_CODES)))
            if codes
            else math.nan,
            "first_fault_time_s": first_t,
        }
        out.update({f"fault_{c}": 1.0 for c in codes})
        return out


def raised(events) -> tuple[list[str], float]:
    """The fault codes of a recording's events in order (each once) and the first one's time
    (s, NaN if none): the safety monitors' ``safety:<code>`` events and the co-manipulation
    controller's stops on unusable input (``comanip:stop``)."""
    codes: list[str] = []
    first = math.nan
    for t, name, detail in sorted(events, key=lambda e: e[0]):
        if name.startswith("safety:") and name not in _NOT_FAULTS:
            code = name.split(":", 1)[1]
        elif name == "comanip:stop" and detail:
            code = detail
        else:
            continue
        if math.isnan(first):
            first = float(t)
        if code not in codes:
            codes.append(code)
    return codes, first
