"""Step segmentation (issue 16): the lift / carry / lower split against a known truth.

Synthetic demonstrations (minimum-jerk steps, pauses 0-1 s, measurement noise) have an
analytic truth: the 5 %-of-peak-speed onset and offset of each minimum-jerk step. Simulated
demonstrations of people drawn from the prior are checked against the simulator's logged
truth (the tool's true motion, docs/equations.md "Step segmentation (issue 16)").
"""

from __future__ import annotations

import numpy as np
import pytest

from wmm_assist.core.errors import ParameterError, RecordingError
from wmm_assist.io.recording import Recording
from wmm_assist.skills.comanip import STEPS, SplitParams, split_demonstration

DT = 0.01
# 5 %-of-peak point of a minimum-jerk speed 30 s^2 (1 - s)^2 / T (peak 1.875 / T):
# 16 s^2 (1 - s)^2 = 0.05
S5 = 0.5 * (1.0 - np.sqrt(1.0 - np.sqrt(0.05)))


def _minjerk(t, t0, T):
    s = np.clip((t - t0) / T, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5, (30 * s**2 - 60 * s**3 + 30 * s**4) / T


def synthetic(seed, pauses, noise_v=0.004, noise_p=0.0, with_velocity=True):
    """A lift / carry / lower demonstration with known step times; returns (rec, truth)."""
    rng = np.random.default_rng(seed)
    durs = rng.uniform(2.4, 3.75), rng.uniform(6.4, 10.0), rng.uniform(2.4, 3.75)
    lift, lower = rng.uniform(0.14, 0.18, 2)
    carry = np.array([0.9, -1.35]) * rng.uniform(0.95, 1.05, 2)
    bulge = rng.uniform(-0.05, 0.05)
    starts = [1.0]
    starts.append(starts[0] + durs[0] + pauses[0])
    starts.append(starts[1] + durs[1] + pauses[1])
    t = np.arange(0.0, starts[2] + durs[2] + 2.0, DT)
    sl, vl = _minjerk(t, starts[0], durs[0])
    sc, vc = _minjerk(t, starts[1], durs[1])
    sd, vd = _minjerk(t, starts[2], durs[2])
    side = np.array([-carry[1], carry[0]]) / np.linalg.norm(carry)
    beta, dbeta = 4 * sc * (1 - sc), 4 * (1 - 2 * sc) * vc
    p = np.zeros((t.size, 3))
    v = np.zeros((t.size, 3))
    p[:, :2] = np.outer(sc, carry) + np.outer(beta, bulge * side)
    v[:, :2] = np.outer(vc, carry) + np.outer(dbeta, bulge * side)
    p[:, 2] = lift * sl - lower * sd
    v[:, 2] = lift * vl - lower * vd
    p += rng.normal(0.0, noise_p, p.shape) if noise_p > 0 else 0.0
    v += rng.normal(0.0, noise_v, v.shape) if noise_v > 0 else 0.0
    cols = {"t": t}
    for i, ax in enumerate("xyz"):
        cols[f"tool_{ax}"] = p[:, i]
        if with_velocity:
            cols[f"tool_v{ax}"] = v[:, i]
    truth = {
        s: (t0 + S5 * T, t0 + (1 - S5) * T) for s, t0, T in zip(STEPS, starts, durs, strict=True)
    }
    return Recording(cols), truth


def _err(sp, truth):
    return max(abs(sp.times[s][j] - truth[s][j]) for s in STEPS for j in (0, 1))


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("pauses", [(0.0, 0.0), (0.0, 1.0), (0.35, 0.6), (1.0, 1.0)])
def test_split_synthetic_within_0_2_s(seed, pauses):
    rec, truth = synthetic(seed, pauses)
    sp = split_demonstration(rec)
    assert _err(sp, truth) <= 0.2, (sp.times, truth)
    # a pause between steps is neither step: the next step begins after this one ended
    if min(pauses) >= 0.3:
        assert sp.lift[1] <= sp.carry[0] and sp.carry[1] <= sp.lower[0]
    for s in STEPS:  # ranges and times agree
        a, b = sp.bounds(s)
        t = rec["t"]
        assert t[a] - DT <= sp.times[s][0] <= t[a] + DT
        assert t[b - 1] - DT <= sp.times[s][1] <= t[b - 1] + DT


@pytest.mark.parametrize("seed", range(4))
def test_split_from_noisy_positions_only(seed):
    # no velocity columns: the split differentiates 0.1 mm-noise positions
    rec, truth = synthetic(seed, (0.5, 0.2), noise_v=0.0, noise_p=1e-4, with_velocity=False)
    assert _err(split_demonstration(rec), truth) <= 0.2


@pytest.mark.parametrize("seed", range(4))
def test_split_with_strong_velocity_noise(seed):
    # 0.03 m/s white noise (a third of the lift's peak speed): the threshold rises to noise_k
    # times the estimated noise floor, and the crossings are moved back to the 5 % level
    rec, truth = synthetic(seed, (1.0, 1.0), noise_v=0.03)
    sp = split_demonstration(rec)
    assert _err(sp, truth) <= 0.2
    assert sp.lift[1] <= sp.carry[0] and sp.carry[1] <= sp.lower[0]


def test_split_errors_and_params():
    t = np.arange(0, 5, DT)
    flat = Recording({"t": t, "tool_x": 0 * t, "tool_y": 0 * t, "tool_z": 0 * t})
    with pytest.raises(RecordingError, match="no carry"):
        split_demonstration(flat)
    rec, _ = synthetic(0, (0.5, 0.5))
    no_lower = Recording(
        {k: v for k, v in rec.columns.items()} | {"tool_vz": np.maximum(rec["tool_vz"], 0.0)}
    )
    with pytest.raises(RecordingError, match="no lower"):
        split_demonstration(no_lower)
    with pytest.raises(ParameterError, match="fraction"):
        SplitParams(fraction=0.0)
    with pytest.raises(ParameterError, match="noise_k"):
        SplitParams(noise_k=-1.0)


# --- simulated demonstrations of people from the prior -------------------------------------


def _prior_errors(seed: int, n: int, noise_v: float = 0.0) -> list[float]:
    from wmm_assist.backends.sim.runner import Contact, Simulation
    from wmm_assist.experiments.comanip.config import ComanipConfig
    from wmm_assist.experiments.comanip.metrics import split_errors
    from wmm_assist.experiments.comanip.scenario import _rig, log_step_truth, start_configuration
    from wmm_assist.robot.model import WmmModel
    from wmm_assist.sim.people.cocarrier import CoCarrier
    from wmm_assist.sim.people.demonstrator import Demonstrator
    from wmm_assist.sim.people.prior import load_prior
    from wmm_assist.skills.comanip import ComanipController

    setup = ComanipConfig(start="initial")
    model = WmmModel(end_effector="attachment")
    q0, _ = start_configuration(setup, model)
    rng = np.random.default_rng(seed)
    errs = []
    for pair in load_prior().comanip.sample(n, seed, task=setup.task()):
        rig = _rig(setup, pair.object_mass)
        demo, co = Demonstrator(pair.demonstrator), CoCarrier(pair.cocarrier)
        contacts = [
            Contact("demonstrator", demo, "tool"),
            Contact("cocarrier", co, "object_far_end"),
        ]
        demo.reset(seed)
        rec = Simulation(rig.robot, contacts).run(
            ComanipController(model), demo.plan_.duration + setup.demo_tail, q0, seed=seed
        )
        log_step_truth(rec, demo.plan_)
        truth = rec.metadata["step_truth_s"]
        # the truth is the tool's motion, which lags the plan
        assert truth["carry"][0] > demo.plan_.step_bounds("carry")[0]
        if noise_v > 0:  # a less precise velocity measurement than the simulator's
            cols = {
                f"tool_v{a}": rec[f"tool_v{a}"] + rng.normal(0, noise_v, len(rec)) for a in "xyz"
            }
            rec = rec.with_columns(cols)
        errs.append(split_errors([split_demonstration(rec)], [truth])["max_s"])
    return errs


def test_split_on_people_from_the_prior():
    errs = _prior_errors(seed=7, n=4)
    assert np.percentile(errs, 95) <= 0.2, errs


@pytest.mark.slow
@pytest.mark.parametrize(
    "noise_v",
    [
        0.0,
        pytest.param(0.003, marks=pytest.mark.xfail(
            strict=True,
            reason="measured 0.6.0: p95 0.267 s on prior seed 11 with 3 mm/s of velocity noise "
            "(34 of 40 within 0.11 s, 5 at 0.16-0.32 s where the noise floor sets the "
            "threshold, 1 at 2.5 s); without the noise the goal is met",
        )),
    ],
)  # fmt: skip
def test_split_on_many_people_from_the_prior(noise_v):
    errs = _prior_errors(seed=11, n=40, noise_v=noise_v)
    assert np.percentile(errs, 95) <= 0.2, sorted(errs)[-5:]
