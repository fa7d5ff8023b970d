"""What the report shows for Sec. 7.3 (Figs 12-13): headline rows and notes."""

from __future__ import annotations

from ..base import Headline
from .config import CapabilityConfig

HEADLINES: list[Headline] = [
    Headline("weighted_torque_reduction", "weighted joint torque reduction at 1 kg", 0.265, "",
             ">= 0.265", lambda v: v >= 0.265),
    Headline("saturated_3kg_initial", "3 kg saturates a joint, initial configuration", 1.0, "",
             "true", lambda v: bool(v)),
    Headline("held_3kg_final", "3 kg held, optimised configuration", 1.0, "", "true",
             lambda v: bool(v)),
    Headline("max_torque_1kg_initial_Nm", "peak joint torque, 1 kg, initial", 35.31, "Nm",
             "(informational)"),
    Headline("max_torque_3kg_final_Nm", "peak joint torque, 3 kg, optimised", 37.22, "Nm",
             "(informational)"),
    Headline("weighted_torque_1kg_initial_Nm", "weighted joint torque, 1 kg, initial", 1.182,
             "Nm", "(informational)"),
    Headline("weighted_torque_1kg_final_Nm", "weighted joint torque, 1 kg, optimised", 0.869,
             "Nm", "(informational)"),
]  # fmt: skip


def notes(cfg: CapabilityConfig, m: dict, quick: bool) -> list[str]:
    notes = [
        f"optimisation: k_N = {cfg.k_n:g} (paper 0.07; time scale only), "
        f"{m['opt_time_s']:.1f} s, converged = {m['opt_converged']}; base moved "
        f"{m['base_displacement_m']:.3f} m; tool drift max {m['tool_drift_max_m']:.2e} m",
        "weighted torques: static model (J_p^T m g at the payload point); *_sim_Nm: simulator "
        "torque increments (steady payload minus before)",
    ]
    if quick:
        notes.append("quick run: time-scaled optimisation, short holds")
    return notes
