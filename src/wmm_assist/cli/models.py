"""``wmm-assist learn`` and ``wmm-assist sim``: learn a model from recordings, simulate it."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import time
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table
from rich.text import Text

from ..core.errors import LearningError, ModelFileError, ParameterError
from ..experiments import registry
from .app import (
    _Bars,
    _check_result,
    _has,
    _metrics_table,
    _stderr,
    _stdout,
    _write_config_used,
    learn_app,
    load_experiment_config,
    resolve_out,
    sim_app,
)
from .outputs import OutputExistsError, StagedDir


def _task_module(task: str, attr: str) -> Any:
    path = f"wmm_assist.skills.{task}"
    try:
        module = importlib.import_module(path)
    except ModuleNotFoundError as exc:
        if exc.name is None or not (exc.name == path or path.startswith(exc.name + ".")):
            raise
        raise registry.ExperimentUnavailableError(
            f"{task} learning is not available: module {path} is not installed"
        ) from exc
    if not hasattr(module, attr):
        raise registry.ExperimentUnavailableError(f"module {path} has no {attr}()")
    return module


def _model_target(out: Path) -> Path:
    return out if out.suffix == ".npz" else out.with_name(out.name + ".npz")


def _learn_params(module: Any, config: Path | None) -> dict[str, Any]:
    """``{"params": ...}`` built from ``config`` for the second parameter of the learner."""
    if config is None:
        return {}
    from ..io.config import from_mapping, load_config

    fn = module.learn_from_recordings
    names = list(inspect.signature(fn).parameters)
    hints = typing.get_type_hints(fn) if len(names) > 1 else {}
    cls = next(
        (a for a in typing.get_args(hints.get(names[1])) or (hints.get(names[1]),)
         if isinstance(a, type) and dataclasses.is_dataclass(a)),
        None,
    ) if len(names) > 1 else None  # fmt: skip
    if cls is None:
        raise ParameterError("--config", str(config), f"nothing: {module.__name__} takes no params")
    return {names[1]: from_mapping(cls, load_config(config))}


def _learn(
    task: str,
    recordings: Sequence[Path],
    out: Path,
    force: bool,
    config: Path | None = None,
    strict: bool = False,
) -> None:
    from ..io.schema import validate_recording

    target = _model_target(out)
    for p in recordings:
        if Path(p).resolve() in (out.resolve(), target.resolve()):
            raise OutputExistsError(f"--out {out} is one of the input recordings")
    if target.exists() and not force:
        raise OutputExistsError(
            f"model file {target} exists already; choose another --out or pass --force"
        )
    if target.exists() and target.is_dir():
        raise OutputExistsError(f"--out {target} is a directory; give a model file name")
    if config is not None and Path(config).resolve() in (out.resolve(), target.resolve()):
        raise OutputExistsError(f"--out {out} is the config file")
    recs = [validate_recording(p, kind=task) for p in recordings]
    for rec, p in zip(recs, recordings, strict=True):
        rec.metadata.setdefault("source", str(p))
    module = _task_module(task, "learn_from_recordings")
    extra = _learn_params(module, config)
    model = module.learn_from_recordings(recs, **extra)
    warnings = _learn_report(task, recs, model, extra)
    if warnings and strict:
        raise PoorFitError(
            f"--strict: not saving the {task} model ({len(warnings)} warning(s): "
            + "; ".join(warnings)
            + ")"
        )
    written = model.save(out)
    written = Path(written) if isinstance(written, str | Path) else target
    typer.echo(f"learned a {task} model from {len(recs)} recording(s): {written}")


def _pct(x: float) -> str:
    return f"{x:.1%}" if x == x else "-"


class PoorFitError(LearningError):
    """``learn --strict`` and the fit is poor or the recordings do not look like the task."""

    exit_code = 9


def _learn_report(task: str, recs: Sequence[Any], model: Any, extra: dict) -> list[str]:
    """Print what was learned from each recording; return the warnings (also printed)."""
    console = _stdout()
    warnings: list[str] = []
    if task == "walker":
        from ..learning.dmp.gait_model import GaitModel

        if not isinstance(model, GaitModel):  # a task module of one's own: nothing to diagnose
            return []
        from ..skills.walker.diagnostics import diagnose_gait

        gait_params = next(iter(extra.values()), None)
        diag = diagnose_gait(recs, model, gait_params)
        table = Table(title=f"learned gait: period {diag.t_demo:.3f} s, speed {diag.m_dot_ave:.4f} m/s, "
                            f"fit residual {diag.relative_residual:.1%} of the forcing term")  # fmt: skip
        for col in ("recording", "s", "gaits", "period s", "period CV", "speed m/s",
                    "dominant period s", "standing still"):  # fmt: skip
            table.add_column(col, justify="left" if col == "recording" else "right")
        for r in diag.recordings:
            table.add_row(
                Text(r.label), f"{r.duration:.1f}", str(r.n_gaits), f"{r.period_mean:.3f}",
                _pct(r.period_cv), f"{r.speed_mean:.4f}", f"{r.period_acf:.3f}",
                f"{r.still_fraction:.0%}",
            )  # fmt: skip
        console.print(table)
        warnings = list(diag.warnings)
    elif task == "comanip":
        info = getattr(model, "info", {}) or {}
        durations = info.get("mean_durations_s", {})
        if durations:
            steps = ", ".join(f"{k} {v:.2f} s" for k, v in durations.items())
            console.print(Text(f"learned from {len(recs)} demonstration(s); mean steps: {steps}"))
    err = _stderr()
    for w in warnings:
        err.print(Text(f"warning: {w}"), soft_wrap=True)
    return warnings


_RECS = Annotated[list[Path], typer.Argument(help="Recordings (.parquet or .csv).")]
_MODEL_OUT = Annotated[Path, typer.Option("--out", "-o", help="Model file to write (.npz).")]
_FORCE_MODEL = Annotated[bool, typer.Option("--force", help="Replace an existing model file.")]
_STRICT = Annotated[
    bool,
    typer.Option(
        "--strict",
        help="Exit non-zero (and save nothing) when the fit is poor or a warning is given.",
    ),
]
_LEARN_CONFIG = Annotated[
    Path | None, typer.Option("--config", "-c", help="TOML or YAML learning parameters.")
]


@learn_app.command("walker")
def learn_walker(
    recordings: _RECS,
    out: _MODEL_OUT,
    config: _LEARN_CONFIG = None,
    force: _FORCE_MODEL = False,
    strict: _STRICT = False,
) -> None:
    """Learn the user's gait (Algorithm 1) from walker recordings; report each recording's gaits."""
    _learn("walker", recordings, out, force, config, strict)


@learn_app.command("comanip")
def learn_comanip(
    recordings: _RECS,
    out: _MODEL_OUT,
    config: _LEARN_CONFIG = None,
    force: _FORCE_MODEL = False,
    strict: _STRICT = False,
) -> None:
    """Learn a co-manipulation skill (GMM/GMR + stiffness) from demonstrations."""
    _learn("comanip", recordings, out, force, config, strict)


# -- sim -------------------------------------------------------------------------------------
def _load_task_model(task: str, path: Path) -> Any:
    if not path.exists():
        raise ModelFileError(f"model file {path} does not exist")
    module = _task_module(task, "learn_from_recordings")
    cls = getattr(module, "MODEL_CLASS", None)
    loader = getattr(module, "load_model", None)
    if cls is None and callable(loader) and getattr(loader, "__module__", "") == module.__name__:
        return loader(path)  # the task's own loader, not an imported helper of that name
    if cls is None:  # the class learn_from_recordings is annotated to return
        try:
            cls = typing.get_type_hints(module.learn_from_recordings).get("return")
        except Exception:  # unresolvable annotations: no class to fall back on
            cls = None
    if isinstance(cls, type) and callable(getattr(cls, "load", None)):
        return cls.load(path)
    raise registry.ExperimentUnavailableError(
        f"module {module.__name__} has no load_model() to read {path}"
    )


def _sim(
    task: str,
    experiment: str,
    model_path: Path,
    config: Path | None,
    out: Path | None,
    force: bool,
    **extra: Any,
) -> None:
    if not model_path.exists():
        raise ModelFileError(f"model file {model_path} does not exist")
    exp = registry.get(experiment)
    simulate = getattr(exp.module, "simulate_model", None)
    if simulate is None:
        raise registry.ExperimentUnavailableError(
            f"module {exp.module.__name__} has no simulate_model()"
        )
    cfg = load_experiment_config(exp, config)
    model = _load_task_model(task, model_path)
    inputs = [p for p in (config, model_path) if p is not None]
    final = resolve_out(out, f"sim-{task}")
    with StagedDir(final, force=force, inputs=inputs, command=f"sim {task}") as stage:
        out_dir = stage.path
        _write_config_used(out_dir, cfg, inputs)
        with _Bars(_stderr()) as bars:
            t = bars.add(f"sim {task}")
            bars.start(t)
            wall = time.time()
            t0 = time.perf_counter()
            result = simulate(model, cfg, out_dir, bars.callback(t), **extra)
            seconds = time.perf_counter() - t0
            bars.finish(t, f"sim {task}", seconds)
        if result is not None:
            result = _check_result(result, out_dir, f"{exp.module.__name__}.simulate_model", wall)
        stage.done(f"sim {task}")
    console = _stdout()
    for note in getattr(result, "notes", None) or []:
        if str(note).startswith("warning:"):
            _stderr().print(Text(str(note)), soft_wrap=True)
    if result is not None:
        heads = _sim_headlines(exp, result.metrics)
        shown = [h for h in heads if _has(result.metrics, h.key)]
        console.print(_metrics_table(f"sim {task} ({seconds:.1f} s)", shown, result.metrics))
    console.print(Text(f"outputs: {final}"))


def _sim_headlines(exp, metrics) -> list:
    """The experiment's rows for a user's own model (``headlines.sim_headlines``) if it has
    them, else its reproduction rows."""
    import importlib

    try:
        mod = importlib.import_module(f"{exp.module.__name__}.headlines")
    except ImportError:
        return list(exp.headlines)
    rows = getattr(mod, "sim_headlines", None)
    return rows(metrics) if callable(rows) else list(exp.headlines)


_MODEL_IN = Annotated[Path, typer.Option("--model", "-m", help="Model file from `learn`.")]
_SIM_CONFIG = Annotated[
    Path | None, typer.Option("--config", "-c", help="TOML or YAML config of the experiment.")
]
_SIM_OUT = Annotated[Path | None, typer.Option("--out", "-o", help="Output directory.")]
_FORCE_DIR = Annotated[
    bool,
    typer.Option(
        "--force", help="Replace an existing --out directory (kept until the new one is complete)."
    ),
]


@sim_app.command("walker")
def sim_walker(
    model: _MODEL_IN,
    config: _SIM_CONFIG = None,
    out: _SIM_OUT = None,
    force: _FORCE_DIR = False,
) -> None:
    """Walk with a learned gait model (walker-dmp set-up)."""
    _sim("walker", "walker-dmp", model, config, out, force)


_MASS = Annotated[
    float | None,
    typer.Option("--mass", help="Object mass, kg (default: the model's; a mismatch warns)."),
]


@sim_app.command("comanip")
def sim_comanip(
    model: _MODEL_IN,
    config: _SIM_CONFIG = None,
    out: _SIM_OUT = None,
    force: _FORCE_DIR = False,
    mass: _MASS = None,
) -> None:
    """Carry a payload with a learned co-manipulation model (comanip set-up)."""
    _sim("comanip", "comanip", model, config, out, force, mass=mass)
