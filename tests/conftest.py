"""Fixtures shared by the DDS tests (loopback only) and the ROS 2 command tests."""

from __future__ import annotations

import itertools
import random

import pytest

# DDS domain ids 1..232 (0, ROS's default, is left alone), from a random start, never reused in
# a test run: one sequence for every test file, so two tests never share a domain
_start = random.SystemRandom().randrange(1, 233)
_DOMAINS = (1 + (_start + i) % 232 for i in itertools.count())


@pytest.fixture
def domain_id() -> int:
    """A DDS domain id no other test of this run uses."""
    return next(_DOMAINS)


@pytest.fixture
def domain(domain_id, tmp_path, monkeypatch):
    """A fresh domain id; CYCLONEDDS_URI (for anything this process starts) loopback-only."""
    from wmm_assist.backends.ros2.transport import loopback_config

    path = tmp_path / "cyclonedds.xml"
    path.write_text(loopback_config())
    monkeypatch.setenv("CYCLONEDDS_URI", path.as_uri())
    return domain_id


@pytest.fixture(scope="module")
def learned_gait_file(tmp_path_factory):
    """The walker-dmp experiment's learned gait (its learning phase, Algorithm 1), saved."""
    from wmm_assist.experiments.walker_dmp.config import DmpConfig
    from wmm_assist.experiments.walker_dmp.run import learn
    from wmm_assist.experiments.walker_lab import WalkerLab

    _, model = learn(DmpConfig(), WalkerLab())
    path = tmp_path_factory.mktemp("gait") / "gait.npz"
    model.save(path)
    return path
