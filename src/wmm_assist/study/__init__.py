"""Population studies: draw N simulated people from a prior, run a skill's scenarios for each
(on local processes or on Ray), and summarise every metric over the population.

Entry points: :func:`run_study` (the engine), :func:`~.cli.study_command` (the command line),
:class:`Study` / :class:`Goal` (what a study kind provides). See ``docs/study.md``.
"""

from .engine import load_study, run_study
from .seeds import DEFAULT_SEED, TUNING_SEEDS, population
from .spec import KINDS, Goal, PersonContext, Study, StudyError, get_study
from .summary import metric_stats, summarize

__all__ = [
    "DEFAULT_SEED",
    "KINDS",
    "TUNING_SEEDS",
    "Goal",
    "PersonContext",
    "Study",
    "StudyError",
    "get_study",
    "load_study",
    "metric_stats",
    "population",
    "run_study",
    "summarize",
]
