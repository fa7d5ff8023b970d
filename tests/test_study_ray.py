"""The Ray backend: a local Ray cluster of two workers started by the test gives the same
results.parquet and people.parquet as the local process backend."""

from __future__ import annotations

import pyarrow.parquet as pq
import pytest

from wmm_assist.study import run_study

ray = pytest.importorskip("ray")

from test_study_engine import same_table  # noqa: E402


@pytest.fixture(scope="module")
def ray_cluster():
    from wmm_assist.study.backends import ray_init_local

    ray_init_local(num_cpus=2)  # loopback only, no dashboard
    yield ray
    ray.shutdown()


def test_ray_and_local_processes_give_identical_files(tmp_path, ray_cluster):
    cfg = {"fail_people": [3]}
    run_study(
        "synthetic", 12, 4, tmp_path / "local", workers=0, config=cfg, progress=False, report=False
    )
    s = run_study(
        "synthetic",
        12,
        4,
        tmp_path / "ray",
        backend="ray",
        config=cfg,
        progress=False,
        report=False,
    )
    assert s["backend"] == "ray" and s["n_failed_people"] == 1
    assert ray_cluster.cluster_resources()["CPU"] == 2
    for name in ("results.parquet", "people.parquet"):
        a = pq.read_table(tmp_path / "local" / name)
        b = pq.read_table(tmp_path / "ray" / name)
        assert same_table(a, b), name


def test_ray_retries_a_dead_worker(tmp_path, ray_cluster):
    cfg = {"die_people": [2], "die_marker": str(tmp_path / "marker")}
    run_study("synthetic", 5, 0, tmp_path / "ref", workers=0, progress=False, report=False)
    run_study(
        "synthetic", 5, 0, tmp_path / "ray", backend="ray", config=cfg, progress=False, report=False
    )
    assert (tmp_path / "marker" / "died_2").exists()  # the first attempt died; Ray retried it
    a = pq.read_table(tmp_path / "ref" / "results.parquet")
    b = pq.read_table(tmp_path / "ray" / "results.parquet")
    assert same_table(a, b)


@pytest.mark.slow
def test_walker_study_identical_on_ray_and_local(tmp_path, ray_cluster):
    from test_study_skills import QUICK_WALKER

    opts = {"config": QUICK_WALKER, "progress": False, "report": False}
    run_study("walker", 2, 0, tmp_path / "local", workers=2, **opts)
    run_study("walker", 2, 0, tmp_path / "ray", backend="ray", **opts)
    for name in ("results.parquet", "people.parquet"):
        a = pq.read_table(tmp_path / "local" / name)
        b = pq.read_table(tmp_path / "ray" / name)
        assert same_table(a, b), name
