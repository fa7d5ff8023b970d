"""A scripted, validated list of timed events that drives a simulated person.

An event is ``(t, name, params)``: at time ``t`` (s) the person does ``name`` with ``params``.
A :class:`Timeline` checks every event against a *spec* (the event names a person understands,
their parameters, defaults and allowed ranges), fills in defaults and sorts the events by time
(events at the same time keep their given order). Timelines load from plain dicts, as found in
config files::

    Timeline.from_dicts([
        {"t": 9.8, "event": "lean", "load": 35.0, "duration": 0.5},
        {"t": 20.0, "event": "stop"},
    ])

(the parameters may also be nested under ``"params"``). Errors are :class:`ConfigError` and
name the entry, e.g. ``timeline[1].params.load``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from ...core.errors import ConfigError, ParameterError
from ...core.validation import in_range, nonnegative, positive

REQUIRED = object()
"""Marker for a parameter without a default."""

Validator = Callable[[str, Any], Any]
EventSpec = Mapping[str, Mapping[str, tuple[Any, Validator]]]


def _bool(name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ParameterError(name, value, "true or false")
    return value


def _pace_factor(name: str, value: Any) -> float:
    return in_range(name, value, 0.0, 3.0, low_open=True)


WALKER_EVENTS: EventSpec = MappingProxyType(
    {
        # intended speed ramps to 0 (gait stops); "go" walks again
        "stop": {},
        "go": {},
        # scale the mean intended speed v_bar by factor (0, 3]
        "pace": {"factor": (REQUIRED, _pace_factor)},
        # the base vertical (leaning) load ramps linearly to `load` N over `duration` s
        "lean": {"load": (REQUIRED, nonnegative), "duration": (0.5, nonnegative)},
        # press down with `force` N for `duration` s (linear rise/fall of `rise` s);
        # `halt`: the body stops progressing while stumbling
        "stumble": {
            "force": (REQUIRED, nonnegative),
            "duration": (0.5, positive),
            "rise": (0.05, nonnegative),
            "halt": (True, _bool),
        },
        # let go of the handles (all forces 0) / take hold again
        "release": {},
        "grab": {},
        # the reset gesture of a latched stop (docs/safety.md): let go for `pause` s, take
        # hold again and keep still (not walking) until a later `go`
        "regrip": {"pause": (0.5, positive)},
    }
)
"""Events the :class:`~wmm_assist.sim.people.walker_user.WalkerUser` understands."""


@dataclass(frozen=True)
class Event:
    """One scripted event: at time ``t`` (s) do ``name`` with ``params``."""

    t: float
    name: str
    params: Mapping[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """Plain-dict form (``{"t", "event", "params"}``) for config files."""
        return {"t": self.t, "event": self.name, "params": dict(self.params)}


class Timeline:
    """Validated, time-sorted events for one person.

    Parameters
    ----------
    events : iterable
        Each an :class:`Event`, a tuple ``(t, name)`` / ``(t, name, params)``, or a dict with
        keys ``t``, ``event`` and either ``params`` (a dict) or the parameters themselves.
    spec : mapping
        Event name -> {parameter: (default or REQUIRED, validator)}. Default: walker events.
    """

    def __init__(self, events: Iterable[Any] = (), spec: EventSpec = WALKER_EVENTS):
        self.spec = spec
        checked = [self._check(i, raw) for i, raw in enumerate(events)]
        order = sorted(range(len(checked)), key=lambda i: checked[i].t)
        self.events: tuple[Event, ...] = tuple(checked[i] for i in order)

    @classmethod
    def from_dicts(cls, entries: Sequence[Mapping[str, Any]], spec: EventSpec = WALKER_EVENTS):
        """Build from a list of plain dicts (as loaded from a config file)."""
        if isinstance(entries, Mapping | str) or not isinstance(entries, Sequence):
            raise ConfigError("timeline", entries, "a list of event entries")
        return cls(entries, spec)

    def to_dicts(self) -> list[dict[str, Any]]:
        """The events as plain dicts; ``Timeline.from_dicts(tl.to_dicts())`` rebuilds ``tl``."""
        return [e.as_dict() for e in self.events]

    def due(self, index: int, t: float) -> tuple[list[Event], int]:
        """Events from position ``index`` with time ``<= t``; returns them and the next index."""
        out = []
        n = len(self.events)
        while index < n and self.events[index].t <= t + 1e-12:
            out.append(self.events[index])
            index += 1
        return out, index

    def __len__(self) -> int:
        return len(self.events)

    def __iter__(self):
        return iter(self.events)

    def __repr__(self) -> str:
        return f"Timeline({list(self.events)!r})"

    # --- validation -----------------------------------------------------------------------

    def _check(self, i: int, raw: Any) -> Event:
        where = f"timeline[{i}]"
        if isinstance(raw, Event):
            t, name, params = raw.t, raw.name, dict(raw.params)
        elif isinstance(raw, Mapping):
            if "t" not in raw or "event" not in raw:
                raise ConfigError(where, raw, "a dict with keys 't' and 'event'")
            t, name = raw["t"], raw["event"]
            if "params" in raw:
                extra = set(raw) - {"t", "event", "params"}
                if extra:
                    raise ConfigError(
                        f"{where}.{sorted(extra)[0]}", raw, "either 'params' or flat keys"
                    )
                params = raw["params"]
                if not isinstance(params, Mapping):
                    raise ConfigError(f"{where}.params", params, "a dict of event parameters")
                params = dict(params)
            else:
                params = {k: v for k, v in raw.items() if k not in ("t", "event")}
        elif isinstance(raw, tuple | list) and len(raw) in (2, 3):
            t, name = raw[0], raw[1]
            params = dict(raw[2]) if len(raw) == 3 else {}
        else:
            raise ConfigError(where, raw, "an Event, (t, name[, params]) or a dict")
        if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t) or t < 0:
            raise ConfigError(f"{where}.t", t, "a finite time >= 0 s")
        if not isinstance(name, str) or name not in self.spec:
            raise ConfigError(f"{where}.event", name, f"one of {sorted(self.spec)}")
        spec = self.spec[name]
        unknown = sorted(set(params) - set(spec))
        if unknown:
            allowed = sorted(spec) or "no parameters"
            raise ConfigError(f"{where}.params.{unknown[0]}", params[unknown[0]], f"{allowed}")
        clean: dict[str, Any] = {}
        for key, (default, check) in spec.items():
            pname = f"{where}.params.{key}"
            if key in params:
                try:
                    clean[key] = check(pname, params[key])
                except ParameterError as exc:
                    raise ConfigError(pname, params[key], exc.allowed) from exc
            elif default is REQUIRED:
                raise ConfigError(pname, None, f"a value (required by '{name}')")
            else:
                clean[key] = default
        return Event(float(t), name, MappingProxyType(clean))
