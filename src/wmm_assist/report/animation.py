"""Moving pictures of the experiments: one animated GIF per experiment, made from its recording.

Two ways, chosen per machine:

- ``"mujoco"``: MuJoCo's offscreen renderer draws the lab scene (base, arm, walker handles or
  the carried object) posed from the recorded base pose and joint angles, with the person as a
  capsule and the handle force as an arrow. It needs a GL backend; :func:`gl_backend` probes
  ``MUJOCO_GL=egl`` then ``osmesa`` in a subprocess (a broken driver cannot crash the report),
  and the frames are rendered in one subprocess for all experiments.
- ``"matplotlib"``: a top-down drawing of the same quantities written with Pillow, which needs
  only the Python dependencies (the fallback).

Positions come from the recordings (``base_x, base_y, base_yaw``, ``joint_1..7``, the tool
position); the walker user's body is ``user_gap`` behind the handles along the walking
direction (+x); the co-carrier holds the object's far end (forward kinematics of the scene).
Frames are subsampled to ``FPS`` frames per simulated second (at most ``MAX_FRAMES``) so each
file stays well under 2 MB and the whole set takes seconds.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.constants import GRAVITY

FPS = 1.5  # frames per simulated second
MAX_FRAMES = 36
PLAYBACK_FPS = 6.0  # the GIF plays at 4x real time
WIDTH, HEIGHT = 360, 240
FORCE_SCALE = 0.02  # m of arrow per N


@dataclass(frozen=True)
class Spec:
    """Which recording of an experiment to animate and how to read it."""

    series: str  # name in ExperimentResult.series
    scene: str  # "walker" or "attachment"
    person: str  # "walker_user", "cocarrier" or "none"
    object_mass: float = 0.0  # kg, the carried object (0: none)
    title: str = ""


SPECS: dict[str, Spec] = {
    "walker-coupling": Spec("proposed", "walker", "walker_user", title="proposed VAC, leaning"),
    "walker-dmp": Spec("personalise_dmp", "walker", "walker_user", title="cooperative DMP"),
    "walker-emergency": Spec(
        "emergency", "walker", "walker_user", title="stumble, walk on, let go"
    ),  # fmt: skip
    "capability": Spec(
        "hold_initial", "attachment", "none", title="initial configuration: 1 kg, then 3 kg"
    ),  # fmt: skip
    "comanip": Spec(
        "reproduction_5kg",
        "attachment",
        "cocarrier",
        5.0,
        title="reproduction with the co-carrier, 5 kg",
    ),  # fmt: skip
}


# -- frames: what to draw (no GL) ------------------------------------------------------------
def frame_indices(t: np.ndarray, fps: float = FPS, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Row indices of the frames: every ``1/fps`` s of ``t``, at most ``max_frames``, increasing."""
    t = np.asarray(t, dtype=float)
    n = int(min(max_frames, max(2, np.floor((t[-1] - t[0]) * fps) + 1)))
    times = np.linspace(t[0], t[-1], n)
    idx = np.searchsorted(t, times).clip(0, len(t) - 1)
    return np.unique(idx)


def _col(rec, name: str, default: float = 0.0) -> np.ndarray:
    return np.asarray(rec[name], dtype=float) if name in rec else np.full(len(rec), default)


