"""The ``wmm-assist`` command: run the experiments, reproduce the paper, learn and simulate models.

Errors the user can act on (a missing file, a bad column, a bad config value, too few gaits...)
are :class:`~wmm_assist.core.errors.WmmAssistError`; :func:`main` prints them as one line
``error: ...`` on stderr and exits with the error's ``exit_code``. ``--debug`` shows the
traceback instead. Nothing the user gave is overwritten, and an existing non-empty output
directory or model file is refused unless ``--force``. See ``docs/cli.md``.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import json
import shlex
import sys
import time
import traceback
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from . import __version__
from .core.errors import ModelFileError, ParameterError, WmmAssistError
from .experiments import registry

# -- errors of the command line itself ------------------------------------------------------


class OutputExistsError(WmmAssistError):
    """An output directory or file exists already (and ``--force`` was not given)."""

    exit_code = 7


class IncompleteReproductionError(WmmAssistError):
    """``reproduce`` finished, but some experiments did not run (the report says which)."""

    exit_code = 8


@dataclass
class Session:
    """Per-invocation settings shared by the commands: ``--debug`` and the arguments given."""

    debug: bool = False
    argv: list[str] | None = None


# -- the app ---------------------------------------------------------------------------------
app = typer.Typer(
    name="wmm-assist",
    help="Wheeled mobile manipulator assistance (smart walker, co-manipulation): run the "
    "experiments of the paper, write the reproduction report, learn and simulate models.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)
config_app = typer.Typer(help="Show and check experiment configurations.", no_args_is_help=True)
learn_app = typer.Typer(help="Learn a model from recordings.", no_args_is_help=True)
sim_app = typer.Typer(help="Simulate a learned model in the MuJoCo lab.", no_args_is_help=True)
app.add_typer(config_app, name="config")
app.add_typer(learn_app, name="learn")
app.add_typer(sim_app, name="sim")


def _version(value: bool) -> None:
    if value:
        typer.echo(f"wmm-assist {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    ctx: typer.Context,
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
    debug: Annotated[
        bool, typer.Option("--debug", help="Show tracebacks instead of one-line errors.")
    ] = False,
) -> None:
    if isinstance(ctx.obj, Session):
        ctx.obj.debug = debug
    else:
        ctx.obj = Session(debug=debug)


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point of the console script; exits the process with the command's exit code."""
    args = sys.argv[1:] if argv is None else list(argv)
    session = Session(argv=args)
    command = typer.main.get_command(app)
    try:
        command.main(args=args, prog_name="wmm-assist", obj=session)
    except WmmAssistError as exc:
        if session.debug:
            raise
        _fail(str(exc), exc.exit_code)
    except OSError as exc:  # permission denied, disk full, ... while writing outputs
        if session.debug:
            raise
        _fail(f"{exc.strerror or exc}: {exc.filename}" if exc.filename else str(exc), 1)
    except KeyboardInterrupt:
        _fail("interrupted", 130)


def _fail(message: str, code: int) -> None:
    sys.stderr.write("error: " + " ".join(message.split()) + "\n")
    sys.stderr.flush()
    sys.exit(code)


# -- shared helpers --------------------------------------------------------------------------
def _stderr() -> Console:
    return Console(stderr=True)


def _stdout() -> Console:
    console = Console()
    if not console.is_terminal:
        console = Console(width=120)
    return console


def _stamp() -> str:
    return datetime.now().strftime("%Y%m%d-%H%M%S")


def _default_dir(stem: str) -> Path:
    base = Path("runs") / f"{stem}-{_stamp()}"
    path, i = base, 2
    while path.exists():
        path = base.with_name(f"{base.name}-{i}")
        i += 1
    return path


