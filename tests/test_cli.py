"""The ``wmm-assist`` command: in-process through ``cli.main`` and as subprocesses.

A small fake experiment module (written to a temporary folder, registered by monkeypatching the
registry) stands in for the real experiments, so these tests are fast and do not depend on
which experiments exist yet. Subprocesses use a two-line launcher that registers the fake and
calls ``wmm_assist.cli.main``, or ``python -m wmm_assist`` directly.
"""

import json
import signal
import subprocess
import sys
import textwrap
import time
import tomllib
import types
from pathlib import Path

import numpy as np
import pytest

from wmm_assist import __version__, cli
from wmm_assist.core.errors import LearningError
from wmm_assist.experiments import registry
from wmm_assist.io.config import from_mapping, to_mapping
from wmm_assist.io.recording import Recording

FAKE = '''
"""A fake experiment for the CLI tests."""
import json, math, struct, zlib
from dataclasses import dataclass
from pathlib import Path

from wmm_assist.core.errors import ParameterError
from wmm_assist.experiments.base import ExperimentResult, Headline, write_outputs
from wmm_assist.io.recording import Recording


@dataclass(frozen=True)
class FakeConfig:
    gain: float = 2.0
    steps: int = 10
    seed: int = 0
    masses: tuple[float, ...] = (1.0, 2.0)
    label: str = "fake"

    def __post_init__(self):
        if not (math.isfinite(self.gain) and self.gain > 0):
            raise ParameterError("FakeConfig.gain", self.gain, "a finite number > 0")


HEADLINES = [
    Headline("score", "score", 20.0, "m", ">= 15", lambda v: v >= 15),
    Headline("1kg.err", "error at 1 kg", 0.1, "1", "<= 0.1", lambda v: v <= 0.1),
    Headline("steps", "steps", None, "", "", None),
]


def _png(path):
    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))
    path.write_bytes(b"\\x89PNG\\r\\n\\x1a\\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0))
                     + chunk(b"IDAT", zlib.compress(b"\\x00\\x00\\xff\\x00")) + chunk(b"IEND", b""))
    return path


def run(config: FakeConfig, out_dir, *, quick=False, progress=None):
    out_dir = Path(out_dir)
    if config.label == "explode":
        raise ParameterError("label", "explode", "anything but explode")
    if config.label == "sleep":
        (out_dir / "started").write_text("yes")
        import time
        time.sleep(60)
    steps = 2 if quick else config.steps
    for i in range(steps):
        if progress is not None:
            progress((i + 1) / steps, f"step {i + 1}")
    metrics = {"score": config.gain * steps, "steps": steps, "seed": config.seed}
    for m in config.masses:
        metrics[f"{m:g}kg"] = {"err": 0.05 * m}
    rec = Recording({"t": [0.0, 0.1], "x": [config.gain, config.seed]})
    res = ExperimentResult("fake", metrics, series={"trace": rec}, figures=[_png(out_dir / "fig.png")],
                           notes=["the fake has no physics"], config={"gain": config.gain})
    write_outputs(res, out_dir)
    return res


def simulate_model(model, config, out_dir, progress):
    progress(1.0, "done")
    return ExperimentResult("sim", {"model_value": float(model.value), "gain": config.gain})
'''

BROKEN = """
from dataclasses import dataclass

@dataclass(frozen=True)
class BrokenConfig:
    x: float = 1.0

def run(config: BrokenConfig, out_dir, *, quick=False, progress=None):
    raise RuntimeError("boom in the experiment")
"""

SLOW_LAUNCHER = """
import sys
sys.path.insert(0, {folder!r})
from wmm_assist.experiments import registry
import fake_exp, slow_exp
registry.EXPERIMENTS.clear()
registry.EXPERIMENTS.update({{"fast": "fake_exp", "slow": "slow_exp"}})
from wmm_assist.cli import main
main()
"""

