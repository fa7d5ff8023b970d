"""Convergent motion generation: a stable LPV dynamical system learned from demonstrations.

``fit(demos, DSParams()) -> LpvDs``; ``LpvDs.velocity(x, goal)`` (one query),
``LpvDs.rollout(x0, goal, dt, max_time, tol)``, ``LpvDs.retargeted(goal, start)``,
``LpvDs.save`` / ``LpvDs.load``. Independent of the robot and of MuJoCo (numpy/scipy only).
See docs/equations.md, "Convergent motion generation (issue 16)".
"""

from .demos import Demonstration, as_demonstrations, bounding_box_diagonal
from .fit import DSParams, fit
from .lpv import fit_system_matrices, project_contracting
from .lyapunov import fit_lyapunov_matrix, lyapunov_cosines
from .model import LpvDs, minimal_rotation, with_min_speed

__all__ = [
    "DSParams",
    "Demonstration",
    "LpvDs",
    "as_demonstrations",
    "bounding_box_diagonal",
    "fit",
    "fit_lyapunov_matrix",
    "fit_system_matrices",
    "lyapunov_cosines",
    "minimal_rotation",
    "project_contracting",
    "with_min_speed",
]