def prepare_out_dir(
    out: Path | None, default_stem: str, *, force: bool, inputs: Sequence[Path] = ()
) -> Path:
    """Create and return the output directory, refusing to clobber anything.

    ``out`` None -> ``runs/<default_stem>-<timestamp>``. An existing non-empty directory is
    refused unless ``force``; even then, a directory holding one of the ``inputs`` is refused.
    """
    if out is None:
        out = _default_dir(default_stem)
    if out.exists():
        if not out.is_dir():
            raise OutputExistsError(f"--out {out} is an existing file; give a directory")
        if any(out.iterdir()):
            if not force:
                raise OutputExistsError(
                    f"output directory {out} exists and is not empty; choose another --out "
                    "or pass --force to write into it"
                )
            root = out.resolve()
            for p in inputs:
                if Path(p).resolve().is_relative_to(root):
                    raise OutputExistsError(
                        f"output directory {out} holds the input {p}; choose another --out"
                    )
    out.mkdir(parents=True, exist_ok=True)
    return out


def load_experiment_config(exp: registry.Experiment, path: Path | None) -> Any:
    """The experiment's config: its defaults, or built from a TOML/YAML file."""
    from .io.config import from_mapping, load_config

    if path is None:
        return exp.config_class()
    return from_mapping(exp.config_class, load_config(path))


def apply_overrides(
    exp: registry.Experiment, config: Any, *, mass: Sequence[float] | None, seed: int | None
) -> Any:
    """``--mass`` / ``--seed`` applied to ``config`` (re-validated by the dataclass)."""
    fields = set(registry.config_fields(type(config)))
    changes: dict[str, Any] = {}
    if mass:
        if "masses" in fields and "weight_shares" in fields:
            changes["masses"], changes["weight_shares"] = _mass_subset(config, mass)
        elif "masses" in fields:
            changes["masses"] = tuple(float(m) for m in mass)
        elif "mass" in fields and len(mass) == 1:
            changes["mass"] = float(mass[0])
        else:
            raise ParameterError(
                "--mass",
                list(mass),
                f"--mass only for comanip ({exp.name} has no payload-mass setting)",
            )
    if seed is not None:
        if "seed" not in fields:
            raise ParameterError(
                "--seed", seed, f"--seed only where the config has one ({exp.name}'s has none)"
            )
        changes["seed"] = seed
    if not changes:
        return config
    try:
        return dataclasses.replace(config, **changes)
    except ParameterError:
        raise
    except (TypeError, ValueError) as exc:
        raise ParameterError(", ".join(changes), list(changes.values()), str(exc)) from exc


def _mass_subset(config: Any, mass: Sequence[float]) -> tuple[tuple, tuple]:
    """The configured masses named by ``--mass``, with their weight shares."""
    known = dict(zip(config.masses, config.weight_shares, strict=True))
    picked = []
    for m in mass:
        hit = [k for k in known if abs(k - float(m)) < 1e-9]
        if not hit:
            raise ParameterError(
                "--mass",
                float(m),
                f"one of the configured masses {list(known)} kg (a new mass needs its "
                "weight_shares entry: add both to a --config file)",
            )
        picked.append(hit[0])
    return tuple(picked), tuple(known[k] for k in picked)


class _Bars:
    """A rich progress display with one task per experiment; plain lines when not a terminal."""

    def __init__(self, console: Console):
        from rich.progress import (
            BarColumn,
            Progress,
            TaskProgressColumn,
            TextColumn,
            TimeElapsedColumn,
        )

        self.console = console
        self.live = console.is_terminal
        self.progress = Progress(
            TextColumn("[bold]{task.description:<18}"),
            BarColumn(),
            TaskProgressColumn(),
            TimeElapsedColumn(),
            TextColumn("{task.fields[message]}"),
            console=console,
            disable=not self.live,
        )

    def add(self, name: str) -> int:
        return self.progress.add_task(name, total=1.0, message="waiting", start=False)

    def callback(self, task: int) -> Callable[[float, str], None]:
        def report(fraction: float, message: str = "") -> None:
            try:
                frac = min(max(float(fraction), 0.0), 1.0)
            except (TypeError, ValueError):
                frac = 0.0
            self.progress.update(task, completed=frac, message=str(message)[:40])

        return report

    def start(self, task: int) -> None:
        self.progress.start_task(task)
        self.progress.update(task, message="running")

    def finish(self, task: int, name: str, seconds: float, error: str | None = None) -> None:
        word = "failed" if error else "done"
        self.progress.update(task, completed=1.0, message=f"{word} ({seconds:.1f} s)")
        if not self.live:
            tail = f": {error}" if error else ""
            self.console.print(Text(f"{name}: {word} in {seconds:.1f} s{tail}"), soft_wrap=True)

    def __enter__(self) -> _Bars:
        self.progress.__enter__()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.progress.__exit__(*exc)


