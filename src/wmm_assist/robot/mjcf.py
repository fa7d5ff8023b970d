"""Generate the MJCF of the WMM from :mod:`wmm_assist.robot.spec` (geometry from primitives).

One generator serves both the controller's kinematic model and the simulated lab: the simulator
(:mod:`wmm_assist.sim.scene`) adds a floor, payloads and objects to the tree returned here.

Bodies: ``base`` (joints ``base_x``, ``base_y`` slide in the world, ``base_yaw`` hinge about z),
``gen3_base_link``, the seven Gen3 links, ``end_effector_link`` (the flange), ``ft_adapter``
(adapter plate + Axia80 housing), ``tool`` (the end-effector, child of the sensor). Sites:
``flange``, ``ft_sensor`` (sensor frame, on the tool side), ``tool`` (tool centre point),
``handle_left`` / ``handle_right`` (walker only), ``payload_hook``.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from ..core.errors import ParameterError
from .spec import (
    END_EFFECTORS,
    FLANGE_ROLL,
    FLANGE_XYZ,
    GEN3_BASE_LINK,
    GEN3_JOINTS,
    GEN3_LINKS,
    Inertial,
    RobotSpec,
)

# Servo gains of the simulated joint controllers (OURS): position loop on an integrated velocity
# reference, torque clamped at the joint torque limit. Armature models the reflected rotor
# inertia of the harmonic drives (not in any source; chosen for a stable 1 ms step).
ARM_KP = (2000.0, 2000.0, 2000.0, 2000.0, 500.0, 500.0, 500.0)
ARM_KV = (100.0, 100.0, 100.0, 100.0, 30.0, 30.0, 30.0)
ARM_ARMATURE = (0.1, 0.1, 0.1, 0.1, 0.03, 0.03, 0.03)
BASE_KV = (20000.0, 20000.0, 5000.0)  # N/(m/s), N/(m/s), Nm/(rad/s)
BASE_FORCE = (2000.0, 2000.0, 500.0)


def _fmt(values) -> str:
    return " ".join(f"{float(v):.12g}" for v in values)


def _quat_x(angle: float) -> str:
    return _fmt((math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0))


def _inertial(parent: ET.Element, inertial: Inertial) -> None:
    ET.SubElement(
        parent,
        "inertial",
        pos=_fmt(inertial.com),
        mass=f"{inertial.mass:.12g}",
        fullinertia=_fmt(inertial.inertia),
    )


def _capsule(parent: ET.Element, a, b, radius: float, rgba: str = "0.75 0.75 0.78 1") -> None:
    length = math.dist(a, b)
    if length < 1e-6:
        ET.SubElement(parent, "geom", type="sphere", size=f"{radius}", pos=_fmt(a), rgba=rgba)
    else:
        ET.SubElement(
            parent, "geom", type="capsule", size=f"{radius}", fromto=_fmt((*a, *b)), rgba=rgba
        )


def robot_mjcf_tree(
    spec: RobotSpec | None = None, end_effector: str = "walker", *, timestep: float = 0.001
) -> ET.Element:
    """Return the ``<mujoco>`` element of the WMM with the chosen end-effector.

    ``end_effector`` is ``"walker"`` (handle bar with two handles) or ``"attachment"`` (horizontal
    attachment for objects).
    """
    spec = spec or RobotSpec()
    if end_effector not in END_EFFECTORS:
        raise ParameterError("end_effector", end_effector, f"one of {list(END_EFFECTORS)}")
    if not (0.0 < timestep <= 0.01):
        raise ParameterError("timestep", timestep, "a number in (0, 0.01] s")
    root = ET.Element("mujoco", model=f"wmm_{end_effector}")
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    ET.SubElement(root, "option", timestep=f"{timestep}", integrator="implicitfast")
    default = ET.SubElement(root, "default")
    # The robot's geoms never collide: the paper's model is kinematic at the base (no slip) and the
    # people are force models. Objects added by the scene may enable contacts for themselves.
    ET.SubElement(default, "geom", contype="0", conaffinity="0", density="0")
    world = ET.SubElement(root, "worldbody")

    b = spec.base
    base = ET.SubElement(world, "body", name="base", pos="0 0 0")
    ET.SubElement(base, "joint", name="base_x", type="slide", axis="1 0 0", damping="0")
    ET.SubElement(base, "joint", name="base_y", type="slide", axis="0 1 0", damping="0")
    ET.SubElement(base, "joint", name="base_yaw", type="hinge", axis="0 0 1", damping="0")
    L, W, H = b.chassis_size
    zc = b.chassis_bottom + H / 2
    ET.SubElement(
        base,
        "inertial",
        pos=_fmt((0, 0, zc)),
        mass=f"{b.chassis_mass + 4 * b.wheel_mass}",
        diaginertia=_fmt(_box_inertia(b.chassis_mass + 4 * b.wheel_mass, L, W, H)),
    )
    ET.SubElement(
        base, "geom", name="chassis", type="box", size=_fmt((L / 2, W / 2, H / 2)),
        pos=_fmt((0, 0, zc)), rgba="0.25 0.3 0.4 1",
    )  # fmt: skip
    r = b.wheel_radius
    for name, sx, sy in (("FL", 1, 1), ("FR", 1, -1), ("RL", -1, 1), ("RR", -1, -1)):
        x, y = sx * b.half_wheelbase, sy * b.half_track
        ET.SubElement(
            base, "geom", name=f"wheel_{name}", type="cylinder", size=_fmt((r, b.wheel_width / 2)),
            pos=_fmt((x, y, r)), quat=_quat_x(math.pi / 2), rgba="0.1 0.1 0.1 1",
        )  # fmt: skip
    ET.SubElement(base, "site", name="base_frame", pos="0 0 0", size="0.01")

    parent = ET.SubElement(base, "body", name="gen3_base_link", pos=_fmt(spec.mount_xyz))
    _inertial(parent, GEN3_BASE_LINK)
    _capsule(parent, (0, 0, 0.02), (0, 0, 0.15), 0.045)
    for i, joint in enumerate(GEN3_JOINTS):
        body = ET.SubElement(parent, "body", name=joint.child, pos=_fmt(joint.xyz))
        body.set("quat", _quat_x(joint.roll))
        attrs = {"name": joint.name, "type": "hinge", "axis": "0 0 1"}
        attrs["armature"] = f"{ARM_ARMATURE[i]}"
        if joint.lower is not None:
            attrs["range"] = _fmt((joint.lower, joint.upper))
        ET.SubElement(body, "joint", **attrs)
        _inertial(body, GEN3_LINKS[joint.child])
        nxt = GEN3_JOINTS[i + 1].xyz if i + 1 < len(GEN3_JOINTS) else FLANGE_XYZ
        _capsule(body, (0, 0, 0), nxt, 0.04 if i < 4 else 0.035)
        parent = body
    flange = ET.SubElement(parent, "body", name="end_effector_link", pos=_fmt(FLANGE_XYZ))
    flange.set("quat", _quat_x(FLANGE_ROLL))
    ET.SubElement(flange, "site", name="flange", size="0.01")

    s = spec.sensor
    adapter = ET.SubElement(flange, "body", name="ft_adapter")
    m_ft = s.adapter_mass + s.mass
    ET.SubElement(
        adapter, "inertial", pos=_fmt((0, 0, s.tool_face / 2)), mass=f"{m_ft}",
        diaginertia=_fmt(_cylinder_inertia(m_ft, s.radius, s.tool_face)),
    )  # fmt: skip
    ET.SubElement(
        adapter, "geom", type="cylinder", size=_fmt((s.radius, s.tool_face / 2)),
        pos=_fmt((0, 0, s.tool_face / 2)), rgba="0.6 0.6 0.62 1",
    )  # fmt: skip
    tool = ET.SubElement(adapter, "body", name="tool", pos=_fmt((0, 0, s.tool_face)))
    ET.SubElement(tool, "site", name="ft_sensor", size="0.012", rgba="1 0.5 0 1")
    if end_effector == "walker":
        _walker_tool(tool, spec)
    else:
        _attachment_tool(tool, spec)
    payload = ET.SubElement(
        tool, "body", name="payload", pos=_fmt(_payload_pos(spec, end_effector))
    )
    # payload mass is set at run time (model.body_mass); a tiny placeholder keeps the body valid
    ET.SubElement(payload, "inertial", pos="0 0 0", mass="1e-6", diaginertia="1e-9 1e-9 1e-9")
    ET.SubElement(
        payload,
        "geom",
        name="payload_geom",
        type="box",
        size="0.04 0.04 0.04",
        rgba="0.8 0.2 0.2 0",
    )

    act = ET.SubElement(root, "actuator")
    for j, kv, f in zip(("base_x", "base_y", "base_yaw"), BASE_KV, BASE_FORCE, strict=True):
        ET.SubElement(
            act, "velocity", name=f"act_{j}", joint=j, kv=f"{kv}", forcerange=_fmt((-f, f))
        )
    for i, joint in enumerate(GEN3_JOINTS):
        lim = spec.torque_limits[i]
        ET.SubElement(
            act, "position", name=f"act_{joint.name}", joint=joint.name, kp=f"{ARM_KP[i]}",
            kv=f"{ARM_KV[i]}", forcerange=_fmt((-lim, lim)),
        )  # fmt: skip
    sens = ET.SubElement(root, "sensor")
    ET.SubElement(sens, "force", name="ft_force", site="ft_sensor")
    ET.SubElement(sens, "torque", name="ft_torque", site="ft_sensor")
    return root


def _walker_tool(tool: ET.Element, spec: RobotSpec) -> None:
    w = spec.walker
    z = w.standoff
    half = w.bar_length / 2
    ET.SubElement(
        tool, "inertial", pos=_fmt((0, 0, z)), mass=f"{w.mass}",
        diaginertia=_fmt((w.mass * w.bar_length**2 / 12, 1e-4, w.mass * w.bar_length**2 / 12)),
    )  # fmt: skip
    _capsule(tool, (0, 0, 0), (0, 0, z), 0.02, "0.3 0.3 0.3 1")
    _capsule(tool, (0, -half, z), (0, half, z), w.bar_radius, "0.3 0.3 0.3 1")
    for name, sy in (("handle_left", -1), ("handle_right", 1)):
        # tool y points to world -y in the walker pose (flange down, see presets), so "left" is -y
        y = sy * (half - w.handle_length / 2)
        ET.SubElement(
            tool, "geom", type="capsule", size="0.02", rgba="0.9 0.6 0.1 1",
            fromto=_fmt((0, y - sy * w.handle_length / 2, z, 0, y + sy * w.handle_length / 2, z)),
        )  # fmt: skip
        ET.SubElement(tool, "site", name=name, pos=_fmt((0, y, z)), size="0.015")
    ET.SubElement(tool, "site", name="tool", pos=_fmt((0, 0, z)), size="0.015")


def _attachment_tool(tool: ET.Element, spec: RobotSpec) -> None:
    a = spec.attachment
    sx, sy, sz = a.plate_size
    ET.SubElement(
        tool, "inertial", pos=_fmt((0, 0, a.length / 2)), mass=f"{a.mass}",
        diaginertia=_fmt(_box_inertia(a.mass, sx, sy, a.length)),
    )  # fmt: skip
    ET.SubElement(
        tool, "geom", type="box", size=_fmt((sx / 2, sy / 2, sz / 2)), pos=_fmt((0, 0, sz / 2)),
        rgba="0.3 0.3 0.3 1",
    )  # fmt: skip
    _capsule(tool, (0, 0, sz), (0, 0, a.length), 0.015, "0.3 0.3 0.3 1")
    ET.SubElement(tool, "site", name="tool", pos=_fmt((0, 0, a.length)), size="0.015")


def _payload_pos(spec: RobotSpec, end_effector: str) -> tuple[float, float, float]:
    if end_effector == "walker":
        return (0.0, 0.0, spec.walker.standoff + 0.05)
    return (0.0, 0.0, spec.attachment.length + 0.05)


def _box_inertia(m: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    return (m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12)


def _cylinder_inertia(m: float, r: float, h: float) -> tuple[float, float, float]:
    i = m * (3 * r * r + h * h) / 12
    return (i, i, m * r * r / 2)


def to_xml(root: ET.Element) -> str:
    """Serialise an MJCF tree (indented)."""
    ET.indent(root)
    return ET.tostring(root, encoding="unicode")


def robot_mjcf(spec: RobotSpec | None = None, end_effector: str = "walker") -> str:
    """The robot's MJCF as a string (see :func:`robot_mjcf_tree`)."""
    return to_xml(robot_mjcf_tree(spec, end_effector))
