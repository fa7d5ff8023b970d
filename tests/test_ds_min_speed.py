"""Finite-time arrival of a learned dynamical system: ``with_min_speed`` (learning/ds/model.py).

Checked: the scaled field keeps the Lyapunov decrease of the learned LPV-DS (property over
random positions), never goes slower than the floor, leaves the goal and fast motion alone, and
on a linear field arrives at the time the closed form gives."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from test_ds_paths import fitted
from wmm_assist.learning.ds import with_min_speed

DS, _, SIZE = fitted("s_curve_2d")  # the DS test suite's learned planar path


@settings(max_examples=200, deadline=None)
@given(
    offset=st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)),
    floor=st.floats(0.001, 0.2),
)
def test_scaled_field_keeps_the_lyapunov_decrease(offset, floor):
    x = DS.goal + SIZE * np.array(offset)
    floor *= SIZE
    e = x - DS.goal
    if np.linalg.norm(e) < 1e-6:
        return
    f = DS.velocity(x)
    g = with_min_speed(f, floor)
    grad = 2.0 * DS.P @ e
    assert grad @ f < 0.0
    assert grad @ g < 0.0  # still converges
    assert np.linalg.norm(g) >= floor * (1 - 1e-12)  # never slower than the floor
    assert np.linalg.norm(g) >= np.linalg.norm(f) * (1 - 1e-12)
    np.testing.assert_allclose(g / np.linalg.norm(g), f / np.linalg.norm(f), atol=1e-12)


def test_goal_and_fast_motion_unchanged():
    np.testing.assert_array_equal(with_min_speed(np.zeros(2), 0.03), np.zeros(2))
    fast = np.array([0.2, -0.3])
    assert with_min_speed(fast, 0.03) is fast
    assert np.linalg.norm(with_min_speed(np.array([1e-4, 0.0]), 0.03)) == pytest.approx(0.03)


@pytest.mark.parametrize(("rate", "floor"), [(0.5, 0.03), (1.0, 0.02), (2.0, 0.05)])
def test_linear_field_arrives_when_the_closed_form_says(rate, floor):
    """x' = -r x from d0 = 1 m to the tolerance d = 0.01 m. Unscaled: ln(d0 / d) / r. With the
    floor: exponential until the speed r x falls to the floor (x1 = floor / r), then at the
    floor: ln(d0 / x1) / r + (x1 - d) / floor."""
    d0, d, dt = 1.0, 0.01, 1e-4
    x1 = floor / rate
    expected = math.log(d0 / x1) / rate + (x1 - d) / floor
    x, t = d0, 0.0
    while x > d:
        x += dt * float(with_min_speed(np.array([-rate * x]), floor)[0])
        t += dt
    assert t == pytest.approx(expected, abs=5 * dt + 1e-3 * expected)
    assert t < math.log(d0 / d) / rate  # sooner than the learned rate alone


def test_learned_path_reaches_the_tolerance_sooner_with_the_floor():
    """Rolled out from the demonstrations' start: all reach 1 % of the carry's length, a floor
    never later, and one above the learned field's final speeds sooner."""

    def arrival(floor, dt=0.01):
        x, t = DS.start.copy(), 0.0
        length = np.linalg.norm(DS.goal - DS.start)
        while np.linalg.norm(DS.goal - x) > 0.01 * length and t < 120.0:
            x = x + dt * with_min_speed(DS.velocity(x), floor)
            t += dt
        return t

    plain = arrival(0.0)
    assert plain < 120.0
    assert arrival(0.03 * SIZE) <= plain
    assert arrival(0.1 * SIZE) < plain
