"""Closed loop in the simulator (issue 15): a walking person (body, arms, reaction) with the
walker whose learned gait is faster than the person walks today. The paper's eq 17 walker
leads and pulls; the follow walker matches the person and never pulls below -10 N."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wmm_assist.backends.sim.runner import Contact, Simulation
from wmm_assist.experiments.walker_dmp.config import DmpConfig
from wmm_assist.experiments.walker_lab import WalkerLab
from wmm_assist.robot import presets
from wmm_assist.sim.people.prior import load_prior
from wmm_assist.sim.people.walking_person import WalkingPerson
from wmm_assist.skills.walker import learn_from_recordings

pytestmark = pytest.mark.slow


def _run(lab, person, ctrl, duration, seed, timeline=()):
    body = WalkingPerson(person, timeline)
    sim = Simulation(lab.robot, [Contact("user", body, "tool", ("handle_left", "handle_right"))])
    return sim.run(ctrl, duration, lab.q0, seed=seed)


def _lab(arm_q=presets.WALKER_ARM_Q):
    """The walker lab with the arm at ``arm_q`` (the 0.7.0 posture, ``WALKER_ARM_Q_IK``, gives
    way under a heavy lean: the mechanisms below were seen, and are shown, there)."""
    lab = WalkerLab()
    lab.q0 = presets.q_full(arm_q)
    return lab


def _learned(lab, cfg, person):
    """The person's gait model from three 15 s learning walks (seeds 1-3)."""
    vac = cfg.learning_vac
    demos = [
        _run(lab, person, lab.controller("learning", vac_params=vac), 15.0, s) for s in (1, 2, 3)
    ]
    return learn_from_recordings(demos, cfg.gait)


def _pull_and_speed(rec, t_from):
    """Lowest handle force from ``t_from`` (N) and the walker's mean speed from 10 s (m/s)."""
    t, f = np.asarray(rec["t"]), np.asarray(rec["ctrl_fx_base"])
    keep = (t >= t_from) & np.isfinite(f)
    speed = (rec["base_x"][-1] - rec["base_x"][t >= 10.0][0]) / (t[-1] - 10.0)
    return float(f[keep].min()), float(speed)


def test_follow_walker_does_not_pull_a_user_slower_than_the_learned_gait():
    lab, cfg = WalkerLab(), DmpConfig()
    # a person of the tuning population (seed 1000, person 7: 0.30 m/s, 1.8 s, k = 357 N/m)
    person = load_prior().walker.person(1000, 7)
    model = _learned(lab, cfg, person)
    slow = 0.7  # today the person walks at 70 % of their demonstrations' pace
    out = {}
    for path in ("follow", "attractor"):
        ctrl = lab.controller("dmp", vac_params=cfg.vac, model=model, dmp_params=cfg.dmp,
                              dmp_options=replace(cfg.options, xf_path=path))  # fmt: skip
        rec = _run(lab, person, ctrl, 25.0, 7, [(0.0, "pace", {"factor": slow})])
        f_min, speed = _pull_and_speed(rec, 4.0)
        t = np.asarray(rec["t"])
        intended = float(np.mean(np.asarray(rec["user_v_intended"])[t >= 10.0]))
        out[path] = (f_min, speed / intended)
    assert model.m_dot_ave > slow * person.mean_speed * 1.1  # the learned gait would lead
    f_min, ratio = out["follow"]
    assert f_min >= -10.0
    assert abs(ratio - 1.0) < 0.1  # the walker walks at the person's speed of today
    assert out["attractor"][0] < f_min  # eq 17 pulls harder (it leads with the learned speed)


