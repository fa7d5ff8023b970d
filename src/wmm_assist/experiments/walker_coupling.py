"""Fig 6: the proposed VAC (vertical coupling G_xz) against the conventional VAC (Sec. 7.2).

The simulated user walks with the walker and at ``lean_time`` (9.8 s) leans harder (the base
vertical load ramps to ``lean_load``, 35 N). The mean speed (displacement over time, i.e. the
slope theta of the position trajectory) is taken over ``[speed_from, lean_time]`` and over
``[lean_time + settle, duration]``. Goals: the proposed walker slows down, the conventional
one keeps its speed within 5 %.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..control.walker_vac import WalkerVacParams
from ..core.errors import ParameterError
from ..core.validation import positive
from ..io.config import to_mapping
from ..report import figures_walker as figs
from ..sim.people.walker_user import WalkerUserParams
from .base import ExperimentResult, Headline, Progress, write_outputs
from .walker_common import WalkerLab, arm_rates_max, sub_progress, window_speed


@dataclass(frozen=True)
class CouplingConfig:
    """Set-up of the Fig 6 comparison (defaults: Sec. 7.2).

    Parameters
    ----------
    user : WalkerUserParams
        The simulated user (fixed defaults).
    proposed, conventional : WalkerVacParams
        The two controllers (paper parameters; the conventional one without G_xz, G_yz).
    lean_time : float
        When the user starts leaning harder, s.
    lean_load : float
        Vertical load they lean with afterwards, N.
    lean_ramp : float
        Duration of the load ramp, s.
    duration : float
        Length of each run, s.
    speed_from : float
        Start of the "before" window (skips the start-up), s.
    settle : float
        Time after ``lean_time`` before the "after" window starts, s.
    seed : int
    """

    user: WalkerUserParams = field(default_factory=WalkerUserParams)
    proposed: WalkerVacParams = field(default_factory=WalkerVacParams.paper)
    conventional: WalkerVacParams = field(default_factory=WalkerVacParams.conventional)
    lean_time: float = 9.8
    lean_load: float = 35.0
    lean_ramp: float = 0.5
    duration: float = 20.0
    speed_from: float = 3.0
    settle: float = 2.5
    seed: int = 0

    def __post_init__(self):
        for name in ("lean_time", "lean_load", "duration", "speed_from", "settle"):
            positive(name, getattr(self, name))
        if not 0.0 <= self.lean_ramp <= self.settle:
            raise ParameterError("lean_ramp", self.lean_ramp, f"in [0, settle={self.settle}] s")
        if not self.speed_from < self.lean_time:
            raise ParameterError("speed_from", self.speed_from, f"< lean_time={self.lean_time}")
        if not self.lean_time + self.settle + 1.0 <= self.duration:
            raise ParameterError(
                "duration",
                self.duration,
                f">= lean_time + settle + 1 = {self.lean_time + self.settle + 1.0} s",
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", self.seed, "an integer >= 0")

    def quick(self) -> CouplingConfig:
        """Short horizons for tests (same physics)."""
        return replace(self, lean_time=4.5, duration=9.0, speed_from=2.0, settle=2.0)


CONFIG_CLASS = CouplingConfig

HEADLINES: list[Headline] = [
    Headline(
        "proposed_speed_change", "proposed VAC: relative speed change after leaning", None, "1",
        "< 0 (slower)", lambda v: v < 0.0,
    ),
    Headline(
        "conventional_speed_change", "conventional VAC: relative speed change after leaning",
        None, "1", "|change| <= 0.05", lambda v: abs(v) <= 0.05,
    ),
    Headline("proposed_speed_before_mps", "proposed VAC: speed before 9.8 s", None, "m/s", "info"),
    Headline("proposed_speed_after_mps", "proposed VAC: speed after leaning", None, "m/s", "info"),
]  # fmt: skip


def run(
    config: CouplingConfig | None = None,
    out_dir: Path | str = "walker-coupling",
    *,
    quick: bool = False,
    progress: Progress | None = None,
) -> ExperimentResult:
    """Run both controllers through the same walk; write metrics, series and Fig 6."""
    config = config or CouplingConfig()
    if quick:
        config = config.quick()
    out_dir = Path(out_dir)
    wall = time.perf_counter()
    lab = WalkerLab()
    tl = [(config.lean_time, "lean", {"load": config.lean_load, "duration": config.lean_ramp})]
    recs = {}
    for k, (name, vac, mode) in enumerate(
        (("proposed", config.proposed, "vac"), ("conventional", config.conventional, "vac"))
    ):
        ctrl = lab.controller(mode, vac_params=vac)
        recs[name] = lab.run(
            ctrl, config.user, tl, duration=config.duration, seed=config.seed,
            progress=sub_progress(progress, 0.45 * k, 0.45 * (k + 1), f"{name} VAC"),
            metadata={"experiment": "walker-coupling", "controller": name},
        )  # fmt: skip
    before = (config.speed_from, config.lean_time)
    after = (config.lean_time + config.settle, config.duration)
    metrics: dict[str, float] = {}
    for name, rec in recs.items():
        v0 = window_speed(rec, *before)
        v1 = window_speed(rec, *after)
        metrics[f"{name}_speed_before_mps"] = v0
        metrics[f"{name}_speed_after_mps"] = v1
        metrics[f"{name}_speed_change"] = (v1 - v0) / v0 if v0 else math.nan
    metrics["arm_rate_max_radps"] = max(arm_rates_max(r) for r in recs.values())
    notes = []
    if not metrics["proposed_speed_change"] < 0.0:
        notes.append("the proposed VAC did not slow down after the lean (goal missed)")
    if not abs(metrics["conventional_speed_change"]) <= 0.05:
        notes.append("the conventional VAC's speed changed by more than 5 % (goal missed)")
    notes.append(
        "speeds are displacement / time over the windows "
        f"[{before[0]:g}, {before[1]:g}] s and [{after[0]:g}, {after[1]:g}] s; the simulated "
        "user slows down when the push exceeds their comfort force, so part of the proposed "
        "walker's slow-down is the user's response to the higher resistance"
    )
    if progress is not None:
        progress(0.92, "figures")
    fig = figs.fig6_coupling(
        recs["proposed"], recs["conventional"], config.lean_time, out_dir / "fig6_coupling.png"
    )
    notes.append(f"wall time {time.perf_counter() - wall:.1f} s")
    result = ExperimentResult(
        name="walker-coupling",
        metrics=metrics,
        series=recs,
        figures=[fig],
        notes=notes,
        config={**to_mapping(config), "quick": quick},
    )
    write_outputs(result, out_dir)
    if progress is not None:
        progress(1.0, "done")
    return result