def frames(rec, spec: Spec) -> dict[str, np.ndarray]:
    """The poses and forces at the animation's frames, world frame (m, rad, N).

    Keys: ``t`` (F,), ``qpos`` (F, 10), ``tool`` (F, 3), ``person`` (F, 3) (NaN when there is
    none), ``force_at`` (F, 3), ``force`` (F, 3).
    """
    from ..sim.scene import ObjectConfig, Scene, SceneConfig

    idx = frame_indices(rec["t"])
    q = np.column_stack(
        [_col(rec, "base_x"), _col(rec, "base_y"), _col(rec, "base_yaw")]
        + [_col(rec, f"joint_{i}") for i in range(1, 8)]
    )[idx]
    obj = ObjectConfig(mass=spec.object_mass) if spec.object_mass > 0 else None
    scene = Scene(SceneConfig(end_effector=spec.scene, carried_object=obj))
    m, d = scene.model, scene.data
    import mujoco

    tool_site = scene.site.get("tool", scene.site.get("handle_centre"))
    far = scene.site.get("object_far_end")
    tool = np.zeros((len(idx), 3))
    far_end = np.full((len(idx), 3), np.nan)
    for k, row in enumerate(q):
        d.qpos[:10] = row
        mujoco.mj_kinematics(m, d)
        tool[k] = d.site_xpos[tool_site] if tool_site is not None else np.nan
        if far is not None:
            far_end[k] = d.site_xpos[far]
    if all(f"tool_{a}" in rec for a in "xyz"):  # the recording's own tool position wins
        tool = np.column_stack([_col(rec, f"tool_{a}")[idx] for a in "xyz"])
    person = np.full((len(idx), 3), np.nan)
    force = np.zeros((len(idx), 3))
    force_at = tool.copy()
    if spec.person == "walker_user":
        gap = _col(rec, "user_gap", 0.35)[idx]
        person = np.column_stack([tool[:, 0] - gap, tool[:, 1], np.zeros(len(idx))])
        force = np.column_stack([_col(rec, f"user_f{a}")[idx] for a in "xyz"])
    elif spec.person == "cocarrier":
        person = np.column_stack([far_end[:, 0], far_end[:, 1], np.zeros(len(idx))])
        force = np.column_stack([_col(rec, f"cocarrier_f{a}")[idx] for a in "xyz"])
        force_at = far_end
    elif "payload_kg" in rec:  # the payload's weight at the tool
        force[:, 2] = -GRAVITY * _col(rec, "payload_kg")[idx]
    return {"t": np.asarray(rec["t"], dtype=float)[idx], "qpos": q, "tool": tool,
            "person": person, "force_at": force_at, "force": force}  # fmt: skip


# -- GL probe and MuJoCo rendering (in a subprocess) -------------------------------------------
_PROBE = (
    "import mujoco\n"
    'm = mujoco.MjModel.from_xml_string(\'<mujoco><worldbody><geom size="0.1"/></worldbody>'
    "</mujoco>')\n"
    "r = mujoco.Renderer(m, 32, 32); d = mujoco.MjData(m); r.update_scene(d)\n"
    "assert r.render().shape == (32, 32, 3)\n"
)
_probed: dict[str, str | None] = {}


def gl_backend(timeout: float = 60.0) -> str | None:
    """The first of ``egl``, ``osmesa`` with which MuJoCo renders offscreen, else None.

    ``WMM_ASSIST_ANIMATION=matplotlib`` skips the probe (forces the fallback)."""
    if os.environ.get("WMM_ASSIST_ANIMATION", "") == "matplotlib":
        return None
    if "gl" in _probed:
        return _probed["gl"]
    found = None
    for backend in ("egl", "osmesa"):
        env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
        try:
            res = subprocess.run([sys.executable, "-c", _PROBE], env=env, timeout=timeout,
                                 capture_output=True)  # fmt: skip
        except (OSError, subprocess.TimeoutExpired):
            continue
        if res.returncode == 0:
            found = backend
            break
    _probed["gl"] = found
    return found


