"""What the report shows for Sec 7.3 co-manipulation: headline rows and notes per mass."""

from __future__ import annotations

import math

from ..base import Headline


def _h(mass: str, key: str, label: str, paper, unit: str, goal: str, check=None) -> Headline:
    return Headline(f"{mass}.{key}", f"{label} ({mass})", paper, unit, goal, check)


HEADLINES: list[Headline] = []
for _m in ("1kg", "3kg", "5kg"):
    HEADLINES.append(_h(_m, "target_error_max_rel", "largest relative target error", 0.07, "",
                        "<= 0.07", lambda v: v <= 0.07))  # fmt: skip
    HEADLINES.append(_h(_m, "force_mae_rel", "force MAE / max support force", 0.0835, "",
                        "<= 0.0835", lambda v: v <= 0.0835))  # fmt: skip
    HEADLINES.append(_h(_m, "velocity_mae_rel", "carry velocity MAE / max commanded", 0.121, "",
                        "<= 0.121", lambda v: v <= 0.121))  # fmt: skip
_PAPER_REACHED = {
    "1kg": (0.16, 0.9, -1.26, 0.16),
    "3kg": (0.16, 0.9, -1.31, 0.16),
    "5kg": (0.156, 0.848, -1.35, 0.156),
}
for _m, _v in _PAPER_REACHED.items():
    for _k, _p in zip(("lift_reached_m", "carry_reached_x_m", "carry_reached_y_m",
                       "lower_reached_m"), _v, strict=True):  # fmt: skip
        HEADLINES.append(_h(_m, _k, _k.replace("_", " "), _p, "m", "(informational)"))
HEADLINES.append(_h("5kg", "force_mae_N", "force MAE", 2.84, "N", "(informational)"))
HEADLINES.append(_h("1kg", "velocity_mae_mps", "carry velocity MAE", 0.0057, "m/s",
                    "(informational)"))  # fmt: skip


def _per_step(errors) -> str:
    """``{'lift': 0.0240368..., ...}`` as ``lift 0.024, ...`` (a note is read, not parsed)."""
    if isinstance(errors, dict):
        return ", ".join(f"{k} {_number(v)}" for k, v in errors.items())
    return str(errors)


def _number(v) -> str:
    return f"{v:.3f}" if isinstance(v, float) else str(v)


def notes(notes: list[str], key: str, m: dict) -> None:
    if not m["target_error_max_rel"] <= 0.07:
        notes.append(f"{key}: a target was missed by more than 7 % "
                     f"({_per_step(m['target_error_rel'])}; step ends "
                     f"{_per_step(m['step_end'])})")  # fmt: skip
    elif not m["target_error_max_rel"] <= 0.02:
        notes.append(
            f"{key}: targets within 7 % but not the 2 % aim ({_per_step(m['target_error_rel'])})"
        )
    if not m["force_mae_rel"] <= 0.0835:
        notes.append(
            f"{key}: force MAE {m['force_mae_N']:.2f} N ({m['force_mae_rel']:.3f} of the peak "
            f"support, {m['force_mae_step']}) above the paper's 8.35 %"
        )
    if not m.get("velocity_mae_rel", math.inf) <= 0.121:
        notes.append(f"{key}: carry velocity MAE {m.get('velocity_mae_rel'):.3f} of the max "
                     "commanded velocity, above the paper's 12.1 %")  # fmt: skip
    hold, mass = m.get("holdable_alone_kg", math.nan), m.get("object_mass_kg", math.nan)
    if hold < mass:
        notes.append(f"{key}: the arm could not hold the object alone if the co-carrier let go "
                     f"(it holds {hold:.2f} kg at the start pose; event comanip:capacity, "
                     "docs/safety.md)")  # fmt: skip
    if m.get("fault"):
        notes.append(f"{key}: the reproduction stopped on a fault: {m['fault']}")
