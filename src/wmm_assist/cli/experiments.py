"""``wmm-assist run`` and ``wmm-assist reproduce``: experiments, and the whole reproduction."""

from __future__ import annotations

import dataclasses
import json
import time
import traceback
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table
from rich.text import Text

from .. import __version__
from ..core.errors import WmmAssistError
from ..experiments import registry
from .app import (
    _NAMES,
    IncompleteReproductionError,
    _Bars,
    _check_result,
    _command_line,
    _metrics_table,
    _session,
    _stderr,
    _stdout,
    _write_config_used,
    app,
    apply_overrides,
    load_experiment_config,
    resolve_out,
)
from .outputs import StagedDir


@app.command()
def run(
    ctx: typer.Context,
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
        bool,
        typer.Option(
            "--force",
            help="Replace an existing --out directory (kept until the new one is complete).",
        ),
    ] = False,
) -> None:
    """Run one experiment and print its metrics."""
    exp = registry.get(name)
    cfg = apply_overrides(exp, load_experiment_config(exp, config), mass=mass, seed=seed)
    inputs = [config] if config else []
    command = _command_line(ctx, ["run", name])
    with StagedDir(resolve_out(out, name), force=force, inputs=inputs, command=command) as stage:
        out_dir = stage.path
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
        stage.done(name)
    out_dir = stage.final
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
        bool,
        typer.Option(
            "--force",
            help="Replace an existing --out directory (kept until the new one is complete).",
        ),
    ] = False,
) -> None:
    """Run every experiment and write report.md, report.html and metrics.json."""
    from ..report.report import ExperimentRun, RunInfo, write_metrics, write_report

    names = list(only) if only else registry.names()
    for n in names:
        registry.module_path(n)  # unknown names fail before anything runs
    command = _command_line(ctx, ["reproduce"] + (["--quick"] if quick else []))
    started = datetime.now().astimezone()
    runs: list[ExperimentRun] = []
    debug = _session(ctx).debug
    t_all = time.perf_counter()
    final = resolve_out(out, "reproduce")
    with StagedDir(final, force=force, command=command) as stage:
        out_dir = stage.path
        with _Bars(_stderr()) as bars:
            tasks = {n: bars.add(n) for n in names}
            for n in names:
                runs.append(_reproduce_one(n, out_dir / n, quick, bars, tasks[n], debug))
                stage.done(n)
        total = time.perf_counter() - t_all
        info = RunInfo(command, __version__, started, total, quick)
        write_metrics(out_dir, runs)
        write_report(out_dir, runs, info)
        (out_dir / "run.json").write_text(json.dumps(_run_doc(runs, info), indent=2) + "\n")
        stage.done("report")
    runs = [dataclasses.replace(r, out_dir=final / r.out_dir.name) for r in runs]  # moved
    md, page = final / "report.md", final / "report.html"
    console = _stdout()
    console.print(_headline_table(runs))
    console.print(Text(f"report: {md}  {page}"))
    failed = [r.name for r in runs if r.error]
    if failed:
        raise IncompleteReproductionError(
            f"{len(failed)} of {len(runs)} experiments did not run ({', '.join(failed)}); see {md}"
        )


def _reproduce_one(name: str, out_dir: Path, quick: bool, bars: _Bars, task: int, debug: bool):
    from ..report.report import ExperimentRun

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
    from ..report.report import fmt, headline_rows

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
