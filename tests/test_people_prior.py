"""The population prior (sim/people/prior.py, data/people_prior.toml): sampling and validation."""

import tomllib
from dataclasses import replace
from importlib import resources

import numpy as np
import pytest

from wmm_assist.core.errors import ConfigError, ParameterError
from wmm_assist.sim.people.prior import load_prior, prior_from_dict, robot_weight_share

PRIOR_TEXT = resources.files("wmm_assist").joinpath("data/people_prior.toml").read_text()


def raw():
    return tomllib.loads(PRIOR_TEXT)


def test_packaged_prior_loads():
    prior = load_prior()
    assert prior.source.endswith("people_prior.toml")


def test_sampling_reproducible_and_independent_of_n():
    prior = load_prior()
    a = prior.walker.sample(10, 42)
    b = prior.walker.sample(10, 42)
    c = prior.walker.sample(4, 42)
    d = prior.walker.sample(3, 42, start=7)
    assert a == b
    assert a[:4] == c
    assert a[7:] == d
    assert prior.walker.sample(4, 43) != c
    ca, cb = prior.comanip.sample(6, 5), prior.comanip.sample(2, 5, start=4)
    assert ca[4:] == cb


def test_walker_ranges_of_the_issue():
    people = load_prior().walker.sample(3000, 1)
    arr = {k: np.array([getattr(p, k) for p in people]) for k in (
        "mean_speed", "arm_stiffness", "arm_damping", "support_load", "gait_period",
        "stride_period_cv", "body_mass", "support_swing")}  # fmt: skip
    # frail users to the walker's forward speed limit (issue 15: speeds 0.1 to 0.6 m/s)
    assert arr["mean_speed"].min() >= 0.1 and arr["mean_speed"].max() <= 0.6
    assert arr["mean_speed"].min() < 0.12 and arr["mean_speed"].max() > 0.58
    assert arr["arm_stiffness"].min() >= 150 and arr["arm_stiffness"].max() <= 800
    assert arr["arm_stiffness"].min() < 160 and arr["arm_stiffness"].max() > 780
    assert arr["arm_damping"].min() >= 15 and arr["arm_damping"].max() <= 60
    assert arr["support_load"].min() >= 5 and arr["support_load"].max() <= 40
    assert np.all(arr["support_swing"] <= 0.4 * arr["support_load"] + 1e-12)
    assert np.all((arr["gait_period"] >= 0.9) & (arr["gait_period"] <= 3.2))
    # slower people take longer strides in time (speed-cadence law)
    slow, fast = arr["mean_speed"] < 0.2, arr["mean_speed"] > 0.45
    assert arr["gait_period"][slow].mean() > arr["gait_period"][fast].mean() + 0.4
    assert np.all((arr["stride_period_cv"] >= 0.015) & (arr["stride_period_cv"] <= 0.05))
    assert 65 < arr["body_mass"].mean() < 79


def test_weight_share_function_passes_the_papers_points():
    for m, s in ((1.0, 0.50), (3.0, 0.42), (5.0, 0.37)):
        assert robot_weight_share(m) == pytest.approx(s, abs=2e-4)
    ms = np.linspace(0.5, 10, 50)
    shares = [robot_weight_share(m) for m in ms]
    assert np.all(np.diff(shares) < 0)
    with pytest.raises(ParameterError):
        robot_weight_share(1e9)


def test_comanip_people_consistent():
    for pair in load_prior().comanip.sample(200, 3):
        d, c = pair.demonstrator, pair.cocarrier
        assert 1.0 <= pair.object_mass <= 5.0
        assert d.object_mass == c.object_mass == pair.object_mass
        assert d.weight_share + c.weight_share == pytest.approx(1.0)
        assert d.weight_share == pytest.approx(robot_weight_share(pair.object_mass,
                                                                  *pair.share_params))  # fmt: skip
        lo, hi = d.task.pause_range
        assert 0.0 <= lo <= hi <= 1.0
        assert 0.05 <= c.delay <= 0.30
        row = pair.as_row()
        assert all(isinstance(v, float) for v in row.values())


def test_rows_are_flat_numbers():
    row = load_prior().walker.sample(1, 0)[0].as_row()
    assert all(isinstance(v, int | float | bool) for v in row.values())
    assert "heading_x" in row and "heading" not in row


@pytest.mark.parametrize(
    "edit,where",
    [
        (lambda d: d["walker"]["mean_speed"].update(high=1e9), "walker.mean_speed"),
        (lambda d: d["walker"]["arm_stiffness"].update(dist="cauchy"), "walker.arm_stiffness.dist"),
        (lambda d: d["walker"].pop("body_mass"), "walker.body_mass"),
        (lambda d: d["walker"].update(height={"dist": "fixed", "value": 1.7}), "walker.height"),
        (lambda d: d["comanip"]["object_mass"].update(low=-1.0), "comanip.object_mass"),
        (lambda d: d["walker"]["arm_damping"].update(low=80.0), "walker.arm_damping.high"),
        (lambda d: d["walker"]["mean_speed"].pop("sigma"), "walker.mean_speed.sigma"),
        (lambda d: d.pop("comanip"), "comanip"),
    ],
)
def test_bad_priors_refused_with_the_key(edit, where):
    data = raw()
    edit(data)
    with pytest.raises(ConfigError) as err:
        prior_from_dict(data)
    assert err.value.name == where


def test_load_from_a_file(tmp_path):
    path = tmp_path / "prior.toml"
    path.write_text(PRIOR_TEXT.replace('regrip_hold = { dist = "fixed", value = 1.0 }',
                                       'regrip_hold = { dist = "fixed", value = 2.5 }'))  # fmt: skip
    prior = load_prior(path)
    assert {p.regrip_hold for p in prior.walker.sample(5, 0)} == {2.5}
    with pytest.raises(ConfigError):
        load_prior(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("walker = [")
    with pytest.raises(ConfigError):
        load_prior(tmp_path / "bad.toml")


def test_drawn_people_are_plausible_params():
    prior = load_prior()
    p = prior.walker.sample(1, 9)[0]
    with pytest.raises(ParameterError):
        replace(p, mean_speed=1e9)