def _check_result(result: Any, out_dir: Path, what: str, started: float) -> Any:
    """``result`` checked; its outputs written when the experiment did not write them.

    ``started`` is ``time.time()`` before the run: an older ``metrics.json`` (left in a
    ``--force`` directory) does not count as written.
    """
    from .experiments.base import ExperimentResult, write_outputs

    if not isinstance(result, ExperimentResult):
        raise TypeError(f"{what} returned {type(result).__name__}, expected ExperimentResult")
    metrics = out_dir / "metrics.json"
    if not metrics.exists() or metrics.stat().st_mtime < started - 1.0:
        write_outputs(result, out_dir)
    return result


def _write_config_used(out_dir: Path, config: Any, inputs: Sequence[Path] = ()) -> None:
    from .io.config import dump_toml, to_mapping

    path = out_dir / "config-used.toml"
    if any(Path(p).resolve() == path.resolve() for p in inputs):
        return
    path.write_text(f"# configuration this run used (wmm-assist {__version__})\n" +
                    dump_toml(to_mapping(config)))  # fmt: skip


def _metrics_table(title: str, headlines: Sequence[Any], metrics: dict[str, Any]) -> Table:
    from .experiments.base import ExperimentResult
    from .report.report import ExperimentRun, flatten, fmt, headline_rows

    table = Table(title=title)
    for col in ("metric", "value", "paper", "goal", "status"):
        table.add_column(col, justify="right" if col in ("value", "paper") else "left")
    fake = ExperimentRun("", headlines, ExperimentResult("", metrics), Path("."), 0.0)
    shown = set()
    for row in headline_rows([fake]):
        style = {"met": "green", "short": "bold red"}.get(row.status, "")
        table.add_row(
            Text(f"{row.label} ({row.key})"),
            Text(fmt(row.measured, row.unit)),
            Text(fmt(row.paper, row.unit)),
            Text(row.goal or "-"),
            Text(row.status, style=style),
        )
        shown.add(row.key)
    for key, value in flatten(metrics).items():
        if key in shown:
            continue
        number = _number(value)
        table.add_row(Text(key), Text(fmt(number) if number is not None else str(value)), "", "")
    return table


def _has(metrics: dict[str, Any], key: str) -> bool:
    from .report.report import lookup

    try:
        lookup(metrics, key)
    except KeyError:
        return False
    return True


def _number(value: Any) -> float | None:
    from .report.report import as_number

    return as_number(value)


# -- run -------------------------------------------------------------------------------------
_NAMES = ", ".join(registry.EXPERIMENTS)


@app.command()
def run(
    name: Annotated[str, typer.Argument(help=f"Experiment: {_NAMES}.")],
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Output directory.")] = None,
    config: Annotated[
        Path | None, typer.Option("--config", "-c", help="TOML or YAML config file.")
    ] = None,
    quick: Annotated[bool, typer.Option("--quick", help="Shortened run (smoke test).")] = False,
    mass: Annotated[
        list[float] | None,
        typer.Option("--mass", help="Payload mass in kg (comanip only; repeatable)."),
    ] = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Random seed.")] = None,
    force: Annotated[
        bool, typer.Option("--force", help="Write into a non-empty --out directory.")
    ] = False,
) -> None:
    """Run one experiment and print its metrics."""
    exp = registry.get(name)
    cfg = apply_overrides(exp, load_experiment_config(exp, config), mass=mass, seed=seed)
    inputs = [config] if config else []
    out_dir = prepare_out_dir(out, name, force=force, inputs=inputs)
    _write_config_used(out_dir, cfg, inputs)
    with _Bars(_stderr()) as bars:
        task = bars.add(name)
        bars.start(task)
        wall = time.time()
        t0 = time.perf_counter()
        result = exp.run(cfg, out_dir, quick=quick, progress=bars.callback(task))
        seconds = time.perf_counter() - t0
        bars.finish(task, name, seconds)
    result = _check_result(result, out_dir, f"experiment {name}", wall)
    console = _stdout()
    console.print(_metrics_table(f"{name} ({seconds:.1f} s)", exp.headlines, result.metrics))
    for note in result.notes:
        console.print(Text(f"note: {note}"))
    console.print(Text(f"outputs: {out_dir}"))


