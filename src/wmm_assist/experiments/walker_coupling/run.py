"""Fig 6: run the proposed and the conventional VAC through the same walk with a lean.

The simulated user walks with the walker and at ``lean_time`` (9.8 s) leans harder (the base
vertical load ramps to ``lean_load``, 35 N). The mean speed (displacement over time, i.e. the
slope theta of the position trajectory) is taken over ``[speed_from, lean_time]`` and over
``[lean_time + settle, duration]``. Goals: the proposed walker slows down, the conventional
one keeps its speed within 5 %.
"""

from __future__ import annotations

import time
from pathlib import Path

from ...io.config import to_mapping
from ...report import figures_walker as figs
from ..base import ExperimentResult, Progress, write_outputs
from ..walker_lab import WalkerLab, sub_progress
from .config import CouplingConfig
from .headlines import notes as make_notes
from .metrics import coupling_metrics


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
    before, after = config.windows()
    metrics = coupling_metrics(recs, before, after)
    notes = make_notes(metrics, before, after)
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
