"""The heavy-lean pattern at a grab: a user whose normal support load is above the paper's
40 N can take hold of a walker that does not know them yet; a fall is still a fall."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.safety.base import Observation, parse_vector
from wmm_assist.safety.falls import FallParams, FallPatterns

DT = 0.01


def _obs(t, load, v=0.0):
    w = (5.0, 0.0, -load, 0.0)
    return Observation(
        t=t, stamp=t, raw=w, wrench=parse_vector(w, 4), velocity=(v, 0.0, 0.0),
        command=(v, 0.0, 0.0),
    )  # fmt: skip


def _run(loads, speeds=None, t0=0.0):
    m = FallPatterns()
    faults = []
    for k, load in enumerate(loads):
        v = 0.0 if speeds is None else speeds[k]
        f = m.check(_obs(t0 + k * DT, load, v))
        if f is not None:
            faults.append((round(t0 + k * DT, 6), f.code))
    return m, faults


@settings(max_examples=40, deadline=None)
@given(load=st.floats(41.0, 59.0), start=st.integers(1, 20))
def test_a_heavy_grab_then_walking_is_no_emergency(load, start):
    # unloaded, then the hands take ``load`` within 50 ms and the walker starts moving at once
    n = 400
    loads = [0.0] * start + [min(load, load * (k + 1) / 5) for k in range(n)]
    speeds = [0.0] * start + [min(0.3, 0.01 * k) for k in range(n)]
    _, faults = _run(loads, speeds)
    assert faults == []


def test_the_hard_limit_holds_during_the_grab():
    loads = [0.0, 30.0, 50.0, 61.0]
    _, faults = _run(loads)
    assert faults == [(0.03, "heavy_lean")]


def test_after_the_grab_window_a_stumble_is_an_emergency():
    p = FallParams()
    n_grab = int(p.grab_window / DT) + 300  # the window and 3 s of walking at 30 N
    loads = [0.0] + [30.0] * n_grab + [30.0 + 3.0 * k for k in range(1, 11)]  # to 60 N in 0.1 s
    speeds = [0.0] + [0.3] * (n_grab + 10)
    _, faults = _run(loads, speeds)
    assert faults and faults[0][1] == "heavy_lean"
    # the threshold: 20 N above the ~30 N average, i.e. crossed at 51 N (the 7th step)
    t_stumble = (1 + n_grab) * DT
    assert abs(faults[0][0] - (t_stumble + 6 * DT)) < 1.5 * DT


def test_without_a_grab_the_paper_rule_stands():
    # loaded from the first sample (no grab seen): 52 N standing still is the paper's emergency
    _, faults = _run([52.0])
    assert faults == [(0.0, "heavy_lean")]
    # a still walker, long after the grab, with a sudden heavy lean: an emergency as well
    n = int(FallParams().grab_window / DT) + 400
    _, faults = _run([0.0] + [10.0] * n + [52.0])
    assert faults and faults[0][1] == "heavy_lean"


def test_a_regrip_opens_a_new_window():
    p = FallParams()
    n = int(p.grab_window / DT) + 50
    # hold 10 N, let go for 0.6 s, re-grip with 45 N: the new grab is not a fall
    loads = [0.0] + [10.0] * n + [0.0] * 60 + [45.0] * n
    _, faults = _run(loads)
    assert faults == []


def test_a_light_users_dip_is_no_grab():
    # a light user's load dips below 2 N for 0.2 s within the steps, then a 52 N stumble:
    # an emergency (a dip shorter than grab_after opens no window)
    p = FallParams()
    n = int(p.grab_window / DT) + 50
    loads = [0.0] + [5.0] * n + [1.0] * 20 + [52.0] * 5
    speeds = [0.0] + [0.12] * (n + 25)
    _, faults = _run(loads, speeds)
    assert faults and faults[0][1] == "heavy_lean"
