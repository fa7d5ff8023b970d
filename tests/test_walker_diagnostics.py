"""The learning report: steady walks pass, walks with stops or mixed periods warn, and
``wmm-assist learn walker --strict`` refuses to save a model learned from them."""

from __future__ import annotations

import numpy as np
import pytest

from wmm_assist import cli
from wmm_assist.core.errors import ParameterError
from wmm_assist.io.recording import Recording
from wmm_assist.learning.dmp.gait import learn_gait
from wmm_assist.skills.walker.diagnostics import DiagnosisParams, diagnose_gait


def walk(period=2.25, duration=20.0, dt=0.01, v_ave=0.174, stop=None, seed=0):
    """A walker recording: a periodic push-and-roll velocity; ``stop=(t0, t1)`` stands still."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, dt)
    ph = 2 * np.pi * t / period
    v = v_ave + 0.08 * np.sin(ph) + 0.03 * np.sin(2 * ph + 0.5) + rng.normal(0, 0.005, t.size)
    if stop is not None:
        v[(t >= stop[0]) & (t < stop[1])] = 0.0
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    return Recording({"t": t, "base_x": x, "base_vx": v, "fx": 10 + 0 * t, "fz": -20 + 0 * t})


def test_steady_walks_give_no_warning_and_report_their_gaits():
    recs = [walk(seed=s) for s in range(3)]
    model = learn_gait(recs)
    diag = diagnose_gait(recs, model)
    assert diag.ok, diag.warnings
    for r in diag.recordings:
        assert r.n_gaits >= 7
        assert r.period_mean == pytest.approx(2.25, rel=0.03)
        assert r.speed_mean == pytest.approx(0.174, rel=0.03)
        assert r.still_fraction < 0.05 and r.period_cv < 0.05 and r.coverage > 0.7


def test_a_walk_with_a_long_stop_warns():
    recs = [walk(duration=24.0, stop=(8.0, 16.0))]
    diag = diagnose_gait(recs, learn_gait(recs))
    assert not diag.ok
    assert any("standing still" in w for w in diag.warnings)


def test_mixed_periods_warn():
    fast, slow = walk(period=1.5), walk(period=2.6, seed=1)
    t = np.concatenate([fast["t"], slow["t"] + 20.0])
    x = np.concatenate([fast["base_x"], slow["base_x"] + fast["base_x"][-1]])
    v = np.concatenate([fast["base_vx"], slow["base_vx"]])
    rec = Recording({"t": t, "base_x": x, "base_vx": v, "fx": 0 * t, "fz": 0 * t})
    diag = diagnose_gait([rec], learn_gait([rec]))
    # one period fits neither half: the diagnosis sees the walk change its period
    assert any("changes its period" in w for w in diag.warnings), diag.warnings


def test_params_are_validated():
    with pytest.raises(ParameterError, match="max_period_cv"):
        DiagnosisParams(max_period_cv=-1.0)


def test_learn_strict_refuses_a_poor_recording(tmp_path, capsys):
    good = [walk(seed=s).save(tmp_path / f"g{s}.parquet") for s in range(2)]
    bad = walk(duration=24.0, stop=(8.0, 16.0)).save(tmp_path / "stumble.parquet")
    with pytest.raises(SystemExit) as exc:
        cli.main(["learn", "walker", *map(str, good), "--out", str(tmp_path / "ok")])
    out, err = capsys.readouterr()
    assert exc.value.code in (0, None), err
    assert "period" in out and "warning" not in err and (tmp_path / "ok.npz").exists()
    with pytest.raises(SystemExit) as exc:
        cli.main(["learn", "walker", str(bad), "--out", str(tmp_path / "m")])
    out, err = capsys.readouterr()
    assert exc.value.code in (0, None) and "warning:" in err and "standing still" in err
    with pytest.raises(SystemExit) as exc:
        cli.main(["learn", "walker", str(bad), "--out", str(tmp_path / "s"), "--strict"])
    out, err = capsys.readouterr()
    assert exc.value.code == 9 and "--strict" in err
    assert not (tmp_path / "s.npz").exists()
