"""Set-up of the learning and personalisation experiments (Figs 7, 8, 10; Sec. 7.2, Table 1)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ...control.walker_vac import WalkerVacParams
from ...core.errors import ParameterError
from ...core.validation import positive
from ...learning.dmp.cooperative import CoopDmpParams
from ...learning.dmp.gait import GaitParams
from ...sim.people.walker_user import WalkerUserParams
from ...skills.walker import WalkerDmpOptions


@dataclass(frozen=True)
class DmpConfig:
    """Set-up of the learning and personalisation experiments (defaults: Sec. 7.2, Table 1).

    Parameters
    ----------
    user : WalkerUserParams
        The simulated user (fixed defaults: 0.1741 m/s, 2.25 s).
    learning_vac : WalkerVacParams
        Learning-phase admittance (Lambda = 40, Upsilon = 80).
    vac : WalkerVacParams
        The proposed VAC (used alone, and as ``xdot_f`` under the DMP).
    dmp : CoopDmpParams
        Algorithm 2 thresholds and barrier (Table 1).
    options : WalkerDmpOptions
        The DMP walker: default ``xf_path="follow"`` (issue 15: the user leads, the loop stable
        for the population) with the emergency brake; ``xf_path="attractor"`` is the paper's
        eq 17 (run beside it as ``*_no_sync`` and ``*_attractor``).
    gait : GaitParams
        Algorithm 1 (DMP of Table 1, automatic segmentation).
    demo_duration : float
        Length of each demonstration, s.
    demo_seeds : tuple of int
        One demonstration per seed (three in the paper).
    distance : float
        Distance each personalisation run covers, m (about 3.2 m in Fig 10).
    max_duration : float
        Upper bound of a personalisation run, s.
    seed : int
        Seed of the personalisation runs.
    compare_velocity_path : bool
        Also run the opt-in ``xf_path="velocity"`` reading (``dmp_alt_*`` metrics).
    compare_no_sync : bool
        When ``dmp.phase_sync`` is on (the default), also run the DMP with the paper-literal gait
        clock (``PhaseSyncParams.off()``): ``*_no_sync`` metrics (informational), and the phase
        sweep with and without the synchronisation.
    speed_change, change_time, change_gaits : float, float, int
        The follow test of issue 15: the DMP walker while the user's pace changes by
        ``+-speed_change`` at ``change_time`` s, run for ``change_gaits`` learned periods after
        it (``speed_tracking_error`` from the 4th gait; 0 skips it).
    phase_sweep : tuple of float
        Gait phases of the simulated user at t = 0 (fractions of a cycle, ``WalkerUserParams.
        gait_phase``) for which learning and personalisation are rerun: how much the reductions
        depend on the user's gait being in or out of phase with the cloned gait
        (``phase_sweep_*`` metrics, informational); ``()`` skips it.
    """

    user: WalkerUserParams = field(default_factory=WalkerUserParams)
    learning_vac: WalkerVacParams = field(default_factory=WalkerVacParams.learning_phase)
    vac: WalkerVacParams = field(default_factory=WalkerVacParams.paper)
    dmp: CoopDmpParams = field(default_factory=CoopDmpParams)
    options: WalkerDmpOptions = field(default_factory=lambda: WalkerDmpOptions(xf_path="follow"))
    gait: GaitParams = field(default_factory=GaitParams)
    demo_duration: float = 15.0
    demo_seeds: tuple[int, ...] = (1, 2, 3)
    distance: float = 3.2
    max_duration: float = 60.0
    seed: int = 10
    compare_velocity_path: bool = True
    compare_no_sync: bool = True
    phase_sweep: tuple[float, ...] = (0.25, 0.5, 0.75)
    speed_change: float = 0.3
    change_time: float = 8.0
    change_gaits: int = 8

    def __post_init__(self):
        sweep = tuple(float(f) for f in self.phase_sweep)
        if any(not 0.0 <= f < 1.0 for f in sweep):
            raise ParameterError("phase_sweep", self.phase_sweep, "fractions in [0, 1)")
        object.__setattr__(self, "phase_sweep", sweep)
        for name in ("demo_duration", "distance", "max_duration", "change_time"):
            positive(name, getattr(self, name))
        if not (0.0 <= self.speed_change < 1.0):
            raise ParameterError("speed_change", self.speed_change, "a fraction in [0, 1)")
        if (
            isinstance(self.change_gaits, bool)
            or not isinstance(self.change_gaits, int)
            or not (4 <= self.change_gaits <= 100)
        ):
            raise ParameterError("change_gaits", self.change_gaits, "an integer in [4, 100]")
        seeds = tuple(self.demo_seeds)
        if not seeds or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in seeds):
            raise ParameterError("demo_seeds", self.demo_seeds, "one or more integers >= 0")
        object.__setattr__(self, "demo_seeds", seeds)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", self.seed, "an integer >= 0")

    def quick(self) -> DmpConfig:
        """Short horizons for tests: 8 s demonstrations, 1.2 m personalisation runs."""
        return replace(
            self, demo_duration=8.0, distance=1.2, max_duration=20.0, phase_sweep=(),
            change_time=5.0, change_gaits=5,
        )  # fmt: skip


CONFIG_CLASS = DmpConfig