# -- reproduce -------------------------------------------------------------------------------
@app.command()
def reproduce(
    ctx: typer.Context,
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Output directory.")] = None,
    quick: Annotated[bool, typer.Option("--quick", help="Shortened runs (smoke test).")] = False,
    only: Annotated[
        list[str] | None, typer.Option("--only", help="Run only this experiment (repeatable).")
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="Write into a non-empty --out directory.")
    ] = False,
) -> None:
    """Run every experiment and write report.md, report.html and metrics.json."""
    from .report.report import ExperimentRun, RunInfo, write_metrics, write_report

    names = list(only) if only else registry.names()
    for n in names:
        registry.module_path(n)  # unknown names fail before anything runs
    command = _command_line(ctx, ["reproduce"] + (["--quick"] if quick else []))
    started = datetime.now().astimezone()
    out_dir = prepare_out_dir(out, "reproduce", force=force)
    runs: list[ExperimentRun] = []
    debug = _session(ctx).debug
    t_all = time.perf_counter()
    with _Bars(_stderr()) as bars:
        tasks = {n: bars.add(n) for n in names}
        for n in names:
            runs.append(_reproduce_one(n, out_dir / n, quick, bars, tasks[n], debug))
    total = time.perf_counter() - t_all
    info = RunInfo(command, __version__, started, total, quick)
    write_metrics(out_dir, runs)
    md, page = write_report(out_dir, runs, info)
    (out_dir / "run.json").write_text(json.dumps(_run_doc(runs, info), indent=2) + "\n")
    console = _stdout()
    console.print(_headline_table(runs))
    console.print(Text(f"report: {md}  {page}"))
    failed = [r.name for r in runs if r.error]
    if failed:
        raise IncompleteReproductionError(
            f"{len(failed)} of {len(runs)} experiments did not run ({', '.join(failed)}); see {md}"
        )


def _reproduce_one(name: str, out_dir: Path, quick: bool, bars: _Bars, task: int, debug: bool):
    from .report.report import ExperimentRun

    headlines: tuple = ()
    bars.start(task)
    wall = time.time()
    t0 = time.perf_counter()
    try:
        exp = registry.get(name)
        headlines = exp.headlines
        out_dir.mkdir(parents=True, exist_ok=True)
        cfg = exp.config_class()
        _write_config_used(out_dir, cfg)
        result = exp.run(cfg, out_dir, quick=quick, progress=bars.callback(task))
        result = _check_result(result, out_dir, f"experiment {name}", wall)
        error = None
    except WmmAssistError as exc:
        result, error = None, " ".join(str(exc).split())
    except Exception as exc:  # a bug in one experiment must not lose the others' results
        if debug:
            raise
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "error.txt").write_text(traceback.format_exc())
        result = None
        error = f"{type(exc).__name__}: {' '.join(str(exc).split())} (traceback in error.txt)"
    seconds = time.perf_counter() - t0
    bars.finish(task, name, seconds, error)
    return ExperimentRun(name, headlines, result, out_dir, seconds, error)