SLOW = """
from dataclasses import dataclass
from pathlib import Path
import time


@dataclass(frozen=True)
class SlowConfig:
    x: float = 1.0


def run(config: SlowConfig, out_dir, *, quick=False, progress=None):
    Path(out_dir, "started").write_text("yes")
    time.sleep(60)
"""

LAUNCHER = """
import sys
sys.path.insert(0, {folder!r})
from wmm_assist.experiments import registry
registry.EXPERIMENTS.clear()
registry.EXPERIMENTS.update({{"fake": "fake_exp", "ghost": "ghost_exp_not_there"}})
from wmm_assist.cli import main
main()
"""


@pytest.fixture
def fake(tmp_path, monkeypatch):
    """Register the fake experiment as the only ones ('fake' and a missing 'ghost')."""
    folder = tmp_path / "mods"
    folder.mkdir()
    (folder / "fake_exp.py").write_text(FAKE)
    (folder / "broken_exp.py").write_text(BROKEN)
    (folder / "slow_exp.py").write_text(SLOW)
    monkeypatch.syspath_prepend(str(folder))
    monkeypatch.setattr(registry, "EXPERIMENTS", {"fake": "fake_exp"})
    for mod in ("fake_exp", "broken_exp"):
        sys.modules.pop(mod, None)
    monkeypatch.chdir(tmp_path)
    return folder


