"""``wmm-assist config show|check``: experiment configurations."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from .. import __version__
from ..experiments import registry
from .app import (
    _NAMES,
    config_app,
    load_experiment_config,
)


@config_app.command("show")
def config_show(
    experiment: Annotated[str, typer.Argument(help=f"Experiment: {_NAMES}.")],
) -> None:
    """Print an experiment's default configuration as TOML (loads back identically)."""
    from ..io.config import dump_toml, to_mapping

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
