"""Seeds of a population study: each person's parameters and simulation depend only on
(study seed, person index), never on the population size or on which worker runs them.

Two ranges are kept apart (see ``docs/study.md``): :data:`TUNING_SEEDS` are the seeds on which
controller parameters may be chosen; every other seed, and in particular :data:`DEFAULT_SEED`,
draws an evaluation population that was never tuned on.
"""

from __future__ import annotations

import numpy as np

#: The seed ``wmm-assist study`` uses unless told otherwise: an evaluation population.
DEFAULT_SEED = 0

#: Seeds reserved for tuning controllers (choose gains on these, report on others).
TUNING_SEEDS = range(1000, 2000)


def population(seed: int) -> str:
    """``"tuning"`` for a seed in :data:`TUNING_SEEDS`, else ``"evaluation"``."""
    return "tuning" if int(seed) in TUNING_SEEDS else "evaluation"


def prior_rng(seed: int, person: int) -> np.random.Generator:
    """The generator that draws person ``person``'s parameters from the prior."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(person), 1]))


def sim_seed(seed: int, person: int) -> int:
    """Person ``person``'s simulation seed (a uint32)."""
    return int(np.random.SeedSequence([int(seed), int(person), 2]).generate_state(1)[0])
