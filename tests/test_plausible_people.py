"""Plausibility ranges of the simulated people and tasks: implausible values are refused naming
the parameter, the value and the range; every experiment's own set-up stays valid."""

import dataclasses

import pytest

from wmm_assist.core.errors import ConfigError, ParameterError
from wmm_assist.experiments import registry
from wmm_assist.io.config import from_mapping
from wmm_assist.sim.people.cocarrier import CoCarrierParams
from wmm_assist.sim.people.comanip_plan import ComanipTaskParams
from wmm_assist.sim.people.demonstrator import DemonstratorParams
from wmm_assist.sim.people.plausible import RANGES
from wmm_assist.sim.people.walker_user import WalkerUserParams

# (class, field, a value just inside the range, a value outside it, the range's unit)
CASES = [
    (WalkerUserParams, "mean_speed", 1.9, 1e9, "m/s"),
    (WalkerUserParams, "gait_period", 3.9, 40.0, "s"),
    (WalkerUserParams, "arm_stiffness", 4000.0, 1e6, "N/m"),
    (WalkerUserParams, "arm_damping", 400.0, 1e4, "N s/m"),
    (WalkerUserParams, "rest_reach", 0.9, 3.0, "m"),
    (WalkerUserParams, "lean_load", 300.0, 420.0, "N"),
    (WalkerUserParams, "yaw_torque", -90.0, 800.0, "N m"),
    (WalkerUserParams, "approach_speed", 1.5, 30.0, "m/s"),
    (WalkerUserParams, "speed_time_constant", 4.0, 60.0, "s"),
    (DemonstratorParams, "object_mass", 19.0, 500.0, "kg"),
    (DemonstratorParams, "stiffness", 4000.0, 1e7, "N/m"),
    (DemonstratorParams, "force_max", 450.0, 1e5, "N"),
    (CoCarrierParams, "object_mass", 19.0, 80.0, "kg"),
    (CoCarrierParams, "delay", 1.5, 30.0, "s"),
    (CoCarrierParams, "follow_stiffness", 0.0, 1e6, "N/m"),
    (ComanipTaskParams, "lift_height", 1.2, 10.0, "m"),
    (ComanipTaskParams, "lower_height", 1.2, 10.0, "m"),
    (ComanipTaskParams, "carry_xy", (10.0, -10.0), (100.0, 0.0), "m"),
    (ComanipTaskParams, "lift_duration", 0.3, 0.01, "s"),
    (ComanipTaskParams, "carry_duration", 50.0, 3600.0, "s"),
]


def _build(cls, name, value):
    kw = {name: value}
    if cls is WalkerUserParams and name == "rest_reach":
        kw["max_reach"] = max(0.95, value + 0.1)
    if cls is WalkerUserParams and name == "lean_load":
        kw["vertical_max"] = 450.0
    return cls(**kw)


@pytest.mark.parametrize(("cls", "name", "inside", "outside", "unit"), CASES)
def test_implausible_values_are_refused_with_name_value_and_range(cls, name, inside, outside, unit):
    _build(cls, name, inside)  # the edge of what a person can do is allowed
    with pytest.raises(ParameterError) as err:
        _build(cls, name, outside)
    e = err.value
    assert e.name == name and unit in e.allowed and "plausible" in e.allowed
    assert str(e).startswith(f"{name} = ") and ("[" in e.allowed or "(" in e.allowed)


def test_defaults_are_plausible():
    for cls in (WalkerUserParams, DemonstratorParams, CoCarrierParams, ComanipTaskParams):
        cls()


def test_every_experiment_default_config_is_valid():
    """The reproduction's own settings lie inside the ranges (they would raise otherwise)."""
    for name in registry.names():
        exp = registry.get(name)
        cfg = exp.config_class()
        quick = getattr(cfg, "quick", None)
        if callable(quick):
            quick()
        assert dataclasses.is_dataclass(cfg)


def test_config_file_value_is_refused_with_its_dotted_key():
    cls = registry.get("walker-coupling").config_class
    with pytest.raises(ConfigError) as err:
        from_mapping(cls, {"user": {"mean_speed": 1e9}})
    msg = str(err.value)
    assert msg.startswith("user.mean_speed = 1000000000.0 is not allowed")
    assert "(0, 2] m/s" in msg


def test_comanip_people_come_from_the_config_and_are_checked():
    """The co-manipulation config's cocarrier_delay reaches CoCarrierParams' range."""
    from wmm_assist.experiments.comanip.config import ComanipConfig
    from wmm_assist.experiments.comanip.scenario import _people

    cfg = ComanipConfig(cocarrier_delay=30.0)  # the config's own range is wide
    with pytest.raises(ParameterError, match=r"delay = 30.0 .*\[0, 2\] s"):
        _people(cfg, 1.0, 0.5, cfg.task(), follow=False)


def test_ranges_are_ordered():
    for key, (low, high, unit, _) in RANGES.items():
        assert low < high and unit, key
