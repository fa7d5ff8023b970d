"""The WMM over ROS 2, without a ROS installation: DDS through Eclipse Cyclone DDS (``cyclonedds``
on PyPI, the optional extra ``wmm-assist[ros2]``), with ROS 2's topic and type names and CDR.

- :mod:`.config`: topics, frames, joint names, QoS (:class:`Ros2Config`, :func:`load_ros2_config`;
  needs no DDS);
- :mod:`.messages`: the message types; :mod:`.convert`: messages <-> arrays;
- :mod:`.transport`: the participant, writers, readers, the loopback-only configuration;
- :mod:`.robot`: :class:`Ros2Robot`, a real (or served) WMM behind the Robot protocol;
- :mod:`.serve`: :func:`serve_sim`, the MuJoCo simulator served as a ROS 2 robot.

Everything but :mod:`.config` imports ``cyclonedds``; the names below load it on first use.
"""

from __future__ import annotations

from importlib import import_module

from .config import (
    FramesConfig,
    QosConfig,
    QosTable,
    Ros2Config,
    TopicsConfig,
    load_ros2_config,
    ros2_config_from_mapping,
)

_LAZY = {
    "Node": ".transport",
    "loopback_config": ".transport",
    "encode": ".transport",
    "decode": ".transport",
    "Ros2Robot": ".robot",
    "StateUnavailable": ".robot",
    "serve_sim": ".serve",
    "ServeConfig": ".serve",
    "ServeStats": ".serve",
    "people_hook": ".serve",
}

__all__ = [
    "FramesConfig",
    "QosConfig",
    "QosTable",
    "Ros2Config",
    "TopicsConfig",
    "load_ros2_config",
    "ros2_config_from_mapping",
    *_LAZY,
]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(module, __name__), name)