def _render_mujoco_job(job: Mapping) -> None:
    """Render every animation of ``job`` (run inside the subprocess, MUJOCO_GL already set)."""
    import mujoco
    from PIL import Image, ImageDraw

    from ..sim.scene import ObjectConfig, Scene, SceneConfig

    for item in job["items"]:
        data = np.load(item["frames"])
        obj = ObjectConfig(mass=item["object_mass"]) if item["object_mass"] > 0 else None
        scene = Scene(SceneConfig(end_effector=item["scene"], carried_object=obj))
        m, d = scene.model, scene.data
        renderer = mujoco.Renderer(m, HEIGHT, WIDTH)
        cam = mujoco.MjvCamera()
        cam.distance, cam.elevation, cam.azimuth = item["camera"]
        images = []
        for k in range(data["qpos"].shape[0]):
            d.qpos[:10] = data["qpos"][k]
            mujoco.mj_kinematics(m, d)
            cam.lookat[:] = [data["qpos"][k, 0] + 0.3, data["qpos"][k, 1], 0.6]
            renderer.update_scene(d, camera=cam)
            scn = renderer.scene
            for flag in ("mjRND_SHADOW", "mjRND_REFLECTION", "mjRND_SKYBOX"):
                scn.flags[getattr(mujoco.mjtRndFlag, flag)] = 0  # 2-3x faster in software GL
            person = data["person"][k]
            if np.all(np.isfinite(person)) and scn.ngeom + 2 < scn.maxgeom:
                g = scn.geoms[scn.ngeom]
                mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.array([0.17, 0.6, 0]),
                                    person + [0, 0, 0.8], np.eye(3).ravel(),
                                    np.array([0.3, 0.5, 0.8, 0.9], dtype=np.float32))  # fmt: skip
                scn.ngeom += 1
            f = data["force"][k]
            if np.linalg.norm(f) > 0.5 and scn.ngeom + 1 < scn.maxgeom:
                a = data["force_at"][k]
                g = scn.geoms[scn.ngeom]
                mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3),
                                    np.eye(3).ravel(),
                                    np.array([0.9, 0.1, 0.1, 1.0], dtype=np.float32))  # fmt: skip
                mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_ARROW, 0.03, a,
                                     a + FORCE_SCALE * f)  # fmt: skip
                scn.ngeom += 1
            image = Image.fromarray(renderer.render())
            ImageDraw.Draw(image).text(
                (6, 4),
                f"t = {data['t'][k]:5.1f} s  |f| = {np.linalg.norm(f):5.1f} N (red arrow, "
                f"{FORCE_SCALE * 100:g} cm/N)",
                fill=(255, 255, 255),
            )
            images.append(image)
        renderer.close()
        _save_gif(images, Path(item["out"]))


def _save_gif(images: Sequence, path: Path) -> None:
    first, rest = images[0], list(images[1:])
    pal = first.convert("P", palette=1, colors=128)  # one adaptive palette: small and stable
    frames_p = [pal] + [im.quantize(palette=pal, dither=0) for im in rest]
    frames_p[0].save(path, save_all=True, append_images=frames_p[1:], loop=0,
                     duration=int(1000 / PLAYBACK_FPS), optimize=True)  # fmt: skip


