"""Find the experiments of Section 7 by the names ``wmm-assist run NAME`` uses.

:data:`EXPERIMENTS` maps each command-line name to the package that implements it
(``experiments/<name>/``: ``config``, ``run``, ``metrics``, ``headlines``; its ``__init__``
re-exports ``run``, ``CONFIG_CLASS``, ``HEADLINES`` and, where there is one, ``simulate_model``).
A package is imported only when asked for (:func:`get`), so one missing or broken experiment
never stops the others from running. What a module must provide is described in :mod:`.base`; the config class
is found as, in this order, the module attribute ``CONFIG_CLASS`` (or ``Config``), the type
annotation of ``run``'s first parameter, or the one frozen dataclass of the module whose name
ends in ``Config``.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from ..core.errors import ParameterError, WmmAssistError
from .base import Headline

#: Command-line name -> package path, in the order ``wmm-assist reproduce`` runs them.
EXPERIMENTS: dict[str, str] = {
    "walker-coupling": "wmm_assist.experiments.walker_coupling",
    "walker-dmp": "wmm_assist.experiments.walker_dmp",
    "walker-emergency": "wmm_assist.experiments.walker_emergency",
    "capability": "wmm_assist.experiments.capability",
    "comanip": "wmm_assist.experiments.comanip",
}


class ExperimentUnavailableError(WmmAssistError):
    """An experiment's module is not installed, or lacks part of the experiment contract."""

    exit_code = 6


@dataclass(frozen=True)
class Experiment:
    """One experiment, resolved from its module.

    Attributes
    ----------
    name : str
        The command-line name (e.g. ``"walker-dmp"``).
    module : module
        The imported module.
    config_class : type
        Its frozen config dataclass; ``config_class()`` is the paper's set-up.
    headlines : tuple of Headline
        The rows it contributes to the reproduction table.
    run : callable
        ``run(config, out_dir, *, quick=False, progress=None) -> ExperimentResult``.
    """

    name: str
    module: ModuleType
    config_class: type
    headlines: tuple[Headline, ...]
    run: Callable[..., Any]


def names() -> list[str]:
    """The registered experiment names, in reproduction order."""
    return list(EXPERIMENTS)


def module_path(name: str) -> str:
    """The module path registered for ``name``.

    Raises
    ------
    ParameterError
        ``name`` is not registered (the message lists the registered names).
    """
    try:
        return EXPERIMENTS[name]
    except KeyError:
        raise ParameterError("experiment", name, "one of " + ", ".join(EXPERIMENTS)) from None


def get(name: str) -> Experiment:
    """Import and check the experiment registered as ``name``.

    Raises
    ------
    ParameterError
        Unknown name.
    ExperimentUnavailableError
        Its module does not exist (yet), or it has no ``run`` / config class.
    """
    path = module_path(name)
    try:
        module = importlib.import_module(path)
    except ModuleNotFoundError as exc:
        # Only the experiment's own module (or its package) being absent is "unavailable";
        # a missing import inside an existing module is a bug and keeps its traceback.
        if exc.name is None or not (exc.name == path or path.startswith(exc.name + ".")):
            raise
        raise ExperimentUnavailableError(
            f"experiment {name!r} is not available: module {path} is not installed"
        ) from exc
    run = getattr(module, "run", None)
    if not callable(run):
        raise ExperimentUnavailableError(f"experiment {name!r}: module {path} has no run()")
    config_class = find_config_class(module)
    headlines = tuple(getattr(module, "HEADLINES", ()))
    for h in headlines:
        if not isinstance(h, Headline):
            raise ExperimentUnavailableError(
                f"experiment {name!r}: HEADLINES holds {h!r}, expected Headline entries"
            )
    return Experiment(name, module, config_class, headlines, run)


def available() -> list[str]:
    """Names whose module can be imported right now (others are skipped)."""
    out = []
    for name in EXPERIMENTS:
        try:
            get(name)
        except ExperimentUnavailableError:
            continue
        out.append(name)
    return out


def find_config_class(module: ModuleType) -> type:
    """The config dataclass of an experiment module (see the module docstring for the order).

    Raises
    ------
    ExperimentUnavailableError
        No config dataclass can be found.
    """
    for attr in ("CONFIG_CLASS", "Config"):
        cls = getattr(module, attr, None)
        if _is_dataclass_type(cls):
            return cls
    run = getattr(module, "run", None)
    if run is not None:
        try:
            hints = typing.get_type_hints(run)
        except Exception:  # unresolved forward references: fall through to the scan
            hints = {}
        params = list(inspect.signature(run).parameters)
        if params and _is_dataclass_type(hints.get(params[0])):
            return hints[params[0]]
    found = [
        obj
        for key, obj in vars(module).items()
        if key.endswith("Config")
        and _is_dataclass_type(obj)
        and getattr(obj, "__module__", None) == module.__name__
    ]
    if len(found) == 1:
        return found[0]
    raise ExperimentUnavailableError(
        f"module {module.__name__} has no config dataclass (set CONFIG_CLASS, or annotate the "
        f"first parameter of run()); candidates: {[c.__name__ for c in found] or '(none)'}"
    )


def _is_dataclass_type(obj: Any) -> bool:
    return isinstance(obj, type) and dataclasses.is_dataclass(obj)


def config_fields(cls: type) -> Sequence[str]:
    """Names of the fields ``cls.__init__`` takes."""
    return [f.name for f in dataclasses.fields(cls) if f.init]
