"""Timeline of scripted events: validation, defaults, ordering, dict round trip."""

import pytest

from wmm_assist.core.errors import ConfigError, ParameterError
from wmm_assist.sim.people.timeline import Event, Timeline


def test_from_dicts_sorts_and_fills_defaults():
    tl = Timeline.from_dicts(
        [
            {"t": 20.0, "event": "stop"},
            {"t": 9.8, "event": "lean", "load": 35.0},
            {"t": 8.0, "event": "stumble", "params": {"force": 52.0, "duration": 0.5}},
            {"t": 9.8, "event": "pace", "factor": 0.8},
        ]
    )
    assert [e.name for e in tl] == ["stumble", "lean", "pace", "stop"]
    lean = tl.events[1]
    assert lean.params["load"] == 35.0 and lean.params["duration"] == 0.5
    stumble = tl.events[0]
    assert stumble.params == {"force": 52.0, "duration": 0.5, "rise": 0.05, "halt": True}
    again = Timeline.from_dicts(tl.to_dicts())
    assert again.to_dicts() == tl.to_dicts()


def test_tuples_and_events_accepted():
    tl = Timeline([(1.0, "release"), Event(0.5, "pace", {"factor": 2.0}), (2.0, "grab", {})])
    assert [e.t for e in tl] == [0.5, 1.0, 2.0]
    assert len(tl) == 3


def test_due_returns_events_in_order_once():
    tl = Timeline([(1.0, "stop"), (2.0, "go"), (2.0, "release")])
    got, idx = tl.due(0, 0.5)
    assert got == [] and idx == 0
    got, idx = tl.due(idx, 2.0)
    assert [e.name for e in got] == ["stop", "go", "release"] and idx == 3
    got, idx = tl.due(idx, 100.0)
    assert got == [] and idx == 3


@pytest.mark.parametrize(
    ("entries", "name"),
    [
        ([{"t": 1.0, "event": "fly"}], "timeline[0].event"),
        ([{"t": -1.0, "event": "stop"}], "timeline[0].t"),
        ([{"t": float("nan"), "event": "stop"}], "timeline[0].t"),
        ([{"t": 1.0, "event": "stop"}, {"t": 2.0, "event": "pace"}], "timeline[1].params.factor"),
        ([{"t": 1.0, "event": "pace", "factor": 0.0}], "timeline[0].params.factor"),
        ([{"t": 1.0, "event": "lean", "load": 20.0, "speed": 1}], "timeline[0].params.speed"),
        ([{"t": 1.0, "event": "lean", "load": -2.0}], "timeline[0].params.load"),
        ([{"t": 1.0, "event": "stumble", "force": 50, "halt": 1}], "timeline[0].params.halt"),
        ([{"event": "stop"}], "timeline[0]"),
    ],
)
def test_bad_entries_name_the_key(entries, name):
    with pytest.raises(ConfigError) as info:
        Timeline.from_dicts(entries)
    assert info.value.name == name
    assert isinstance(info.value, ParameterError)


def test_unknown_event_lists_choices():
    with pytest.raises(ConfigError, match="stumble"):
        Timeline([(0.0, "jump")])


def test_from_dicts_needs_a_list():
    with pytest.raises(ConfigError, match="timeline"):
        Timeline.from_dicts({"t": 1.0, "event": "stop"})
