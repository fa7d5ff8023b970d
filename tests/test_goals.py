"""The reproduction's goals, asserted (slow: ``pytest -m slow``; about 10 minutes on 2 cores).

1. The full ``wmm-assist reproduce`` (run once per session, in a temporary folder) meets every
   README headline goal: each checked row of the report's headline table (each ``Headline``
   with a check in ``experiments/*/headlines.py``, paper-literal variants excepted) is "met".
2. The co-manipulation experiment meets the paper's figures for seeds 0 to 9 at 1, 3 and 5 kg:
   largest relative target error <= 0.07, force MAE / max support force <= 0.0835, carry
   velocity MAE / max commanded velocity <= 0.121. Cases that fail today are marked
   ``xfail(strict=True)`` with the measured value, so they turn red when fixed.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from wmm_assist.experiments import registry
from wmm_assist.report.report import lookup

pytestmark = pytest.mark.slow

COMANIP_GOALS = {"target_error_max_rel": 0.07, "force_mae_rel": 0.0835, "velocity_mae_rel": 0.121}
MASSES = ("1kg", "3kg", "5kg")
SEEDS = range(10)

#: (seed, mass, metric) -> measured value, for the cases that miss the paper's figure today
#: (``ComanipConfig(seed=S)``, the learned-DS reproduction, eq 26 on the demonstrations' force by
#: displacement; measured on 2 cores with the working tree of this session, helper H5).
#: Before the displacement fit 18 of 30 runs missed the force MAE in the lower step (0.10-0.56).
#: Empty since 0.4.0: seed 9 at 5 kg (0.0945 in 0.3.0, the lower's eq-25 fit 3.5 N off at its
#: clamped deep end) measures 0.082 with the finite-time arrival (ReproductionParams.min_speed).
KNOWN_SHORT: dict[tuple[int, str, str], float] = {}


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("goals") / "repro"
    res = subprocess.run(
        [sys.executable, "-m", "wmm_assist", "reproduce", "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    return out, json.loads((out / "metrics.json").read_text())


def test_every_headline_goal_is_met(reproduction):
    out, metrics = reproduction
    failures, checked = [], 0
    for name in registry.names():
        exp = registry.get(name)
        assert name in metrics, f"{name} did not run"
        for h in exp.headlines:
            if h.check is None or getattr(h, "variant", False):
                continue
            checked += 1
            try:
                value = float(lookup(metrics[name], h.key))
            except KeyError:
                failures.append(f"{name} {h.key}: missing")
                continue
            if not h.met(value):
                failures.append(f"{name} {h.key} = {value:.4g}: goal {h.goal}")
    assert checked >= 20
    assert not failures, "headline goals not met:\n" + "\n".join(failures)
    # the table the README points to says the same
    md = (out / "report.md").read_text()
    assert f"{checked} of {checked} checked headline figures meet their goal" in md


@pytest.fixture(scope="module")
def comanip_seed_metrics(tmp_path_factory):
    """Seed -> the comanip metrics (one full run per seed, all three masses)."""
    from wmm_assist.experiments.comanip import run
    from wmm_assist.experiments.comanip.config import ComanipConfig

    root = tmp_path_factory.mktemp("comanip-seeds")
    return {s: run(ComanipConfig(seed=s), root / f"seed{s}").metrics for s in SEEDS}


def _cases():
    for seed in SEEDS:
        for mass in MASSES:
            for key, goal in COMANIP_GOALS.items():
                marks = ()
                if (seed, mass, key) in KNOWN_SHORT:
                    value = KNOWN_SHORT[(seed, mass, key)]
                    marks = pytest.mark.xfail(
                        strict=True, reason=f"measured {key} = {value:.4f} > {goal} (seed {seed})"
                    )
                yield pytest.param(
                    seed, mass, key, goal, marks=marks, id=f"seed{seed}-{mass}-{key}"
                )


@pytest.mark.parametrize(("seed", "mass", "key", "goal"), list(_cases()))
def test_comanip_seed_meets_the_paper(comanip_seed_metrics, seed, mass, key, goal):
    value = comanip_seed_metrics[seed][mass][key]
    assert value <= goal, f"seed {seed} {mass}: {key} = {value:.4f} > {goal}"
