"""The ROS 2 backend's configuration: defaults, the TOML/YAML loader, errors naming key and value.

Needs no DDS: :mod:`wmm_assist.backends.ros2.config` imports no ``cyclonedds``.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from wmm_assist.backends.ros2.config import (
    QosConfig,
    Ros2Config,
    TopicsConfig,
    check_frame_id,
    check_topic_name,
    load_ros2_config,
    ros2_config_from_mapping,
)
from wmm_assist.core.errors import ConfigError, ParameterError


def test_defaults_are_the_common_drivers_topics():
    c = Ros2Config()
    assert c.domain_id == 0
    assert c.arm_joint_names == tuple(f"joint_{i}" for i in range(1, 8))
    t = c.topics
    assert (t.joint_states, t.arm_command) == (
        "/joint_states",
        "/forward_velocity_controller/commands",
    )
    assert (t.base_command, t.odometry, t.wrench) == ("/cmd_vel", "/odom", "/ft_sensor/wrench")
    assert (c.frames.odom, c.frames.base, c.frames.wrench) == ("odom", "base_link", "ft_sensor")
    # sensor readers best effort (match any publisher), command writers reliable (match any reader)
    for q in (c.qos.joint_states, c.qos.odometry, c.qos.wrench):
        assert q == QosConfig("best_effort", 1)
    for q in (c.qos.base_command, c.qos.arm_command):
        assert q == QosConfig("reliable", 1)


def test_config_module_does_not_import_cyclonedds():
    code = (
        "import sys; import wmm_assist.backends.ros2 as r; r.load_ros2_config(None); "
        "print('cyclonedds' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_toml_file_overrides_and_keeps_other_defaults(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text(
        "domain_id = 7\n"
        "wrench_negate = true\n"
        "[topics]\n"
        'wrench = "/netft/data"\n'
        "[frames]\n"
        'wrench = "netft_link"\n'
        "[qos.wrench]\n"
        'reliability = "reliable"\n'
        "depth = 5\n"
    )
    c = load_ros2_config(path)
    assert c.domain_id == 7 and c.wrench_negate
    assert c.topics.wrench == "/netft/data"
    assert c.topics.joint_states == "/joint_states"
    assert c.frames.wrench == "netft_link" and c.frames.base == "base_link"
    assert c.qos.wrench == QosConfig("reliable", 5)
    assert c.qos.odometry == QosConfig()


def test_yaml_and_ros2_table(tmp_path):
    path = tmp_path / "lab.yaml"
    path.write_text(
        "ros2:\n  topics:\n    odometry: /base/odom\n  arm_joint_names: [a, b, c, d, e, f, g]\n"
    )
    c = load_ros2_config(path)
    assert c.topics.odometry == "/base/odom"
    assert c.arm_joint_names == tuple("abcdefg")
    assert load_ros2_config(None) == Ros2Config()


@pytest.mark.parametrize(
    ("mapping", "key", "value", "allowed"),
    [
        (
            {"qos": {"wrench": {"reliability": "sometimes"}}},
            "qos.wrench.reliability",
            "sometimes",
            "'reliable'",
        ),
        ({"qos": {"odometry": {"depth": 0}}}, "qos.odometry.depth", 0, ">= 1"),
        ({"qos": {"odometry": {"depth": 5000}}}, "qos.odometry.depth", 5000, "[1, 1000]"),
        ({"domain_id": 300}, "domain_id", 300, "[0, 232]"),
        ({"domain_id": -1}, "domain_id", -1, "[0, 232]"),
        ({"topics": {"odometry": "odom"}}, "topics.odometry", "odom", "absolute"),
        ({"topics": {"odometry": "/odom/"}}, "topics.odometry", "/odom/", "tokens"),
        ({"topics": {"odometry": "/2odom"}}, "topics.odometry", "/2odom", "tokens"),
        ({"topics": {"wrench": "/odom"}}, "topics.wrench", "/odom", "odometry"),
        ({"frames": {"base": "/base_link"}}, "frames.base", "/base_link", "frame id"),
        ({"arm_joint_names": ["j"] * 7}, "arm_joint_names", ("j",) * 7, "7 distinct"),
        ({"arm_joint_names": ["a", "b"]}, "arm_joint_names", ("a", "b"), "7 distinct"),
        ({"topics": {"cmd": "/x"}}, "topics.cmd", "/x", "base_command"),
        ({"wrench_negate": "yes"}, "wrench_negate", "yes", "true or false"),
    ],
)
def test_errors_name_key_value_and_allowed(mapping, key, value, allowed):
    with pytest.raises(ConfigError) as info:
        ros2_config_from_mapping(mapping)
    err = info.value
    assert err.name == key
    assert err.value == value
    assert allowed in err.allowed
    assert key in str(err)


def test_direct_construction_is_validated():
    with pytest.raises(ParameterError, match="reliability"):
        QosConfig("sometimes", 1)
    with pytest.raises(ParameterError, match="joint_states"):
        TopicsConfig(joint_states="/a b")
    with pytest.raises(ParameterError, match="domain_id"):
        Ros2Config(domain_id=True)


def test_name_checks():
    for ok in ("/joint_states", "/a/b_c/D9", "/_x"):
        assert check_topic_name("t", ok) == ok
    for bad in ("", "/", "//a", "/a//b", "~/a", "/a-b", "a", "/a/", 3):
        with pytest.raises(ParameterError):
            check_topic_name("t", bad)
    assert check_frame_id("f", "robot/base_link") == "robot/base_link"
    for bad in ("", "/odom", "a b"):
        with pytest.raises(ParameterError):
            check_frame_id("f", bad)
