"""The ``study`` command group: ``wmm-assist study walker|comanip --users N --seed S --out DIR
[--backend local|ray] [--address ADDR] [--config F] [--resume] [--workers W]``.

:data:`study_app` is a typer app to mount (``app.add_typer(study_app, name="study")``);
:func:`study_command` is the function behind every kind. ``python -m wmm_assist.study`` runs
the group on its own.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from ..core.errors import WmmAssistError
from .seeds import DEFAULT_SEED, TUNING_SEEDS

study_app = typer.Typer(
    help="Population studies: N simulated people drawn from a prior, every metric summarised.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def study_command(
    kind: str,
    users: int,
    seed: int = DEFAULT_SEED,
    out: Path = Path("study"),
    backend: str = "local",
    address: str | None = None,
    config: Path | None = None,
    resume: bool = False,
    workers: int | None = None,
    progress: bool = True,
    console: Console | None = None,
    worst: int = 5,
) -> dict[str, Any]:
    """Run a study and print where its files are and how its goals fare; returns the summary."""
    from ..io.config import load_config
    from .engine import run_study

    console = console or Console(stderr=True)
    settings = load_config(config) if config is not None else {}
    summary = run_study(
        kind,
        users,
        seed,
        out,
        backend=backend,
        address=address,
        resume=resume,
        workers=workers,
        progress=progress,
        config=settings,
        n_worst=worst,
    )
    table = Table(title=f"{kind} study: {summary['n_people']} people, seed {seed}")
    for col in ("metric", "goal", "actual", "status"):
        table.add_column(col)
    for g in summary["goals"]:
        status = {True: "[green]met", False: "[red]NOT met", None: "not computed"}[g["met"]]
        actual = "-" if g["actual"] is None else f"{g['actual']:.4g}"  # inf printed as inf
        table.add_row(g["metric"], f"{g['stat']} {g['op']} {g['value']:g}", actual, status)
    console.print(table)
    console.print(
        f"{summary['n_failed_people']} failed people; {summary['seconds']:.1f} s; "
        f"results in {out}/results.parquet, report in {out}/report.html"
    )
    return summary


_Users = Annotated[int, typer.Option("--users", "-n", help="Number of people (>= 1).")]
_Seed = Annotated[
    int,
    typer.Option(
        help=f"Population seed (default {DEFAULT_SEED}: evaluation; "
        f"{TUNING_SEEDS.start}-{TUNING_SEEDS.stop - 1} are for tuning).",
    ),
]
_Out = Annotated[Path, typer.Option("--out", "-o", help="Output directory (new, or --resume).")]
_Backend = Annotated[str, typer.Option(help="local (processes) or ray.")]
_Address = Annotated[str | None, typer.Option(help="Ray cluster address to join (ray backend).")]
_Config = Annotated[Path | None, typer.Option(help="TOML/YAML file: prior and scenario settings.")]
_Resume = Annotated[bool, typer.Option("--resume", help="Continue an interrupted study in --out.")]
_Workers = Annotated[int | None, typer.Option(help="Processes / Ray CPUs (default: all cores).")]
_Progress = Annotated[bool, typer.Option("--progress/--no-progress", help="Show a progress bar.")]
_Worst = Annotated[
    int, typer.Option(help="Worst people re-run with recordings saved for the report.")
]


def _command(kind: str, hidden: bool = False):
    def command(
        users: _Users = 100,
        seed: _Seed = DEFAULT_SEED,
        out: _Out = Path(f"study-{kind}"),
        backend: _Backend = "local",
        address: _Address = None,
        config: _Config = None,
        resume: _Resume = False,
        workers: _Workers = None,
        progress: _Progress = True,
        worst: _Worst = 5,
    ) -> None:
        study_command(
            kind, users, seed, out, backend, address, config, resume, workers, progress, worst=worst
        )

    command.__doc__ = {
        "walker": "Walker users: learn from their own walks, then VAC, DMP, speed change, pause, "
        "turn, stumble, letting go.",
        "comanip": "Co-manipulation: demonstrations, learning, reproduction per step.",
        "synthetic": "A mass-spring-damper population that checks the engine.",
    }[kind]
    study_app.command(kind, hidden=hidden)(command)


_command("walker")
_command("comanip")
_command("synthetic", hidden=True)


def main(argv: list[str] | None = None) -> int:
    """Run :data:`study_app`; a :class:`WmmAssistError` is one ``error:`` line and its code."""
    try:
        study_app(args=argv, standalone_mode=False)
    except WmmAssistError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    except Exception as exc:  # click usage errors
        import click

        if isinstance(exc, click.ClickException):
            exc.show()
            return exc.exit_code
        raise
    return 0