def _run_doc(runs: Sequence[Any], info: Any) -> dict[str, Any]:
    return {
        "command": info.command,
        "version": info.version,
        "date": info.started.isoformat(timespec="seconds"),
        "quick": info.quick,
        "total_seconds": info.total_seconds,
        "experiments": {
            r.name: {"seconds": r.seconds, "error": r.error, "out_dir": r.out_dir.name}
            for r in runs
        },
    }


def _headline_table(runs: Sequence[Any]) -> Table:
    from .report.report import fmt, headline_rows

    table = Table(title="headline figures")
    for col in ("experiment", "quantity", "paper", "measured", "goal", "status"):
        table.add_column(col, justify="right" if col in ("paper", "measured") else "left")
    for r in headline_rows(runs):
        style = {"met": "green", "short": "bold red"}.get(r.status, "")
        table.add_row(
            Text(r.experiment),
            Text(r.label),
            Text(fmt(r.paper, r.unit)),
            Text(fmt(r.measured, r.unit)),
            Text(r.goal or "-"),
            Text(r.status, style=style),
        )
    return table


def _session(ctx: typer.Context) -> Session:
    obj = ctx.find_root().obj
    return obj if isinstance(obj, Session) else Session()


def _command_line(ctx: typer.Context, fallback: Sequence[str]) -> str:
    argv = _session(ctx).argv
    return "wmm-assist " + shlex.join(argv if argv is not None else list(fallback))


# -- config ----------------------------------------------------------------------------------
@config_app.command("show")
def config_show(
    experiment: Annotated[str, typer.Argument(help=f"Experiment: {_NAMES}.")],
) -> None:
    """Print an experiment's default configuration as TOML (loads back identically)."""
    from .io.config import dump_toml, to_mapping

    exp = registry.get(experiment)
    header = (
        f"# {experiment}: default configuration ({exp.config_class.__name__}), "
        f"wmm-assist {__version__}\n"
    )
    sys.stdout.write(header + dump_toml(to_mapping(exp.config_class())))


@config_app.command("check")
def config_check(
    experiment: Annotated[str, typer.Argument(help=f"Experiment: {_NAMES}.")],
    file: Annotated[Path, typer.Argument(help="TOML or YAML config file.")],
) -> None:
    """Check a configuration file against an experiment's settings."""
    exp = registry.get(experiment)
    load_experiment_config(exp, file)
    typer.echo(f"{file}: valid configuration for {experiment}")


# -- learn -----------------------------------------------------------------------------------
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
    from .io.config import from_mapping, load_config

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
    task: str, recordings: Sequence[Path], out: Path, force: bool, config: Path | None = None
) -> None:
    from .io.schema import validate_recording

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
    module = _task_module(task, "learn_from_recordings")
    extra = _learn_params(module, config)
    model = module.learn_from_recordings(recs, **extra)
    written = model.save(out)
    written = Path(written) if isinstance(written, str | Path) else target
    typer.echo(f"learned a {task} model from {len(recs)} recording(s): {written}")


_RECS = Annotated[list[Path], typer.Argument(help="Recordings (.parquet or .csv).")]
_MODEL_OUT = Annotated[Path, typer.Option("--out", "-o", help="Model file to write (.npz).")]
_FORCE_MODEL = Annotated[bool, typer.Option("--force", help="Replace an existing model file.")]
_LEARN_CONFIG = Annotated[
    Path | None, typer.Option("--config", "-c", help="TOML or YAML learning parameters.")
]


@learn_app.command("walker")
def learn_walker(
    recordings: _RECS,
    out: _MODEL_OUT,
    config: _LEARN_CONFIG = None,
    force: _FORCE_MODEL = False,
) -> None:
    """Learn the user's gait (Algorithm 1) from walker recordings."""
    _learn("walker", recordings, out, force, config)


