"""The simulated lab's MuJoCo scene: the WMM (from the robot spec), a floor, payloads and the
co-manipulation object.

The object for co-manipulation is a rigid box bar of given mass and length, fastened to the
robot's horizontal attachment at one end (it continues the tool z axis) with a site
``object_far_end`` where the co-carrier holds it. Payloads hang at the ``payload`` body of the
tool; their mass can be changed while the simulation runs (:meth:`Scene.set_payload`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import mujoco
import numpy as np

from ..core.errors import ParameterError
from ..core.validation import in_range, nonnegative
from ..robot.mjcf import _fmt, robot_mjcf_tree, to_xml
from ..robot.spec import END_EFFECTORS, RobotSpec


@dataclass(frozen=True)
class ObjectConfig:
    """The carried object: a box bar (kg, m)."""

    mass: float = 1.0
    length: float = 1.0
    width: float = 0.30
    height: float = 0.05

    def __post_init__(self):
        in_range("object.mass", self.mass, 0.0, 30.0, low_open=True)
        in_range("object.length", self.length, 0.2, 3.0)
        in_range("object.width", self.width, 0.01, 1.0)
        in_range("object.height", self.height, 0.005, 0.5)


@dataclass(frozen=True)
class SceneConfig:
    """What the scene contains: the end-effector, the physics step, the object (or none)."""

    end_effector: str = "walker"
    timestep: float = 0.001
    carried_object: ObjectConfig | None = None
    spec: RobotSpec = field(default_factory=RobotSpec)

    def __post_init__(self):
        if self.end_effector not in END_EFFECTORS:
            raise ParameterError("end_effector", self.end_effector, f"one of {list(END_EFFECTORS)}")
        in_range("timestep", self.timestep, 1e-4, 0.005)
        if self.carried_object is not None and self.end_effector != "attachment":
            raise ParameterError(
                "carried_object", self.carried_object, "None unless end_effector = 'attachment'"
            )


def scene_mjcf(config: SceneConfig) -> str:
    """The scene's MJCF text."""
    root = robot_mjcf_tree(config.spec, config.end_effector, timestep=config.timestep)
    root.set("model", f"wmm_lab_{config.end_effector}")
    vis = ET.Element("visual")
    ET.SubElement(vis, "headlight", diffuse="0.6 0.6 0.6", ambient="0.3 0.3 0.3")
    root.insert(2, vis)
    asset = ET.Element("asset")
    ET.SubElement(
        asset, "texture", name="grid", type="2d", builtin="checker", width="512", height="512",
        rgb1="0.85 0.85 0.85", rgb2="0.75 0.75 0.75",
    )  # fmt: skip
    ET.SubElement(asset, "material", name="grid", texture="grid", texrepeat="8 8")
    root.insert(3, asset)
    world = root.find("worldbody")
    ET.SubElement(world, "light", pos="0 0 4", dir="0 0 -1", diffuse="0.7 0.7 0.7")
    floor = ET.Element("geom", name="floor", type="plane", size="20 20 0.1", material="grid")
    world.insert(0, floor)
    if config.carried_object is not None:
        _add_object(root, config)
    return to_xml(root)


def _add_object(root: ET.Element, config: SceneConfig) -> None:
    obj = config.carried_object
    tool = root.find(".//body[@name='tool']")
    grip = config.spec.attachment.length
    body = ET.SubElement(tool, "body", name="object", pos=_fmt((0, 0, grip)))
    half = obj.length / 2
    # bar along tool z (forward), flat in the horizontal plane: tool x is world y, tool y is up
    ET.SubElement(
        body, "inertial", pos=_fmt((0, 0, half)), mass=f"{obj.mass}",
        diaginertia=_fmt(_box(obj.mass, obj.width, obj.height, obj.length)),
    )  # fmt: skip
    ET.SubElement(
        body, "geom", type="box", size=_fmt((obj.width / 2, obj.height / 2, half)),
        pos=_fmt((0, 0, half)), rgba="0.65 0.45 0.25 1",
    )  # fmt: skip
    ET.SubElement(body, "site", name="object_far_end", pos=_fmt((0, 0, obj.length)), size="0.02")


def _box(m, x, y, z):
    return (m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12)


class Scene:
    """A compiled scene: the MuJoCo model and data, and named ids."""

    def __init__(self, config: SceneConfig | None = None):
        self.config = config or SceneConfig()
        self.xml = scene_mjcf(self.config)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.site = {m.site(i).name: i for i in range(m.nsite)}
        self.body = {m.body(i).name: i for i in range(m.nbody)}
        self.arm_qpos = np.array([m.joint(f"joint_{i}").qposadr[0] for i in range(1, 8)])
        self.arm_dof = np.array([m.joint(f"joint_{i}").dofadr[0] for i in range(1, 8)])
        self.sensor_adr = (
            m.sensor("ft_force").adr[0],
            m.sensor("ft_torque").adr[0],
        )

    def set_payload(self, mass: float) -> None:
        """Hang a payload of ``mass`` kg at the tool (0 removes it)."""
        nonnegative("payload_mass", mass)
        self.model.body_mass[self.body["payload"]] = max(mass, 1e-6)
        self.model.geom_rgba[self.model.geom("payload_geom").id, 3] = 1.0 if mass > 0 else 0.0

    @property
    def payload_mass(self) -> float:
        m = float(self.model.body_mass[self.body["payload"]])
        return 0.0 if m <= 1e-6 else m

    def tool_side_mass(self) -> float:
        """Mass below the sensor (end-effector, payload and object), kg."""
        m = self.model
        root = self.body["tool"]
        total = 0.0
        for b in range(m.nbody):
            p = b
            while p > 0 and p != root:
                p = m.body_parentid[p]
            if p == root:
                total += float(m.body_mass[b])
        return total
