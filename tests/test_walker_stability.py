"""The coupled human-walker loop (issue 15): margins over the population prior's grid, the
model against a time-domain simulation of the same linear loop, and the paper's eq 17 path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_assist.core.errors import ParameterError
from wmm_assist.learning.dmp.follower import FollowerParams
from wmm_assist.skills.walker import stability as st


def deployed() -> st.WalkerLoopParams:
    """The follow walker with its defaults, the adaptation at its fastest (the yield rate)."""
    p = FollowerParams()
    return st.WalkerLoopParams(
        "follow", p.inertia, p.damping, p.adapt_gain * p.yield_factor, p.ripple_max
    )


def test_phase_margin_over_the_prior_grid():
    grid = st.prior_grid()
    assert len(grid) == 480
    walker = deployed()
    worst = math.inf
    for h in grid:
        r = st.loop_margins_at(h, walker)
        assert r["stable"], h
        assert r["phase_margin_deg"] >= 45.0, (h, r)
        assert r["gain_margin_db"] >= 6.0, (h, r)
        worst = min(worst, r["phase_margin_deg"])
    assert worst < 90.0  # the grid reaches the hard corner (a margin that means something)


def test_slow_adaptation_alone_is_also_stable():
    """The nominal adaptation gain (outside a pull-back) keeps the margin too."""
    p = FollowerParams()
    walker = st.WalkerLoopParams("follow", p.inertia, p.damping, p.adapt_gain, p.ripple_max)
    for h in st.prior_grid(damping=(15.0, 60.0), mass=(45.0, 120.0)):
        assert st.loop_margins_at(h, walker)["phase_margin_deg"] >= 45.0


def test_paper_eq17_path_has_almost_no_margin():
    """The issue's finding: eq 17 (xdot_f -> integrator -> DMP spring) with the default user
    has a margin of a few degrees, and a stiff arm makes it unstable."""
    paper = st.WalkerLoopParams("attractor", 75.0, 150.0)
    user = st.HumanLoopParams(300.0, 30.0, 1e6, 0.5, 0.0)  # the paper's velocity-source user
    assert st.loop_margins_at(user, paper)["phase_margin_deg"] < 10.0
    stiff = st.HumanLoopParams(500.0, 30.0, 1e6, 0.5, 0.0)
    assert not st.loop_margins_at(stiff, paper)["stable"]


def test_human_impedance_limits():
    h = st.HumanLoopParams(400.0, 30.0, 70.0, 0.5, 2.0, 0.0)
    # high frequency: the arm's damper; low frequency: the arm spring in series with the
    # body's integral "spring" m / (tau_p T_i)
    assert abs(st.human_impedance(h, np.array([1e6j]))[0] - 30.0) < 0.1
    w = 1e-4
    kb = 70.0 / (0.5 * 2.0)
    k_eff = 400.0 * kb / (400.0 + kb)
    z = st.human_impedance(h, np.array([1j * w]))[0]
    assert abs(z * 1j * w - k_eff) / k_eff < 1e-3


def _growth(res, t_from: float) -> float:
    """Envelope growth rate (1/s) of the force from t_from on (log of peak-per-window slope)."""
    t, f = res["t"], res["f"]
    keep = t >= t_from
    t, f = t[keep], np.abs(f[keep])
    n = 8
    edges = np.linspace(t[0], t[-1], n + 1)
    peaks = [f[(t >= a) & (t < b)].max() for a, b in zip(edges[:-1], edges[1:], strict=True)]
    mids = 0.5 * (edges[:-1] + edges[1:])
    return float(np.polyfit(mids, np.log(np.maximum(peaks, 1e-300)), 1)[0])


@pytest.mark.parametrize(
    "human",
    [
        st.HumanLoopParams(800.0, 15.0, 45.0, 0.8, 4.0, 20.0),
        st.HumanLoopParams(300.0, 40.0, 90.0, 0.5, 2.5, 0.0),
    ],
)
@pytest.mark.parametrize("structure", ["vac", "follow"])
def test_gain_margin_matches_a_time_domain_simulation(human, structure):
    """The margin is not an artefact of the frequency model: scaled by 0.8x its gain margin the
    simulated sampled loop decays, by 1.25x it grows, near the predicted phase crossover (the
    force is held over 10 ms, so the measured frequency is coarse)."""
    walker = deployed() if structure == "follow" else st.WalkerLoopParams("vac", 2.0, 70.0)
    r = st.loop_margins_at(human, walker)
    gm = 10.0 ** (r["gain_margin_db"] / 20.0)
    w_pc = r["phase_crossover_radps"]
    assert math.isfinite(gm) and gm > 1.0
    lo = st.simulate_loop(human, walker, duration=6.0, gain=0.8 * gm)
    hi = st.simulate_loop(human, walker, duration=6.0, gain=1.25 * gm)
    assert _growth(lo, 1.0) < 0.0
    assert _growth(hi, 1.0) > 0.0
    # the growing oscillation's frequency: zero crossings of the force in the last seconds
    t, f = hi["t"], hi["f"]
    keep = t > 3.0
    zc = t[keep][np.flatnonzero(np.diff(np.sign(f[keep])) != 0)]
    w_sim = math.pi / float(np.mean(np.diff(zc)))
    assert abs(w_sim / w_pc - 1.0) < 0.25


def test_nominal_loop_decays_in_simulation():
    """At the designed gain the simulated loop's free response decays (every grid corner of
    stiffness and mass)."""
    walker = deployed()
    for k in (150.0, 800.0):
        for m in (45.0, 120.0):
            h = st.HumanLoopParams(k, 15.0, m, 0.8, 1.5, 20.0)
            res = st.simulate_loop(h, walker, duration=12.0)
            early = np.abs(res["f"][res["t"] < 2.0]).max()
            late = np.abs(res["f"][res["t"] > 10.0]).max()
            assert late < 0.2 * early


def test_bad_parameters_are_refused():
    with pytest.raises(ParameterError, match="structure"):
        st.WalkerLoopParams("spring")
    with pytest.raises(ParameterError, match="arm_stiffness"):
        st.HumanLoopParams(arm_stiffness=-1.0)
    with pytest.raises(ParameterError, match="structure"):
        st.simulate_loop(st.HumanLoopParams(), st.WalkerLoopParams("attractor"))


def test_zero_delay_vac_poles_are_analytic():
    """Without delays and with a velocity-source user, L = (c s + k) / (s (Lambda s + U)):
    the closed loop is Lambda s^2 + (U + c) s + k = 0."""
    h = st.HumanLoopParams(300.0, 30.0, 1e9, 0.5, 0.0)
    w = st.WalkerLoopParams("vac", 75.0, 150.0)
    timing = st.LoopTiming(control_dt=1e-9, sensor_delay=0.0, people_dt=0.0,
                           base_time_constant=0.0)  # fmt: skip
    poles = st.closed_loop_poles(h, w, timing)
    want = np.roots([75.0, 180.0, 300.0])
    got = poles[np.argsort(-poles.real)][:2]
    assert np.allclose(np.sort_complex(got), np.sort_complex(want), rtol=1e-4)


def test_sideways_and_yaw_admittances_keep_the_margin():
    """The follow walker's sideways channel (the same body and arms) and its yaw channel (the
    arms' rotational stiffness k y^2 and damping c y^2 about the bar centre, y the hand offset
    of 0.19 m, the heading kinematic: a velocity source) keep >= 45 deg over the prior."""
    p = FollowerParams()
    lateral = st.WalkerLoopParams("vac", p.lateral_inertia, p.lateral_damping)
    yaw = st.WalkerLoopParams("vac", p.yaw_inertia, p.yaw_damping)
    y = 0.19
    for h in st.prior_grid():
        assert st.loop_margins_at(h, lateral)["phase_margin_deg"] >= 45.0
    for k in (150.0, 250.0, 400.0, 600.0, 800.0):
        for c in (15.0, 25.0, 40.0, 60.0):
            h = st.HumanLoopParams(k * y * y, c * y * y, 1e6, 0.5, 0.0)
            r = st.loop_margins_at(h, yaw)
            assert r["stable"] and r["phase_margin_deg"] >= 45.0, (k, c, r)
