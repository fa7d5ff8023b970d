"""The report's "Where this departs from the paper" section.

Fixed departures (simulation instead of the lab, and the design choices documented in
docs/equations.md) plus what the table shows: each paper-literal variant's verdict, and the
informational figures that differ from the paper's by more than :data:`DIFFER`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

DIFFER = 0.25  # relative difference above which an informational figure is listed

#: (topic, text, heading in docs/equations.md)
FIXED: tuple[tuple[str, str, str], ...] = (
    (
        "Simulation",
        "the robot is a MuJoCo model of the mecanum base and Kinova Gen3 and the people "
        "are simulated (sim/people), not the paper's prototype and participants; absolute forces, "
        "powers and torques therefore differ, the goals are the paper's relative figures",
        "The simulated lab",
    ),
    (
        "Emergency brake",
        "on an emergency (Delta2) the forward command ramps to zero at the base's "
        "protective-stop deceleration; Algorithm 2's barrier alone stops the walker asymptotically "
        "(its own row in the table)",
        'Algorithm 2 steps 7-10, "fast stoppage ... when an emergency happens" -> emergency brake',
    ),
    (
        "Release re-anchoring",
        "when the user lets go the attractor is re-anchored at the walker "
        "(g = m); Algorithm 2 step 5 literally freezes g and the walker closes the tracking error "
        "(its own row in the table)",
        "Drift after release (Algorithm 2 step 5)",
    ),
    (
        "Gait phase synchronisation",
        "the cloned gait's clock is synchronised to the user's gait; "
        "without it (the paper-literal clock) the two stay out of phase (their own rows in the table)",
        "Figs 7, 8, 10 -> `experiments/walker_dmp/`",
    ),
    (
        "Fig 16",
        "the bottom row shows each Gaussian's weighted force contribution "
        "w_k K_k (mu_k - z) instead of the bare weights w_k, because the least-squares stiffness of "
        "a Gaussian with little weight is ill-conditioned",
        "eq 26",
    ),
)


def equations_doc() -> Path | None:
    """docs/equations.md of the source tree, when the package runs from one."""
    path = Path(__file__).resolve().parents[3] / "docs" / "equations.md"
    return path if path.is_file() else None


def _rel_diff(paper: float, measured: float) -> float:
    return abs(measured - paper) / max(abs(paper), 1e-12)


def items(rows: Sequence) -> list[str]:
    """The section's bullet points (plain text) for the table ``rows`` (report.Row)."""
    out = [f"{topic}: {text} (docs/equations.md, \u201c{heading}\u201d)."
           for topic, text, heading in FIXED]  # fmt: skip
    for r in rows:
        if r.variant and r.measured is not None and r.paper is not None:
            verdict = "reaches" if r.status.endswith("as paper") else "misses"
            out.append(f"{r.experiment}: {r.label} = {_num(r.measured, r.unit)} {verdict} the "
                       f"paper's {_num(r.paper, r.unit)} (goal {r.goal}).")  # fmt: skip
    differ = [r for r in rows if not r.variant and r.status == "info" and r.paper is not None
              and r.measured is not None and _rel_diff(r.paper, r.measured) > DIFFER]  # fmt: skip
    if differ:
        listed = "; ".join(
            f"{r.experiment} {r.label}: {_num(r.measured, r.unit)} vs {_num(r.paper, r.unit)}"
            for r in differ
        )
        out.append(
            f"Informational figures more than {DIFFER:.0%} from the paper's (no goal: they depend "
            f"on the robot's and the people's absolute properties): {listed}."
        )
    return out


def _num(v: float, unit: str = "") -> str:
    return f"{v:.4g}" + ("" if unit in ("", "1") else f" {unit}")
