"""The ``wmm-assist`` command. :mod:`.app` holds the app, the session and the shared helpers;
each command group lives in its own module, registered on import."""

from . import bag, config, experiments, models, robot, serve, study  # noqa: F401  (register)
from .app import (
    IncompleteReproductionError,
    ParameterError,
    WmmAssistError,
    app,
    apply_overrides,
    load_experiment_config,
    main,
    prepare_out_dir,
)
from .outputs import Interrupted, OutputExistsError, StagedDir

__all__ = [
    "IncompleteReproductionError",
    "Interrupted",
    "OutputExistsError",
    "StagedDir",
    "ParameterError",
    "WmmAssistError",
    "app",
    "apply_overrides",
    "load_experiment_config",
    "main",
    "prepare_out_dir",
]
