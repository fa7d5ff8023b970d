"""The co-manipulation metrics of the study: one definition, the experiment's
(:mod:`wmm_assist.experiments.comanip.step_metrics`)."""

from ..experiments.comanip.step_metrics import (  # noqa: F401  (the study's names)
    STEPS,
    reached_by_skill,
    step_error_rel,
    step_vectors,
    target_errors,
)
