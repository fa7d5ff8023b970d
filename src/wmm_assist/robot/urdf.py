"""URDF of the WMM from the same spec as the MJCF (for ROS users and for cross-checks).

The planar base is written as two prismatic joints and one revolute joint (``base_x``,
``base_y``, ``base_yaw``) so that q has the same layout as in MuJoCo. Inertials only, plus simple
collision-free visuals; no meshes.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from .mjcf import _box_inertia, _cylinder_inertia, _fmt
from .spec import (
    FLANGE_ROLL,
    FLANGE_XYZ,
    GEN3_BASE_LINK,
    GEN3_JOINTS,
    GEN3_LINKS,
    Inertial,
    RobotSpec,
)


def _link(root: ET.Element, name: str, inertial: Inertial | None = None) -> None:
    link = ET.SubElement(root, "link", name=name)
    if inertial is not None and inertial.mass > 0:
        ine = ET.SubElement(link, "inertial")
        ET.SubElement(ine, "origin", xyz=_fmt(inertial.com), rpy="0 0 0")
        ET.SubElement(ine, "mass", value=f"{inertial.mass:.12g}")
        ixx, iyy, izz, ixy, ixz, iyz = inertial.inertia
        ET.SubElement(
            ine, "inertia", ixx=f"{ixx:.12g}", ixy=f"{ixy:.12g}", ixz=f"{ixz:.12g}",
            iyy=f"{iyy:.12g}", iyz=f"{iyz:.12g}", izz=f"{izz:.12g}",
        )  # fmt: skip


def _joint(root, name, jtype, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=None, limit=None):
    j = ET.SubElement(root, "joint", name=name, type=jtype)
    ET.SubElement(j, "parent", link=parent)
    ET.SubElement(j, "child", link=child)
    ET.SubElement(j, "origin", xyz=_fmt(xyz), rpy=_fmt(rpy))
    if axis is not None:
        ET.SubElement(j, "axis", xyz=_fmt(axis))
    if limit is not None:
        ET.SubElement(j, "limit", **{k: f"{v:.12g}" for k, v in limit.items()})


def robot_urdf(spec: RobotSpec | None = None, end_effector: str = "walker") -> str:
    """The WMM as URDF text. Tool masses match :func:`wmm_assist.robot.mjcf.robot_mjcf_tree`."""
    spec = spec or RobotSpec()
    b = spec.base
    root = ET.Element("robot", name=f"wmm_{end_effector}")
    _link(root, "world")
    _link(root, "base_x_link")
    _link(root, "base_y_link")
    L, W, H = b.chassis_size
    m_base = b.chassis_mass + 4 * b.wheel_mass
    zc = b.chassis_bottom + H / 2
    ixx, iyy, izz = _box_inertia(m_base, L, W, H)
    _link(root, "base", Inertial(m_base, (0, 0, zc), (ixx, iyy, izz, 0, 0, 0)))
    big = {"lower": -1e3, "upper": 1e3, "effort": 2000, "velocity": 2}
    _joint(root, "base_x", "prismatic", "world", "base_x_link", axis=(1, 0, 0), limit=big)
    _joint(root, "base_y", "prismatic", "base_x_link", "base_y_link", axis=(0, 1, 0), limit=big)
    _joint(root, "base_yaw", "continuous", "base_y_link", "base", axis=(0, 0, 1))
    _link(root, "gen3_base_link", GEN3_BASE_LINK)
    _joint(root, "arm_mount", "fixed", "base", "gen3_base_link", xyz=spec.mount_xyz)
    parent = "gen3_base_link"
    for jnt in GEN3_JOINTS:
        _link(root, jnt.child, GEN3_LINKS[jnt.child])
        lim = {"effort": jnt.torque, "velocity": jnt.velocity}
        if jnt.lower is not None:
            lim.update(lower=jnt.lower, upper=jnt.upper)
        jtype = "continuous" if jnt.lower is None else "revolute"
        _joint(root, jnt.name, jtype, parent, jnt.child, jnt.xyz, (jnt.roll, 0, 0), (0, 0, 1), lim)
        parent = jnt.child
    _link(root, "end_effector_link")
    _joint(
        root, "end_effector", "fixed", parent, "end_effector_link", FLANGE_XYZ, (FLANGE_ROLL, 0, 0)
    )
    s = spec.sensor
    m_ft = s.adapter_mass + s.mass
    i = _cylinder_inertia(m_ft, s.radius, s.tool_face)
    _link(root, "ft_adapter", Inertial(m_ft, (0, 0, s.tool_face / 2), (*i, 0, 0, 0)))
    _joint(root, "ft_mount", "fixed", "end_effector_link", "ft_adapter")
    if end_effector == "walker":
        w = spec.walker
        it = (w.mass * w.bar_length**2 / 12, 1e-4, w.mass * w.bar_length**2 / 12, 0, 0, 0)
        tool, tcp = Inertial(w.mass, (0, 0, w.standoff), it), (0, 0, w.standoff)
    else:
        a = spec.attachment
        it = (*_box_inertia(a.mass, a.plate_size[0], a.plate_size[1], a.length), 0, 0, 0)
        tool, tcp = Inertial(a.mass, (0, 0, a.length / 2), it), (0, 0, a.length)
    _link(root, "tool_link", tool)
    _joint(root, "ft_sensor_joint", "fixed", "ft_adapter", "tool_link", xyz=(0, 0, s.tool_face))
    _link(root, "tool")
    _joint(root, "tcp", "fixed", "tool_link", "tool", xyz=tcp)
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode")
