"""Figure captions for the reproduction report: what each figure shows and what to look for.

:func:`caption` maps a figure file (by its stem, e.g. ``fig13_joint_torques``) to a
:class:`Caption` naming the paper's figure; files without an entry get a caption made from the
file name, so a new figure is never left out of the report.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Caption:
    """``paper``: the paper's figure ("Fig 13", "" for none); ``title``: one line; ``shows``:
    what is plotted; ``look_for``: what a reader should check."""

    paper: str
    title: str
    shows: str
    look_for: str

    def text(self) -> str:
        """The caption as one paragraph (plain text)."""
        head = f"{self.paper}: {self.title}." if self.paper else f"{self.title}."
        return f"{head} {self.shows} Look for: {self.look_for}"


_C = Caption
CAPTIONS: dict[str, Caption] = {
    "fig6_coupling": _C(
        "Fig 6",
        "Horizontal-vertical coupling of the variable admittance (eq 4)",
        "Top: the user's forces on the handles (f_x forward, f_z down when leaning) under the "
        "proposed and the conventional VAC; bottom: the walker's position over time.",
        "after the user leans harder at 9.8 s the proposed walker's position curve flattens "
        "(slower, the paper's theta_b < theta_a) while the conventional one keeps its slope.",
    ),
    "fig7_gaits": _C(
        "Fig 7",
        "Demonstrated walks and the gaits learned from them (Algorithm 1)",
        "(a) the three demonstrations' walker position with the detected gait boundaries (grey); "
        "(b) each gait's position relative to its start, and the DMP's learned stride.",
        "the gaits overlap closely and the learned stride runs through them; its period and mean "
        "speed are the headline figures (paper 2.25 s, 0.1741 m/s).",
    ),
    "fig8_attractors": _C(
        "Fig 8",
        "The cooperative DMP's moving attractor in the personalisation phase (eq 17)",
        "Top: the learned-pace trajectory, the user's VAC trajectory, the attractor g and the "
        "walker position (m); bottom: how far g leads the walker (m, left axis) and the VAC "
        "velocity x_f from the user's force (m/s, right axis).",
        "the walker follows g between the two 'spring origins'; x_f is non-zero only while "
        "the user pushes or pulls, and the lead g - m stays bounded (no run-away).",
    ),
    "fig10_compare": _C(
        "Fig 10",
        "VAC only vs cooperative DMP over the same distance",
        "Position, traction force f_x and power f_x v_x of the user, for the VAC-only walker "
        "and the cooperative DMP.",
        "both runs cover the same 3.2 m in about the same time, while the DMP run needs a much "
        "smaller force and power (paper: 17.9 -> 7.6 N, 5.63 -> 2.59 W peak).",
    ),
    "fig11_emergency": _C(
        "Fig 11",
        "Emergency handling: a stumble, walking on, letting go (Algorithm 2)",
        "Position, the handle forces with the 40 N thresholds, the switches Delta1 (contact) and "
        "Delta2 (emergency), and the walker speed.",
        "at the stumble (f_z beyond 40 N) Delta2 rises and the speed reaches zero within "
        "0.15 s; after the user lets go (Delta1 = 0) the walker comes to rest within 0.10 m.",
    ),
    "fig12_configurations": _C(
        "Fig 12",
        "WMM configuration before and after the null-space optimisation (eqs 6-9)",
        "Side (x-z) and top (x-y) views of the base outline and the arm's links, initial and "
        "optimised.",
        "the optimised arm folds its elbow under the load, like a person bracing against a "
        "vertical push, with the tool where it was (null-space motion only).",
    ),
    "fig13_joint_torques": _C(
        "Fig 13",
        "Joint torques holding 1 kg then 3 kg, initial vs optimised configuration",
        "Each joint's torque over time while payloads (shaded, labelled) hang at the tool; "
        "dashed lines: the 40 Nm limit of joints 1-4, dotted: 16 Nm of joints 5-7.",
        "in the initial configuration joint 2 reaches -40 Nm under 3 kg and the run stops "
        "(sag); in the optimised one every torque stays inside its limit.",
    ),
    "optimisation_history": _C(
        "",
        "Null-space optimisation of the force capability (eqs 6-9)",
        "The capability index sigma and its two terms over the optimisation, and the weighted "
        "joint torque (not in the paper, which shows only the end points in Fig 12).",
        "sigma rises and levels off; the weighted torque falls (the 1 kg headline reduction).",
    ),
    "fig15_demonstrations": _C(
        "Fig 15",
        "The demonstrations (one mass per figure)",
        "Tool displacement (x, y, z) and the demonstrator's force over time, with the automatic "
        "split into lift, carry and lower.",
        "the four demonstrations agree in shape; the split marks each step where the motion "
        "changes axis.",
    ),
    "fig16_lift_lower": _C(
        "Fig 16",
        "Lift and lower models, 1 kg (eqs 23-26)",
        "Top: demonstrated (dz, f_z) samples, the GMM's 2-sigma ellipses and f_est (eq 25). "
        "Bottom: each Gaussian's weighted contribution w_k(z) K_k (mu_k - z) to f_est "
        "(the paper's bottom row shows the weights w_k alone).",
        "f_est runs through the data. The least-squares stiffness K_k (eq 26) of a Gaussian with "
        "little weight over the data is ill-conditioned: it can be thousands of N/m of either "
        "sign (e.g. -12420 N/m); such Gaussians give large contributions of opposite sign that "
        "cancel in their sum (dashed, = f_est), so read the sum, not a single K_k.",
    ),
    "fig17_carry_gmm": _C(
        "Fig 17",
        "Carry models, 1 kg (eq 23)",
        "Demonstrated (displacement, velocity) samples for x and y with the GMM's 2-sigma "
        "ellipses.",
        "the Gaussians tile the velocity profile from rest to rest; GMR (eq 27) interpolates "
        "between their centres.",
    ),
    "fig18_reproduction": _C(
        "Fig 18",
        "Reproduction: tool trajectory with the co-carrier (1, 3, 5 kg)",
        "Tool displacement x, y, z over time; dashed: the targets 0.16 m, 0.9 m, -1.35 m.",
        "each step ends at its target within 7 % (the headline target error); the paper's "
        "reproduction stopped short in y for 1 and 3 kg (1.26, 1.31 m).",
    ),
    "fig19_forces": _C(
        "Fig 19",
        "The demonstrator's force, demonstrated vs reproduced (eq 25)",
        "Vertical force against |dz|, the distance moved since the step began: the lift moves "
        "up and the lower down, so |dz| puts both on one axis running from 0 at the step's "
        "start; grey: demonstrations, red: f_est during the reproduction.",
        "the red curve stays inside the demonstrations' band (the force MAE headline, paper "
        "<= 8.35 % of the support force).",
    ),
    "fig20_velocity_profiles": _C(
        "Fig 20",
        "Carry velocity against displacement (eq 27)",
        "Demonstrated and reproduced velocity for x and y against the carry displacement.",
        "the reproduced profile follows the demonstrations' bell shape and ends at rest at "
        "the target (the velocity MAE headline, paper <= 12.1 %).",
    ),
}

#: Caption of the per-experiment animation (``animation.gif`` / ``.png`` / ``.mp4``).
ANIMATION = _C(
    "",
    "Animation of the run",
    "Top-down view of the simulated run from the recording: the robot base (box and heading), "
    "the arm's tool, the person and the object; the arrow is the force at the handle (or tool), "
    "scaled as in the legend.",
    "the robot and the person move together; the force arrow grows when the person pushes, "
    "leans or stumbles.",
)


def caption(path: str | Path) -> Caption:
    """The caption of a figure file (by stem; animations by their ``animation`` prefix)."""
    stem = Path(path).stem
    if stem in CAPTIONS:
        return CAPTIONS[stem]
    if stem.startswith("animation"):
        return ANIMATION
    return Caption("", stem.replace("_", " "), "", "")
