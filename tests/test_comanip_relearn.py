"""Issue 16: the experiment saves every demonstration, ``learn comanip`` re-learns its model from
them with equal results, the model stores its mass, ``sim comanip`` uses it and warns on a
``--mass`` that differs; the learned step motions reach their targets by construction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_assist import cli
from wmm_assist.experiments.comanip import ComanipConfig
from wmm_assist.experiments.comanip.run import run
from wmm_assist.skills.comanip import STEPS, ComanipModel

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("comanip-quick")
    res = run(ComanipConfig(start="initial"), out, quick=True)
    return out, res


def _call(capsys, *args):
    with pytest.raises(SystemExit) as exc:
        cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return (0 if exc.value.code is None else exc.value.code), out, err


def test_every_demonstration_saved_and_relearned_equal(quick_run, capsys, tmp_path):
    out, res = quick_run
    demos = sorted(out.glob("demo_1kg_*.parquet"))
    assert len(demos) == res.config["n_demos"] == 2
    code, _, err = _call(capsys, "learn", "comanip", *demos, "--out", tmp_path / "m.npz")
    assert code == 0, err
    a = ComanipModel.load(out / "comanip_model_1kg.npz")
    b = ComanipModel.load(tmp_path / "m.npz")
    assert b.mass == a.mass == 1.0
    np.testing.assert_allclose(b.static_load, a.static_load, rtol=0, atol=1e-12)
    for name in ("lift_stiffness", "lower_stiffness", "targets", "step_durations"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-9, atol=1e-9)
    for step in STEPS:
        np.testing.assert_allclose(b.ds(step).A, a.ds(step).A, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(b.ds(step).goal, a.ds(step).goal, rtol=0, atol=1e-12)


def test_quick_run_steps_end_by_the_skill(quick_run):
    _, res = quick_run
    m = res.metrics["1kg"]
    assert m["step_end"] == {"lift": "reached", "carry": "reached", "lower": "reached"}
    assert m["reached_by_skill"] == 1.0
    assert m["target_error_max_rel"] <= 0.02  # the reach tolerance plus the last tick's motion


def test_learned_motions_converge_from_any_start_in_the_region(quick_run):
    out, _ = quick_run
    skill = ComanipModel.load(out / "comanip_model_1kg.npz")
    rng = np.random.default_rng(3)
    for step in STEPS:
        ds = skill.ds(step)
        g = ds.goal
        length = float(np.linalg.norm(g))
        for _ in range(5):
            # starts anywhere between the start and the goal, up to 10 % of the length aside
            x0 = rng.uniform(0, 1) * g + rng.uniform(-0.1, 0.1, g.size) * length
            _, ok = ds.rollout(x0, dt=0.02, max_time=120.0, tol=0.01 * length)
            assert ok, (step, x0)
        # retargeted to a new goal it converges there
        new = 1.2 * g
        moved = ds.retargeted(new, np.zeros_like(g))
        path, ok = moved.rollout(np.zeros_like(g), dt=0.02, max_time=120.0, tol=0.01 * length)
        assert ok and np.linalg.norm(path[-1] - new) <= 0.01 * length


def test_sim_uses_the_model_mass_and_warns_on_a_mismatch(quick_run, capsys, tmp_path):
    out, _ = quick_run
    model = out / "comanip_model_1kg.npz"
    code, _, err = _call(capsys, "sim", "comanip", "--model", model, "--out", tmp_path / "a")
    assert code == 0 and "warning" not in err
    import json

    m = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert m["mass_kg"] == 1.0 and m["mass_mismatch"] is False
    code, _, err = _call(
        capsys, "sim", "comanip", "--model", model, "--mass", "3", "--out", tmp_path / "b"
    )
    assert code == 0 and "differs from the model" in err
    m = json.loads((tmp_path / "b" / "metrics.json").read_text())
    assert m["mass_kg"] == 3.0 and m["mass_mismatch"] is True
    assert math.isfinite(m["target_error_max_rel"])