def call(capsys, *args):
    """Run ``wmm-assist args`` in-process; (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as exc:
        cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    code = exc.value.code
    return (0 if code is None else code), out, err


def sub(args, launcher=None, cwd=None):
    """Run the command as a subprocess; returns the CompletedProcess."""
    head = [sys.executable, str(launcher)] if launcher else [sys.executable, "-m", "wmm_assist"]
    return subprocess.run(
        head + [str(a) for a in args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


def one_error_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    assert "Traceback" not in err
    return lines[0]


# -- in-process ----------------------------------------------------------------------------
def test_run_writes_outputs_and_prints_metrics(fake, capsys, tmp_path):
    code, out, err = call(capsys, "run", "fake", "--out", "o", "--quick", "--seed", "7")
    assert code == 0, err
    metrics = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert metrics == {
        "score": 4.0,
        "steps": 2,
        "seed": 7,
        "1kg": {"err": 0.05},
        "2kg": {"err": 0.1},
    }
    assert (tmp_path / "o" / "trace.parquet").exists() and (tmp_path / "o" / "run.json").exists()
    used = tomllib.loads((tmp_path / "o" / "config-used.toml").read_text())
    assert used["seed"] == 7
    assert "score" in out and "short" in out and "1kg.err" in out and "met" in out


def test_run_mass_config_and_default_dir(fake, capsys, tmp_path):
    (tmp_path / "c.toml").write_text("gain = 10.0\n")
    code, _, err = call(capsys, "run", "fake", "--config", "c.toml", "--mass", "3")
    assert code == 0, err
    (out_dir,) = (tmp_path / "runs").iterdir()
    assert out_dir.name.startswith("fake-")
    metrics = json.loads((out_dir / "metrics.json").read_text())
    assert metrics["score"] == 100.0 and list(k for k in metrics if k.endswith("kg")) == ["3kg"]


def test_out_dir_not_clobbered_without_force(fake, capsys, tmp_path):
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "mine.txt").write_text("keep")
    code, _, err = call(capsys, "run", "fake", "--out", "o")
    assert code == cli.OutputExistsError.exit_code
    assert "not empty" in one_error_line(err) and "--force" in err
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["mine.txt"]
    code, _, err = call(capsys, "run", "fake", "--out", "o", "--force", "--quick")
    assert code == 0, err
    # --force replaces the old result whole: nothing of it is mixed into the new one
    assert not (tmp_path / "o" / "mine.txt").exists()
    assert (tmp_path / "o" / "metrics.json").exists()
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("o")) == ["o"]
    status = json.loads((tmp_path / "o" / "status.json").read_text())
    assert status["state"] == "complete" and status["finished"] == ["fake"]


def test_a_forced_run_that_fails_keeps_the_old_result(fake, capsys, tmp_path):
    code, _, err = call(capsys, "run", "fake", "--out", "o", "--quick")
    assert code == 0, err
    before = (tmp_path / "o" / "metrics.json").read_text()
    (tmp_path / "bad.toml").write_text("gain = 2.0\nlabel = 'explode'\n")
    code, _, err = call(capsys, "run", "fake", "--out", "o", "--force", "--config", "bad.toml")
    assert code != 0
    assert (tmp_path / "o" / "metrics.json").read_text() == before  # the old result, whole
    status = json.loads((tmp_path / "o.incomplete" / "status.json").read_text())
    assert status["state"] == "failed" and "explode" in status["error"]
    # the partial result is not silently replaced by the next run either
    code, _, err = call(capsys, "run", "fake", "--out", "o")
    assert code == cli.OutputExistsError.exit_code


def test_different_experiments_never_mix_in_one_folder(fake, capsys, tmp_path):
    assert call(capsys, "run", "fake", "--out", "o", "--quick")[0] == 0
    (tmp_path / "o" / "left-over.parquet").write_text("x")
    assert call(capsys, "run", "fake", "--out", "o", "--force")[0] == 0
    assert not (tmp_path / "o" / "left-over.parquet").exists()


def test_force_refuses_a_directory_holding_the_input_config(fake, capsys, tmp_path):
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "config-used.toml").write_text("gain = 3.0\n")
    code, _, err = call(
        capsys, "run", "fake", "--out", "o", "--force", "--config", "o/config-used.toml"
    )
    assert code == cli.OutputExistsError.exit_code and "holds the input" in err
    assert (tmp_path / "o" / "config-used.toml").read_text() == "gain = 3.0\n"


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("gain = -1.0\n", "gain = -1.0 is not allowed: expected a finite number > 0"),
        ("gian = 1.0\n", "gian = 1.0 is not allowed: expected a known key of FakeConfig"),
        ("gain = [1\n", "valid TOML"),
        ('steps = "many"\n', "steps = 'many' is not allowed: expected an integer"),
    ],
)
def test_bad_config_is_one_line_exit_2(fake, capsys, tmp_path, text, needle):
    (tmp_path / "bad.toml").write_text(text)
    code, _, err = call(capsys, "run", "fake", "--config", "bad.toml", "--out", "o")
    assert code == 2
    assert needle in one_error_line(err)
    assert not (tmp_path / "o").exists()  # nothing is created before the config is valid


def test_missing_config_file_and_unknown_names(fake, capsys):
    code, _, err = call(capsys, "run", "fake", "--config", "nope.yaml")
    assert code == 2 and "an existing file" in one_error_line(err)
    code, _, err = call(capsys, "run", "walker-xyz")
    assert code == 2 and "expected one of fake" in one_error_line(err)
    code, _, err = call(capsys, "run", "fake", "--mass", "1", "--seed", "1", "--out", "x")
    assert code == 0, err


def test_seed_and_mass_need_the_setting(fake, capsys, monkeypatch):
    monkeypatch.setitem(registry.EXPERIMENTS, "broken", "broken_exp")
    code, _, err = call(capsys, "run", "broken", "--seed", "3")
    assert code == 2 and "broken's has none" in one_error_line(err)
    code, _, err = call(capsys, "run", "broken", "--mass", "3")
    assert code == 2 and "--mass only for comanip" in one_error_line(err)


def test_missing_experiment_module_is_a_clear_error(fake, capsys, monkeypatch):
    monkeypatch.setitem(registry.EXPERIMENTS, "ghost", "ghost_exp_not_there")
    code, _, err = call(capsys, "run", "ghost")
    assert code == registry.ExperimentUnavailableError.exit_code
    assert "not available" in one_error_line(err) and "ghost_exp_not_there" in err


def test_config_show_round_trips(fake, capsys):
    code, out, _ = call(capsys, "config", "show", "fake")
    assert code == 0
    import fake_exp

    loaded = from_mapping(fake_exp.FakeConfig, tomllib.loads(out))
    assert loaded == fake_exp.FakeConfig()
    assert to_mapping(loaded) == to_mapping(fake_exp.FakeConfig())


def test_config_check(fake, capsys, tmp_path):
    (tmp_path / "ok.yaml").write_text("gain: 1e-3\nmasses: [1, 2.5]\n")
    code, out, err = call(capsys, "config", "check", "fake", "ok.yaml")
    assert code == 0 and "valid configuration" in out, err


def test_reproduce_writes_report_and_continues_past_failures(fake, capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(
        registry,
        "EXPERIMENTS",
        {"fake": "fake_exp", "broken": "broken_exp", "ghost": "ghost_exp_not_there"},
    )
    code, out, err = call(capsys, "reproduce", "--out", "rep", "--quick")
    assert code == cli.IncompleteReproductionError.exit_code
    assert "2 of 3 experiments did not run (broken, ghost)" in one_error_line(
        "\n".join(ln for ln in err.splitlines() if ln.startswith("error"))
    )
    rep = tmp_path / "rep"
    assert json.loads((rep / "metrics.json").read_text())["fake"]["score"] == 4.0
    assert (rep / "fake" / "fig.png").exists() and (rep / "fake" / "metrics.json").exists()
    assert "RuntimeError: boom" in (rep / "broken" / "error.txt").read_text()
    md = (rep / "report.md").read_text()
    assert "| fake | score (`score`) | 20 m | 4 m | >= 15 | **short** |" in md
    assert "| fake | error at 1 kg (`1kg.err`) | 0.1 | 0.05 | <= 0.1 | met |" in md
    assert "the fake has no physics" in md and "![fig](fake/fig.png)" in md
    assert "RuntimeError: boom in the experiment" in md and "not available" in md
    page = (rep / "report.html").read_text()
    assert "data:image/png;base64," in page and page.count("<table>") == 1
    info = json.loads((rep / "run.json").read_text())
    assert info["version"] == __version__ and info["quick"] is True
    assert set(info["experiments"]) == {"fake", "broken", "ghost"}
    assert "reproduce --out rep --quick" in info["command"]


def test_debug_shows_the_exception(fake, tmp_path):
    (tmp_path / "bad.toml").write_text("gain = -1.0\n")
    from wmm_assist.core.errors import ConfigError

    with pytest.raises(ConfigError):
        cli.main(["--debug", "run", "fake", "--config", "bad.toml"])


# -- learn / sim with fake task modules ------------------------------------------------------
class FakeModel:
    def __init__(self, value):
        self.value = value

    @classmethod
    def load(cls, path):
        return cls(float(np.load(path)["value"]))

    def save(self, path):
        path = Path(path)
        path = path if path.suffix == ".npz" else path.with_name(path.name + ".npz")
        np.savez(path, value=np.array(self.value))
        return path


@pytest.fixture
def tasks(monkeypatch):
    seen = {}

    def learn_from_recordings(recs):
        seen["recs"] = recs
        if len(recs) < 2:
            raise LearningError("too few gaits: found 1 complete gait, need at least 2")
        return FakeModel(float(sum(len(r) for r in recs)))

    walker = types.ModuleType("wmm_assist.skills.walker")
    walker.learn_from_recordings = learn_from_recordings
    walker.MODEL_CLASS = FakeModel
    monkeypatch.setitem(sys.modules, "wmm_assist.skills.walker", walker)
    return seen


def walker_csv(path: Path, n=20) -> Path:
    t = np.linspace(0, 1.9, n)
    Recording({"t": t, "base_x": 0.3 * t, "fx": np.sin(t), "fz": -np.ones(n)}).save(path)
    return path


def test_learn_then_sim_walker(fake, tasks, capsys, tmp_path, monkeypatch):
    a, b = walker_csv(tmp_path / "a.csv"), walker_csv(tmp_path / "b.parquet", 30)
    code, out, err = call(capsys, "learn", "walker", a, b, "--out", "gait")
    assert code == 0, err
    assert [len(r) for r in tasks["recs"]] == [20, 30] and "gait.npz" in out
    assert float(np.load(tmp_path / "gait.npz")["value"]) == 50.0
    # the model file is not overwritten without --force
    code, _, err = call(capsys, "learn", "walker", a, b, "--out", "gait.npz")
    assert code == cli.OutputExistsError.exit_code and "--force" in one_error_line(err)
    code, _, err = call(capsys, "learn", "walker", a, b, "--out", "gait", "--force")
    assert code == 0, err
    monkeypatch.setitem(registry.EXPERIMENTS, "walker-dmp", "fake_exp")
    (tmp_path / "c.toml").write_text("gain = 4.5\n")
    code, out, err = call(
        capsys, "sim", "walker", "--model", "gait.npz", "--config", "c.toml", "--out", "s"
    )
    assert code == 0, err
    metrics = json.loads((tmp_path / "s" / "metrics.json").read_text())
    assert metrics == {"model_value": 50.0, "gain": 4.5}


def test_learn_errors(fake, tasks, capsys, tmp_path):
    a = walker_csv(tmp_path / "a.csv")
    code, _, err = call(capsys, "learn", "walker", a, "--out", "m")
    assert code == LearningError.exit_code
    assert "too few gaits" in one_error_line(err)
    assert not (tmp_path / "m.npz").exists()
    code, _, err = call(capsys, "learn", "walker", a, "--out", "a.csv", "--force")
    assert code == cli.OutputExistsError.exit_code and "input recordings" in err
    code, _, err = call(capsys, "sim", "walker", "--model", "none.npz")
    assert code == 3 and "does not exist" in one_error_line(err)


def test_import_bag_plumbing(fake, capsys, tmp_path, monkeypatch):
    from wmm_assist.io import rosbag_import

    got = {}

    def fake_import(path, **kw):
        got.update(kw, path=path)
        return Recording({"t": [0.0, 0.5, 1.0], "fx": [1.0, 2.0, 3.0]})

    monkeypatch.setattr(rosbag_import, "import_bag", fake_import)
    (tmp_path / "lab.bag").write_bytes(b"")
    code, out, err = call(
        capsys,
        "import-bag",
        "lab.bag",
        "--out",
        "r.csv",
        "--odom-topic",
        "",
        "--wrench-topic",
        "/ft",
    )
    assert code == 0, err
    assert got["odom_topic"] is None and got["wrench_topic"] == "/ft"
    assert got["joint_topic"] == "/joint_states" and "3 rows, 1.00 s" in out
    assert Recording.load(tmp_path / "r.csv")["fx"].tolist() == [1.0, 2.0, 3.0]
    code, _, err = call(capsys, "import-bag", "lab.bag", "--out", "r.csv")
    assert code == cli.OutputExistsError.exit_code and "exists already" in one_error_line(err)


# -- subprocesses ----------------------------------------------------------------------------
@pytest.fixture
def launcher(fake, tmp_path):
    path = tmp_path / "launch.py"
    path.write_text(LAUNCHER.format(folder=str(fake)))
    return path


def test_subprocess_help_and_version():
    res = sub(["--version"])
    assert res.returncode == 0 and res.stdout.strip() == f"wmm-assist {__version__}"
    res = sub(["--help"])
    assert res.returncode == 0
    for command in ("run", "reproduce", "config", "learn", "sim", "import-bag"):
        assert command in res.stdout


def test_subprocess_run_and_config_show(launcher, tmp_path):
    res = sub(["run", "fake", "--quick", "--out", tmp_path / "o"], launcher)
    assert res.returncode == 0, res.stderr
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["score"] == 4.0
    assert "score" in res.stdout
    res = sub(["config", "show", "fake"], launcher)
    assert res.returncode == 0, res.stderr
    (tmp_path / "d.toml").write_text(res.stdout)
    res = sub(["run", "fake", "--config", tmp_path / "d.toml", "--out", tmp_path / "p"], launcher)
    assert res.returncode == 0, res.stderr
    assert json.loads((tmp_path / "p" / "metrics.json").read_text())["score"] == 20.0


def test_subprocess_bad_config_message_and_code(launcher, tmp_path):
    (tmp_path / "bad.yaml").write_text("gain: -2\n")
    res = sub(["run", "fake", "--config", tmp_path / "bad.yaml"], launcher)
    assert res.returncode == 2
    assert one_error_line(res.stderr) == (
        "error: gain = -2.0 is not allowed: expected a finite number > 0"
    )


def test_subprocess_corrupted_recording_message_and_code(tmp_path):
    bad = tmp_path / "walk.csv"
    bad.write_text("t,base_x,fx,fz\n0.0,0.0,1.0,-1.0\n0.1,0.0,abc,-1.0\n")
    res = sub(["learn", "walker", bad, "--out", tmp_path / "m"])
    assert res.returncode == 4
    assert one_error_line(res.stderr) == (
        f"error: recording {bad}: column 'fx' on line 3 holds 'abc', which is not a number"
    )
    nofz = tmp_path / "nofz.csv"
    nofz.write_text("t,base_x,fx\n0.0,0.0,1.0\n")
    res = sub(["learn", "walker", nofz, "--out", tmp_path / "m"])
    assert res.returncode == 4 and "has no column 'fz'" in one_error_line(res.stderr)
    empty = tmp_path / "empty.csv"
    empty.write_text("t,base_x,fx,fz\n")
    res = sub(["learn", "comanip", empty, "--out", tmp_path / "m"])
    assert res.returncode == 4 and "empty" in one_error_line(res.stderr)
    res = sub(["learn", "walker", tmp_path / "absent.csv", "--out", tmp_path / "m"])
    assert res.returncode == 4 and "does not exist" in one_error_line(res.stderr)
    assert not (tmp_path / "m.npz").exists()


def test_subprocess_import_bag_reads_a_real_bag(tmp_path):
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    T = ts.types
    bag = tmp_path / "lab.bag"
    t0 = 1_700_000_000 * 10**9
    with Writer(bag) as writer:
        conn = writer.add_connection("/ft", "geometry_msgs/msg/WrenchStamped", typestore=ts)
        for i in range(5):
            ns = t0 + i * 10_000_000
            stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
            header = T["std_msgs/msg/Header"](seq=i, stamp=stamp, frame_id="ft")
            vec = T["geometry_msgs/msg/Vector3"]
            wrench = T["geometry_msgs/msg/Wrench"](
                force=vec(x=float(i), y=0.0, z=-2.0), torque=vec(x=0.0, y=0.0, z=0.5)
            )
            msg = T["geometry_msgs/msg/WrenchStamped"](header=header, wrench=wrench)
            writer.write(conn, ns, ts.serialize_ros1(msg, msg.__msgtype__))
    out = tmp_path / "r.parquet"
    args = ["import-bag", bag, "--out", out, "--wrench-topic", "/ft"]
    res = sub(args + ["--joint-topic", "", "--odom-topic", ""])
    assert res.returncode == 0, res.stderr
    rec = Recording.load(out)
    np.testing.assert_allclose(rec["t"], [0.0, 0.01, 0.02, 0.03, 0.04])
    assert rec["fx"].tolist() == [0.0, 1.0, 2.0, 3.0, 4.0] and rec["fz"].tolist() == [-2.0] * 5
    res = sub(args)  # /joint_states is not in the bag (and the output exists)
    assert res.returncode == cli.OutputExistsError.exit_code
    res = sub(args[:3] + [tmp_path / "r2.parquet", "--wrench-topic", "/ft"])
    assert res.returncode == 0 and "notice: topic /joint_states not in the bag" in res.stderr
    res = sub(args[:3] + [tmp_path / "r3.parquet", "--wrench-topic", "/ft", "--odom-topic", "/o"])
    assert res.returncode == 4 and "no topic '/o' (pass --odom-topic ''" in res.stderr


def test_subprocess_reproduce(launcher, tmp_path):
    res = sub(["reproduce", "--quick", "--only", "fake", "--out", tmp_path / "r"], launcher)
    assert res.returncode == 0, res.stderr
    md = (tmp_path / "r" / "report.md").read_text()
    assert "| fake | score (`score`) | 20 m | 4 m | >= 15 | **short** |" in md
    assert "--only fake" in md and f"wmm-assist version:** {__version__}" in md
    assert "fake: done in" in res.stderr  # plain progress lines when not a terminal


def test_real_experiments_config_show_round_trip(capsys):
    """Every real experiment that exists already: defaults print as TOML and load back."""
    checked = 0
    for name in registry.names():
        try:
            exp = registry.get(name)
        except registry.ExperimentUnavailableError:
            continue
        code, out, err = call(capsys, "config", "show", name)
        assert code == 0, err
        assert to_mapping(from_mapping(exp.config_class, tomllib.loads(out))) == to_mapping(
            exp.config_class()
        )
        checked += 1
    if not checked:
        pytest.skip("no real experiment module exists yet")


def test_fake_folder_is_not_a_package(fake):
    # sanity: the launcher text formats to valid Python
    compile(textwrap.dedent(LAUNCHER.format(folder=str(fake))), "launch", "exec")


def test_mass_override_keeps_each_mass_with_its_weight_share():
    from wmm_assist.experiments import registry
    from wmm_assist.experiments.comanip import ComanipConfig, demo_seed

    exp = registry.get("comanip")
    cfg = cli.apply_overrides(exp, ComanipConfig(), mass=[5.0, 1.0], seed=None)
    assert cfg.masses == (5.0, 1.0) and cfg.weight_shares == (0.37, 0.50)
    with pytest.raises(cli.ParameterError, match="--mass"):
        cli.apply_overrides(exp, ComanipConfig(), mass=[2.0], seed=None)
    # a mass's demonstrations do not depend on which other masses run
    seeds = {demo_seed(0, m, i) for m in (1.0, 3.0, 5.0, 10.0) for i in range(99)}
    assert len(seeds) == 4 * 99 and demo_seed(0, 5.0, 0) != demo_seed(1, 5.0, 0)


def _interrupt_when(proc, marker: Path, sig) -> tuple[int, str]:
    deadline = time.monotonic() + 60
    while not marker.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the run never started"
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    return proc.returncode, err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupting_reproduce_says_what_finished_and_keeps_it(fake, tmp_path, sig):
    launcher = tmp_path / "slow_launcher.py"
    launcher.write_text(SLOW_LAUNCHER.format(folder=str(fake)))
    proc = subprocess.Popen(
        [sys.executable, str(launcher), "reproduce", "--out", "o"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    code, err = _interrupt_when(proc, tmp_path / "o.incomplete" / "slow" / "started", sig)
    assert code == 130
    last = err.strip().splitlines()[-1]
    assert last == "error: interrupted after fast; partial results in o.incomplete", err
    status = json.loads((tmp_path / "o.incomplete" / "status.json").read_text())
    assert status["state"] == "interrupted" and status["finished"] == ["fast"]
    assert (tmp_path / "o.incomplete" / "fast" / "metrics.json").exists()
    assert not (tmp_path / "o").exists()


def test_interrupting_run_in_a_terminal_like_way(fake, tmp_path):
    (tmp_path / "sleep.toml").write_text("label = 'sleep'\n")
    launcher = tmp_path / "launcher.py"
    launcher.write_text(LAUNCHER.format(folder=str(fake)))
    proc = subprocess.Popen(
        [sys.executable, str(launcher), "run", "fake", "--out", "o", "--config", "sleep.toml"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    code, err = _interrupt_when(proc, tmp_path / "o.incomplete" / "started", signal.SIGINT)
    assert code == 130
    assert "interrupted after nothing had finished; partial results in o.incomplete" in err
    assert "Traceback" not in err