# -- matplotlib fallback ---------------------------------------------------------------------
def render_matplotlib(fr: Mapping[str, np.ndarray], spec: Spec, path: Path) -> Path:
    """A top-down animation of ``frames(...)`` written as an animated GIF with Pillow."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.patches import Polygon

    q, tool, person = fr["qpos"], fr["tool"], fr["person"]
    pts = [q[:, :2], tool[:, :2]] + ([person[:, :2]] if np.isfinite(person).all() else [])
    allxy = np.vstack(pts)
    lo, hi = allxy.min(axis=0) - 0.6, allxy.max(axis=0) + 0.6
    fig, ax = plt.subplots(figsize=(WIDTH / 80, HEIGHT / 80), dpi=80)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    base = Polygon(np.zeros((4, 2)), closed=True, fc="0.7", ec="k", label="robot base")
    ax.add_patch(base)
    (head,) = ax.plot([], [], "k-", lw=1.5)
    (arm,) = ax.plot([], [], "-", color="tab:gray", lw=3, label="arm (base to tool)")
    (tool_pt,) = ax.plot([], [], "s", color="tab:green", ms=6, label="tool / handles")
    (pers,) = ax.plot([], [], "o", color="tab:blue", ms=12, label="person")
    (obj,) = ax.plot([], [], "-", color="saddlebrown", lw=4, label="object")
    arrow = ax.quiver([0], [0], [0], [0], color="tab:red", angles="xy", scale_units="xy",
                      scale=1.0 / FORCE_SCALE, width=0.006, label=f"force ({FORCE_SCALE * 100:g} "
                      "cm per N, horizontal)")  # fmt: skip
    txt = ax.text(0.02, 0.95, "", transform=ax.transAxes, va="top", fontsize=8)
    ax.legend(fontsize=6, loc="lower right")
    ax.set_title(spec.title, fontsize=9)
    corners = np.array([[0.3, 0.25], [0.3, -0.25], [-0.3, -0.25], [-0.3, 0.25]])

    def draw(k):
        x, y, yaw = q[k, :3]
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.array([[c, -s], [s, c]])
        base.set_xy(corners @ rot.T + [x, y])
        head.set_data([x, x + 0.35 * c], [y, y + 0.35 * s])
        arm.set_data([x, tool[k, 0]], [y, tool[k, 1]])
        tool_pt.set_data([tool[k, 0]], [tool[k, 1]])
        if np.isfinite(person[k]).all():
            pers.set_data([person[k, 0]], [person[k, 1]])
        if spec.person == "cocarrier":
            obj.set_data([tool[k, 0], fr["force_at"][k, 0]], [tool[k, 1], fr["force_at"][k, 1]])
        a, f = fr["force_at"][k], fr["force"][k]
        arrow.set_offsets([a[:2]])
        arrow.set_UVC([f[0]], [f[1]])
        txt.set_text(f"t = {fr['t'][k]:5.1f} s   |f| = {np.linalg.norm(f):5.1f} N "
                     f"(f_z {f[2]:+.1f} N)")  # fmt: skip
        return base, head, arm, tool_pt, pers, obj, arrow, txt

    anim = animation.FuncAnimation(fig, draw, frames=len(q), blit=False)
    anim.save(path, writer=animation.PillowWriter(fps=PLAYBACK_FPS), dpi=80)
    plt.close(fig)
    return path


# -- entry point -----------------------------------------------------------------------------
def make_animations(
    series_by_run: Mapping[str, Mapping], out_dirs: Mapping[str, Path], timeout: float = 120.0
) -> dict[str, tuple[Path, str]]:
    """Write ``animation.gif`` into each experiment's folder; returns ``{name: (path, method)}``.

    ``series_by_run``: experiment name -> its ``ExperimentResult.series``. Experiments without
    a known recording are skipped. ``method`` is ``"mujoco (EGL)"``-style or ``"matplotlib"``.
    """
    todo = {}
    for name, series in series_by_run.items():
        spec = SPECS.get(name)
        if spec is None or spec.series not in series:
            continue
        todo[name] = (spec, frames(series[spec.series], spec))
    if not todo:
        return {}
    done: dict[str, tuple[Path, str]] = {}
    backend = gl_backend()
    if backend is not None:
        done = _mujoco_batch(todo, out_dirs, backend, timeout)
    for name, (spec, fr) in todo.items():
        if name not in done:
            path = Path(out_dirs[name]) / "animation.gif"
            done[name] = (render_matplotlib(fr, spec, path), "matplotlib (Pillow GIF)")
    return done


def _mujoco_batch(todo, out_dirs, backend: str, timeout: float) -> dict[str, tuple[Path, str]]:
    import tempfile

    with tempfile.TemporaryDirectory(prefix="wmm-anim-") as tmp:
        items = []
        for name, (spec, fr) in todo.items():
            npz = Path(tmp) / f"{name}.npz"
            np.savez(npz, **fr)
            camera = (3.0, -20.0, 120.0) if spec.scene == "walker" else (3.6, -30.0, 135.0)
            items.append({"frames": str(npz), "scene": spec.scene, "object_mass": spec.object_mass,
                          "camera": camera, "out": str(Path(out_dirs[name]) / "animation.gif"),
                          "name": name})  # fmt: skip
        job = Path(tmp) / "job.json"
        job.write_text(json.dumps({"items": items}))
        env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
        try:
            res = subprocess.run([sys.executable, "-m", __name__, str(job)], env=env,
                                 timeout=timeout, capture_output=True)  # fmt: skip
        except (OSError, subprocess.TimeoutExpired):
            return {}
        if res.returncode != 0:
            return {}
    method = f"mujoco ({backend.upper()})"
    return {it["name"]: (Path(it["out"]), method) for it in items if Path(it["out"]).is_file()}


if __name__ == "__main__":  # the rendering subprocess: python -m wmm_assist.report.animation JOB
    _render_mujoco_job(json.loads(Path(sys.argv[1]).read_text()))
