"""Animations: frame selection, poses from a recording, the Pillow fallback, the report embed."""

import numpy as np
import pytest
from PIL import Image

from wmm_assist.io.recording import Recording
from wmm_assist.report import animation as A


def _walker_recording(n=501, dt=0.04):
    t = np.arange(n) * dt
    x = 0.17 * t
    cols = {"t": t, "base_x": x, "base_y": np.zeros(n), "base_yaw": np.zeros(n)}
    cols.update({f"joint_{i}": np.zeros(n) for i in range(1, 8)})
    cols.update({"tool_x": x + 0.6, "tool_y": np.zeros(n), "tool_z": np.full(n, 0.9)})
    cols.update({"user_gap": np.full(n, 0.35), "user_fx": np.full(n, 12.0),
                 "user_fy": np.zeros(n), "user_fz": np.full(n, -10.0)})  # fmt: skip
    return Recording(cols)


def test_frame_indices_are_increasing_and_bounded():
    t = np.linspace(0.0, 100.0, 10001)
    idx = A.frame_indices(t)
    assert idx[0] == 0 and idx[-1] == len(t) - 1
    assert np.all(np.diff(idx) > 0) and len(idx) <= A.MAX_FRAMES
    short = A.frame_indices(np.linspace(0.0, 2.0, 201))
    assert len(short) == int(2.0 * A.FPS) + 1


def test_frames_put_the_person_behind_the_handles():
    rec = _walker_recording()
    fr = A.frames(rec, A.SPECS["walker-dmp"])
    np.testing.assert_allclose(fr["person"][:, 0], fr["tool"][:, 0] - 0.35)
    np.testing.assert_allclose(fr["qpos"][:, 0], 0.17 * fr["t"], atol=1e-12)
    np.testing.assert_allclose(fr["force"], np.tile([12.0, 0.0, -10.0], (len(fr["t"]), 1)))


def test_cocarrier_holds_the_far_end_one_object_length_from_the_tool():
    n = 50
    cols = {"t": np.arange(n) * 0.1, "base_x": np.zeros(n), "base_y": np.zeros(n),
            "base_yaw": np.zeros(n)}  # fmt: skip
    cols.update({f"joint_{i}": np.full(n, q) for i, q in
                 enumerate((0.0, 0.4, 0.0, 1.8, 0.0, 0.9, 1.57), start=1)})  # fmt: skip
    fr = A.frames(Recording(cols), A.SPECS["comanip"])
    assert np.all(np.isfinite(fr["force_at"]))
    # the tool is the site (the recording has no tool columns); the bar is 1 m long from the grip
    gap = np.linalg.norm(fr["force_at"] - fr["tool"], axis=1)
    assert np.all((gap > 0.9) & (gap < 1.3))


def test_matplotlib_fallback_writes_a_small_gif(tmp_path):
    rec = _walker_recording(n=151)
    fr = A.frames(rec, A.SPECS["walker-dmp"])
    path = A.render_matplotlib(fr, A.SPECS["walker-dmp"], tmp_path / "a.gif")
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == len(fr["t"])
    assert path.stat().st_size < 2_000_000


def test_forced_fallback_and_report_embedding(tmp_path, monkeypatch):
    from wmm_assist.experiments.base import ExperimentResult
    from wmm_assist.report.report import ExperimentRun, render_html, render_markdown

    monkeypatch.setenv("WMM_ASSIST_ANIMATION", "matplotlib")
    A._probed.clear()
    assert A.gl_backend() is None
    out = tmp_path / "walker-dmp"
    out.mkdir()
    rec = _walker_recording(n=101)
    done = A.make_animations({"walker-dmp": {"personalise_dmp": rec},
                              "other": {"x": rec}}, {"walker-dmp": out})  # fmt: skip
    assert list(done) == ["walker-dmp"] and done["walker-dmp"][1].startswith("matplotlib")
    res = ExperimentResult("walker-dmp", {})
    run = ExperimentRun("walker-dmp", (), res, out, 1.0)
    html = render_html([run], _info(), tmp_path, done)
    assert "data:image/gif;base64," in html and "drawn with matplotlib" in html
    md = render_markdown([run], _info(), tmp_path, done)
    assert "](walker-dmp/animation.gif)" in md and "Animation of the run" in md


@pytest.mark.slow
def test_mujoco_renderer_when_gl_works(tmp_path, monkeypatch):
    monkeypatch.delenv("WMM_ASSIST_ANIMATION", raising=False)
    A._probed.clear()
    if A.gl_backend() is None:
        pytest.skip("no EGL/OSMesa on this machine")
    out = tmp_path / "w"
    out.mkdir()
    rec = _walker_recording(n=101)
    done = A.make_animations({"walker-dmp": {"personalise_dmp": rec}}, {"walker-dmp": out})
    path, method = done["walker-dmp"]
    assert method.startswith("mujoco (")
    with Image.open(path) as im:
        assert im.size == (A.WIDTH, A.HEIGHT) and im.n_frames == len(A.frame_indices(rec["t"]))


def _info():
    from datetime import datetime

    from wmm_assist.report.report import RunInfo

    return RunInfo("wmm-assist reproduce", "0", datetime(2026, 1, 1), 1.0)
