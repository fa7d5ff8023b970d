"""The population-study engine on the cheap synthetic study: statistics, seeding, failures,
resume after a kill, and identical files whatever the number of processes."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from wmm_assist.core.errors import ParameterError
from wmm_assist.study import Goal, StudyError, run_study, summarize
from wmm_assist.study.report import person_badness, rank_worst
from wmm_assist.study.store import rows_table
from wmm_assist.study.summary import check_goals, metric_stats
from wmm_assist.study.synthetic import step_metrics, step_response

QUIET = {"progress": False, "report": False}


def _tables(d: Path):
    return pq.read_table(d / "results.parquet"), pq.read_table(d / "people.parquet")


def same_table(a, b) -> bool:
    """Equal schemas and equal values, NaN equal to NaN, float values bit for bit."""
    if a.schema != b.schema or a.num_rows != b.num_rows:
        return False
    for name in a.column_names:
        x, y = a.column(name).to_pylist(), b.column(name).to_pylist()
        if [_key(v) for v in x] != [_key(v) for v in y]:
            return False
    return True


def _key(v):
    return ("float", float(v).hex()) if isinstance(v, float) else v


# -- statistics ------------------------------------------------------------------------------
def test_metric_stats_known_values():
    x = np.concatenate([np.arange(1.0, 101.0), [np.nan, np.nan]])
    s = metric_stats(np.random.default_rng(0).permutation(x))
    assert s["n"] == 100 and s["n_nan"] == 2
    assert s["median"] == pytest.approx(50.5)
    assert s["mean"] == pytest.approx(50.5)
    # linear interpolation between order statistics: position q/100 * (n - 1)
    assert s["p10"] == pytest.approx(10.9)
    assert s["p90"] == pytest.approx(90.1)
    assert s["p99"] == pytest.approx(99.01)
    assert (s["min"], s["max"]) == (1.0, 100.0)


def test_metric_stats_empty():
    s = metric_stats([math.nan])
    assert s["n"] == 0 and s["n_nan"] == 1 and math.isnan(s["median"])


def test_summarize_ignores_failed_rows_and_other_scenarios():
    rows = [
        {"person": i, "scenario": "a", "status": "ok", "error": "", "m": float(i)}
        for i in range(10)
    ]
    rows += [
        {"person": i, "scenario": "b", "status": "ok", "error": "", "k": 2.0} for i in range(10)
    ]
    rows.append({"person": 10, "scenario": "a", "status": "error", "error": "boom", "m": 1e9})
    goals = [
        Goal("m", "max", "<=", 8.5),
        Goal("m", "median", ">=", 4.0),
        Goal("zz", "max", "<=", 1),
    ]
    s = summarize(rows_table(rows), goals)
    assert s["m"]["max"] == 9.0 and s["m"]["n"] == 10 and s["m"]["n_nan"] == 0
    assert s["k"]["n"] == 10 and s["k"]["n_nan"] == 0  # rows of scenario "a" do not count as NaN
    assert s["n_people"] == 11 and s["n_failed_people"] == 1
    assert [g["met"] for g in s["goals"]] == [False, True, None]
    assert s["goals"][1]["actual"] == pytest.approx(4.5)


def test_goal_validation_and_worst_ranking():
    with pytest.raises(ParameterError, match="Goal.op"):
        Goal("m", "max", "<", 1.0)
    goals = [Goal("m", "p10", ">=", 0.5)]
    rows = [
        {"person": 0, "scenario": "a", "status": "ok", "error": "", "m": 0.9},
        {"person": 1, "scenario": "a", "status": "ok", "error": "", "m": 0.1},
        {"person": 2, "scenario": "a", "status": "ok", "error": "", "m": 0.4},
        {"person": 3, "scenario": "a", "status": "error", "error": "x", "m": math.nan},
    ]
    assert person_badness(rows[1:2], goals) == (0, 1, pytest.approx(0.8))
    assert rank_worst(rows, goals, 5) == [1, 2, 3]  # goal misses first, then one failure
    assert rank_worst(rows, goals, 1) == [1, 3]


def test_synthetic_step_metrics_known_answer():
    # critically damped and very stiff: no overshoot; underdamped: overshoot near the formula
    t, x = step_response(1.0, 400.0, 2 * math.sqrt(400.0), 3.0, dt=1e-4)
    assert step_metrics(t, x)["overshoot_rel"] < 1e-3
    z = 0.2
    t, x = step_response(1.0, 400.0, 2 * z * 20.0, 3.0, dt=1e-4)
    expected = math.exp(-math.pi * z / math.sqrt(1 - z * z))
    assert step_metrics(t, x)["overshoot_rel"] == pytest.approx(expected, rel=0.02)


# -- the engine ------------------------------------------------------------------------------
def test_person_depends_on_seed_and_index_only(tmp_path):
    run_study("synthetic", 3, 5, tmp_path / "a", workers=0, **QUIET)
    run_study("synthetic", 6, 5, tmp_path / "b", workers=0, **QUIET)
    run_study("synthetic", 3, 6, tmp_path / "c", workers=0, **QUIET)
    ra, pa_ = _tables(tmp_path / "a")
    rb, pb = _tables(tmp_path / "b")
    _, pc = _tables(tmp_path / "c")
    assert same_table(pb.slice(0, 3), pa_) and same_table(rb.slice(0, 6), ra)
    assert pc.column("mass_kg").to_pylist() != pa_.column("mass_kg").to_pylist()


def test_failing_person_is_a_row_and_the_study_goes_on(tmp_path):
    s = run_study("synthetic", 6, 0, tmp_path, workers=0, config={"fail_people": [2]}, **QUIET)
    results, people = _tables(tmp_path)
    rows = results.to_pylist()
    assert len(rows) == 12 and people.num_rows == 6
    bad = [r for r in rows if r["person"] == 2]
    assert [r["status"] for r in bad] == ["ok", "error"]
    assert "synthetic failure of person 2" in bad[1]["error"]
    assert all(r["status"] == "ok" for r in rows if r["person"] != 2)
    assert s["n_failed_people"] == 1 and s["damping_ratio"]["n"] == 5


def test_processes_and_in_process_give_identical_files(tmp_path):
    run_study("synthetic", 10, 3, tmp_path / "serial", workers=0, **QUIET)
    run_study("synthetic", 10, 3, tmp_path / "pool", workers=2, **QUIET)
    for a, b in zip(_tables(tmp_path / "serial"), _tables(tmp_path / "pool"), strict=True):
        assert same_table(a, b)
    rows = pq.read_table(tmp_path / "pool" / "results.parquet").to_pylist()
    assert [(r["person"], r["scenario"]) for r in rows] == [
        (p, s) for p in range(10) for s in ("step", "analytic")
    ]


def test_dead_worker_process_is_replaced_and_its_person_rerun(tmp_path):
    cfg = {"die_people": [4], "die_marker": str(tmp_path / "marker")}
    run_study("synthetic", 8, 0, tmp_path / "ref", workers=0, **QUIET)
    run_study("synthetic", 8, 0, tmp_path / "died", workers=2, config=cfg, **QUIET)
    assert (tmp_path / "marker" / "died_4").exists()
    assert same_table(_tables(tmp_path / "ref")[0], _tables(tmp_path / "died")[0])


def test_existing_study_needs_resume_and_the_same_settings(tmp_path):
    run_study("synthetic", 2, 0, tmp_path, workers=0, **QUIET)
    with pytest.raises(StudyError, match="--resume"):
        run_study("synthetic", 2, 0, tmp_path, workers=0, **QUIET)
    with pytest.raises(StudyError, match="seed"):
        run_study("synthetic", 2, 1, tmp_path, workers=0, resume=True, **QUIET)
    with pytest.raises(ParameterError, match="n_people"):
        run_study("synthetic", 0, 0, tmp_path / "x", **QUIET)
    with pytest.raises(ParameterError, match="backend"):
        run_study("synthetic", 1, 0, tmp_path / "x", backend="slurm", **QUIET)


def test_resume_after_sigkill_gives_the_rows_of_an_uninterrupted_run(tmp_path):
    cfg_file = tmp_path / "cfg.toml"
    cfg_file.write_text("sleep_s = 0.1\n")
    out = tmp_path / "killed"
    cmd = [
        sys.executable,
        "-m",
        "wmm_assist.study",
        "synthetic",
        "--users",
        "24",
        "--seed",
        "2",
        "--out",
        str(out),
        "--workers",
        "2",
        "--config",
        str(cfg_file),
        "--no-progress",
    ]
    proc = subprocess.Popen(
        cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        parts = list((out / "parts").glob("person_*.parquet")) if (out / "parts").is_dir() else []
        if len(parts) >= 5 or proc.poll() is not None:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the study and its worker processes, mid-study
    proc.wait()
    n_done = len(list((out / "parts").glob("person_*.parquet")))
    assert 5 <= n_done < 24, proc.stderr.read().decode()
    done = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    run_study("synthetic", 24, 2, tmp_path / "ref", workers=0, config={"sleep_s": 0.1}, **QUIET)
    for a, b in zip(_tables(out), _tables(tmp_path / "ref"), strict=True):
        assert same_table(a, b)
    assert json.loads((out / "summary.json").read_text())["n_people"] == 24


def test_summary_and_report_files(tmp_path):
    s = run_study(
        "synthetic", 12, 0, tmp_path, workers=0, progress=False, config={"fail_people": [1]}
    )
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in ("overshoot_rel", "settling_time_s", "damping_ratio"):
        assert set(summary[key]) >= {"median", "p10", "p90", "p99", "min", "max", "n"}
    assert summary["n_people"] == 12 and summary["backend"] == "local"
    assert summary["seconds"] > 0 and summary["population"] == "evaluation"
    assert summary["overshoot_rel"]["max"] == pytest.approx(s["overshoot_rel"]["max"])
    page = (tmp_path / "report.html").read_text()
    assert page.count("data:image/png;base64,") >= 6  # every metric's distribution + worst people
    assert "src='http" not in page and 'src="http' not in page  # self-contained
    md = (tmp_path / "report.md").read_text()
    assert "Person 1" in md and "worst/person_0000001/step.parquet" in md
    assert (tmp_path / "worst" / "person_0000001" / "step.parquet").is_file()
    assert "![overshoot_rel](figures/overshoot_rel.png)" in md
    assert (tmp_path / "figures" / "overshoot_rel.png").stat().st_size > 1000


def test_an_infinite_value_reaches_the_summary_and_the_report(tmp_path):
    run_study("synthetic", 6, 0, tmp_path, workers=0, progress=False, config={"inf_people": [4]})
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["final_error"]["n_inf"] == 1 and summary["final_error"]["max"] is None
    assert summary["final_error"]["n"] == 6 and summary["overshoot_rel"]["n_inf"] == 0
    md = (tmp_path / "report.md").read_text()
    assert any(line.replace(" ", "").startswith("|metric|n|n_inf|") for line in md.splitlines())
    row = next(line for line in md.splitlines() if line.startswith("| final_error |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1:3] == ["6", "1"] and cells[-1] == "inf"  # n, n_inf, ..., max


def test_command_line_exit_codes(tmp_path, capsys):
    from wmm_assist.study.cli import main

    args = ["synthetic", "--users", "3", "--out", str(tmp_path / "s"), "--workers", "0",
            "--no-progress", "--worst", "0"]  # fmt: skip
    assert main(args) == 0
    assert main(args) == StudyError.exit_code  # the directory holds a study: --resume needed
    assert "--resume" in capsys.readouterr().err
    assert main([*args, "--resume"]) == 0
    assert main(["synthetic", "--users", "0", "--out", str(tmp_path / "t")]) == 2  # usage error


def test_metric_stats_counts_infinities_instead_of_dropping_them():
    """A step that never ended has an infinite target error: it must fail a max goal."""
    x = [0.01] * 198 + [math.inf, math.nan]
    s = metric_stats(x)
    assert s["n"] == 199 and s["n_inf"] == 1 and s["n_nan"] == 1
    assert s["max"] == math.inf and s["mean"] == math.inf
    assert s["median"] == pytest.approx(0.01) and s["p90"] == pytest.approx(0.01)
    assert s["p99"] == pytest.approx(0.01)  # position 0.99 * 198 = 196.02: both neighbours finite
    assert metric_stats([0.0] * 9 + [math.inf])["p95"] == math.inf  # touches the infinity
    assert math.isnan(metric_stats([-math.inf, math.inf])["mean"])
    goals = check_goals({"m": s}, [Goal("m", "max", "<=", 0.07)])
    assert goals[0]["met"] is False and goals[0]["actual"] == math.inf
    # finite-only inputs are unchanged
    y = np.random.default_rng(1).normal(size=57)
    t = metric_stats(y)
    assert t["n_inf"] == 0
    for key, q in (("p10", 10), ("p90", 90), ("p95", 95), ("p99", 99), ("median", 50)):
        assert t[key] == float(np.percentile(y, q))


def test_an_infinite_value_ranks_worst():
    """The person whose step never ended (target error inf) is the first one re-run."""
    goals = [Goal("m", "max", "<=", 0.07)]
    rows = [{"person": i, "scenario": "a", "status": "ok", "m": v}
            for i, v in enumerate([0.01, 0.5, math.inf, math.nan])]  # fmt: skip
    assert person_badness(rows[2:3], goals) == (0, 1, math.inf)
    assert person_badness(rows[3:4], goals) == (0, 0, 0.0)
    assert rank_worst(rows, goals, 5) == [2, 1]