@learn_app.command("comanip")
def learn_comanip(
    recordings: _RECS,
    out: _MODEL_OUT,
    config: _LEARN_CONFIG = None,
    force: _FORCE_MODEL = False,
) -> None:
    """Learn a co-manipulation skill (GMM/GMR + stiffness) from demonstrations."""
    _learn("comanip", recordings, out, force, config)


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
    task: str, experiment: str, model_path: Path, config: Path | None, out: Path | None, force: bool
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
    out_dir = prepare_out_dir(out, f"sim-{task}", force=force, inputs=inputs)
    _write_config_used(out_dir, cfg, inputs)
    with _Bars(_stderr()) as bars:
        t = bars.add(f"sim {task}")
        bars.start(t)
        wall = time.time()
        t0 = time.perf_counter()
        result = simulate(model, cfg, out_dir, bars.callback(t))
        seconds = time.perf_counter() - t0
        bars.finish(t, f"sim {task}", seconds)
    console = _stdout()
    if result is not None:
        result = _check_result(result, out_dir, f"{exp.module.__name__}.simulate_model", wall)
        shown = [h for h in exp.headlines if _has(result.metrics, h.key)]
        console.print(_metrics_table(f"sim {task} ({seconds:.1f} s)", shown, result.metrics))
    console.print(Text(f"outputs: {out_dir}"))


_MODEL_IN = Annotated[Path, typer.Option("--model", "-m", help="Model file from `learn`.")]
_SIM_CONFIG = Annotated[
    Path | None, typer.Option("--config", "-c", help="TOML or YAML config of the experiment.")
]
_SIM_OUT = Annotated[Path | None, typer.Option("--out", "-o", help="Output directory.")]
_FORCE_DIR = Annotated[
    bool, typer.Option("--force", help="Write into a non-empty --out directory.")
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


@sim_app.command("comanip")
def sim_comanip(
    model: _MODEL_IN,
    config: _SIM_CONFIG = None,
    out: _SIM_OUT = None,
    force: _FORCE_DIR = False,
) -> None:
    """Carry a payload with a learned co-manipulation model (comanip set-up)."""
    _sim("comanip", "comanip", model, config, out, force)


# -- import-bag ------------------------------------------------------------------------------
def _topic(value: str) -> str | None:
    return value or None


@app.command("import-bag")
def import_bag(
    bag: Annotated[Path, typer.Argument(help="ROS 1 .bag, ROS 2 folder, .mcap or .db3.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Recording to write (.parquet/.csv).")],
    wrench_topic: Annotated[
        str, typer.Option(help="WrenchStamped topic ('' to skip).")
    ] = "/wrench",
    joint_topic: Annotated[
        str, typer.Option(help="JointState topic ('' to skip).")
    ] = "/joint_states",
    odom_topic: Annotated[str, typer.Option(help="Odometry topic ('' to skip).")] = "/odom",
    tool_pose_topic: Annotated[
        str, typer.Option(help="PoseStamped topic of the tool ('' to skip).")
    ] = "",
    clock: Annotated[str, typer.Option(help="'header' stamps or 'bag' receive times.")] = "header",
    force: Annotated[bool, typer.Option("--force", help="Replace an existing recording.")] = False,
) -> None:
    """Import a ROS bag into a recording."""
    from .io.recording import sidecar_path
    from .io.rosbag_import import import_bag as _import

    if out.resolve() == bag.resolve() or bag.resolve() in out.resolve().parents:
        raise OutputExistsError(f"--out {out} would overwrite the bag {bag}")
    targets = [out] + ([sidecar_path(out)] if out.suffix.lower() == ".csv" else [])
    for p in targets:
        if p.exists() and not force:
            raise OutputExistsError(f"{p} exists already; choose another --out or pass --force")
    rec = _import(
        bag,
        wrench_topic=_topic(wrench_topic),
        joint_topic=_topic(joint_topic),
        odom_topic=_topic(odom_topic),
        tool_pose_topic=_topic(tool_pose_topic),
        clock=clock,  # type: ignore[arg-type]  # validated by import_bag
    )
    rec.save(out, overwrite=force)
    t = rec["t"] if "t" in rec else None
    span = f", {t[-1] - t[0]:.2f} s" if t is not None and len(t) else ""
    typer.echo(f"{out}: {len(rec)} rows{span}, columns {', '.join(rec.names)}")