def test_no_replayed_gait_ripple_against_a_stiff_arm():
    """A heavy leaner with a stiff arm (tuning seed 1000, person 147: 0.32 m/s with a 0.23 m/s
    stride swing, k = 659 N/m, 40 N support load). At the 0.7.0 arm posture (the handle gives
    way under the lean) the ripple learned from the VAC-driven demonstrations lags the person's
    stride; replayed (``ripple_gain=1``) it tows them below -10 N. The default follower (no
    ripple) does not pull below -10 N and still walks at the person's speed there, and at the
    walker posture (docs/equations.md, "The gait ripple", "The walker posture")."""
    cfg = DmpConfig()
    person = load_prior().walker.person(1000, 147)
    lab = _lab()
    ctrl = lab.controller("dmp", vac_params=cfg.vac, model=_learned(lab, cfg, person),
                          dmp_params=cfg.dmp, dmp_options=cfg.options)  # fmt: skip
    f_min, speed = _pull_and_speed(_run(lab, person, ctrl, 25.0, 7), 2.0)
    assert f_min >= -10.0 and abs(speed / person.mean_speed - 1.0) < 0.15
    lab = _lab(presets.WALKER_ARM_Q_IK)
    model = _learned(lab, cfg, person)
    out = {}
    for gain in (0.0, 1.0):
        opts = replace(cfg.options, follower=replace(cfg.options.follower, ripple_gain=gain))
        ctrl = lab.controller("dmp", vac_params=cfg.vac, model=model, dmp_params=cfg.dmp,
                              dmp_options=opts)  # fmt: skip
        rec = _run(lab, person, ctrl, 25.0, 7)
        f_min, speed = _pull_and_speed(rec, 2.0)
        out[gain] = (f_min, speed / person.mean_speed)
    assert cfg.options.follower.ripple_gain == 0.0
    # the speed estimate is bounded by what the walker may command (no wind-up at the limit)
    assert ctrl.follower.params.v_max == ctrl.limits.v_forward < cfg.options.follower.v_max
    assert out[0.0][0] >= -10.0
    assert abs(out[0.0][1] - 1.0) < 0.15
    assert out[1.0][0] < -10.0  # the replayed ripple pulls


def test_the_speed_estimate_does_not_wind_up_against_the_acceleration_limit():
    """A stiff arm and a heavy, swinging support load (tuning seed 1000, person 243: 598 N/m,
    40 +- 14 N, 0.22 m/s). At the 0.7.0 arm posture (the handle gives way under the lean),
    integrating the push while the acceleration limit holds the walker back
    (``windup_tol=inf``) gives a limit cycle at about 1 Hz that pulls the person hard; the
    default conditional integration does not (docs/equations.md, "The rate limit and the speed
    estimate"). At the walker posture the handle holds and neither pulls below -10 N."""
    from wmm_assist.skills.walker import learn_user_profile
    from wmm_assist.study.seeds import sim_seed

    cfg = DmpConfig()
    person = load_prior().walker.person(1000, 243)
    seed = sim_seed(1000, 243)  # the walker study's runs of this person
    vac = cfg.learning_vac
    out = {}
    for arm_q in (presets.WALKER_ARM_Q_IK, presets.WALKER_ARM_Q):
        lab = _lab(arm_q)
        demos = [_run(lab, person, lab.controller("learning", vac_params=vac), 15.0, seed + k)
                 for k in (1, 2, 3)]  # fmt: skip
        model, profile = learn_from_recordings(demos, cfg.gait), learn_user_profile(demos)
        for tol in (cfg.options.follower.windup_tol, float("inf")):
            opts = replace(cfg.options, follower=replace(cfg.options.follower, windup_tol=tol))
            ctrl = lab.controller("dmp", vac_params=cfg.vac, model=model, dmp_params=cfg.dmp,
                                  dmp_options=opts, profile=profile)  # fmt: skip
            rec = _run(lab, person, ctrl, 25.0, seed + 100)
            t, v = np.asarray(rec["t"]), np.asarray(rec["base_vx"])
            f_min, speed = _pull_and_speed(rec, 2.0)
            out[arm_q, tol] = (f_min, speed / person.mean_speed, float(np.std(v[t >= 5.0])))
    for tol in (cfg.options.follower.windup_tol, float("inf")):
        assert out[presets.WALKER_ARM_Q, tol][0] >= -10.0  # the handle holds: no limit cycle
    old = presets.WALKER_ARM_Q_IK
    on, off = out[old, cfg.options.follower.windup_tol], out[old, float("inf")]
    assert off[0] < -20.0 and off[2] > 0.13  # the limit cycle without the anti-windup
    assert on[0] > off[0] + 10.0 and on[2] < off[2]
    assert abs(on[1] - 1.0) < 0.15  # and the walker still walks at the person's speed
