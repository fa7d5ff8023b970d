"""The ``wmm-assist`` command: run the experiments, reproduce the paper, learn and simulate models.

Errors the user can act on (a missing file, a bad column, a bad config value, too few gaits...)
are :class:`~wmm_assist.core.errors.WmmAssistError`; :func:`main` prints them as one line
``error: ...`` on stderr and exits with the error's ``exit_code``. ``--debug`` shows the
traceback instead. Nothing the user gave is overwritten, and an existing non-empty output
directory or model file is refused unless ``--force``. See ``docs/cli.md``.
"""

from __future__ import annotations

import dataclasses
import shlex
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from .. import __version__
from ..core.errors import ParameterError, WmmAssistError
from ..experiments import registry
from .outputs import Interrupted, check_out_dir, install_interrupt_handlers

# -- errors of the command line itself ------------------------------------------------------


class IncompleteReproductionError(WmmAssistError):
    """``reproduce`` finished, but some experiments did not run (the report says which)."""

    exit_code = 8


@dataclass
class Session:
    """Per-invocation settings shared by the commands: ``--debug`` and the arguments given."""

    debug: bool = False
    argv: list[str] | None = None


def _no_type_for_flags() -> None:
    """Typer's help shows every option's type, ``--quick <bool>`` included, which reads as if
    the flag took a value. Flags show no type (the one departure from Typer's look)."""
    from typer.core import TyperOption

    shown = TyperOption.display_type_rich
    if getattr(shown, "_wmm_flags", False):
        return

    def display_type_rich(self, ctx):
        return None if self.is_flag else shown(self, ctx)

    display_type_rich._wmm_flags = True
    TyperOption.display_type_rich = display_type_rich


_no_type_for_flags()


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
    install_interrupt_handlers()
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
    except (Interrupted, KeyboardInterrupt) as exc:
        if session.debug and not isinstance(exc, Interrupted):
            raise
        _fail(getattr(exc, "message", "interrupted"), Interrupted.exit_code)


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
    """Create and return an output directory in place, refusing to clobber anything (see
    :func:`.outputs.check_out_dir`). The commands that write results use
    :class:`.outputs.StagedDir` instead, which never mixes an old result with a new one."""
    out = resolve_out(out, default_stem)
    check_out_dir(out, force=force, inputs=inputs)
    out.mkdir(parents=True, exist_ok=True)
    return out


def resolve_out(out: Path | None, default_stem: str) -> Path:
    """``out``, or ``runs/<default_stem>-<timestamp>`` when it is None."""
    return _default_dir(default_stem) if out is None else out


def load_experiment_config(exp: registry.Experiment, path: Path | None) -> Any:
    """The experiment's config: its defaults, or built from a TOML/YAML file."""
    from ..io.config import from_mapping, load_config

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
    from ..experiments.base import ExperimentResult, write_outputs

    if not isinstance(result, ExperimentResult):
        raise TypeError(f"{what} returned {type(result).__name__}, expected ExperimentResult")
    metrics = out_dir / "metrics.json"
    if not metrics.exists() or metrics.stat().st_mtime < started - 1.0:
        write_outputs(result, out_dir)
    return result


def _write_config_used(out_dir: Path, config: Any, inputs: Sequence[Path] = ()) -> None:
    from ..io.config import dump_toml, to_mapping

    path = out_dir / "config-used.toml"
    if any(Path(p).resolve() == path.resolve() for p in inputs):
        return
    path.write_text(f"# configuration this run used (wmm-assist {__version__})\n" +
                    dump_toml(to_mapping(config)))  # fmt: skip


def _metrics_table(title: str, headlines: Sequence[Any], metrics: dict[str, Any]) -> Table:
    from ..experiments.base import ExperimentResult
    from ..report.report import ExperimentRun, flatten, fmt, fmt_value, headline_rows

    table = Table(title=title)
    for col in ("metric", "value", "paper", "goal", "status"):
        table.add_column(col, justify="right" if col in ("value", "paper") else "left")
    fake = ExperimentRun("", headlines, ExperimentResult("", metrics), Path("."), 0.0)
    shown = set()
    for row in headline_rows([fake]):
        style = {"met": "green", "short": "bold red", "variant: differs": "red"}.get(row.status, "")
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
        table.add_row(Text(key), Text(fmt_value(value)), "", "")
    return table


def _has(metrics: dict[str, Any], key: str) -> bool:
    from ..report.report import lookup

    try:
        lookup(metrics, key)
    except KeyError:
        return False
    return True


# -- run -------------------------------------------------------------------------------------
_NAMES = ", ".join(registry.EXPERIMENTS)


def _session(ctx: typer.Context) -> Session:
    obj = ctx.find_root().obj
    return obj if isinstance(obj, Session) else Session()


def _command_line(ctx: typer.Context, fallback: Sequence[str]) -> str:
    argv = _session(ctx).argv
    return "wmm-assist " + shlex.join(argv if argv is not None else list(fallback))
