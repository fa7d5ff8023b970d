"""What the report shows for Fig 6: headline rows and notes (prose that reads the metrics)."""

from __future__ import annotations

from ..base import Headline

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


def notes(m: dict, before: tuple[float, float], after: tuple[float, float]) -> list[str]:
    """Goal misses and how the speeds were measured."""
    out = []
    if not m["proposed_speed_change"] < 0.0:
        out.append("the proposed VAC did not slow down after the lean (goal missed)")
    if not abs(m["conventional_speed_change"]) <= 0.05:
        out.append("the conventional VAC's speed changed by more than 5 % (goal missed)")
    out.append(
        "speeds are displacement / time over the windows "
        f"[{before[0]:g}, {before[1]:g}] s and [{after[0]:g}, {after[1]:g}] s; the simulated "
        "user slows down when the push exceeds their comfort force, so part of the proposed "
        "walker's slow-down is the user's response to the higher resistance"
    )
    return out
