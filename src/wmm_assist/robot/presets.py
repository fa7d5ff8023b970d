"""Named arm configurations, found with :func:`wmm_assist.robot.ik.solve_arm_ik` (OURS).

tests/test_robot_presets.py re-derives them, so they cannot drift from the model.
"""

from __future__ import annotations

import numpy as np

#: Gen3 "home" of the Menagerie model (kinova_gen3_7dof.md §5), rad
GEN3_HOME = (0.0, 0.26179939, 3.14159265, -2.26892803, 0.0, 0.95993109, 1.57079633)

#: Walker pose: handle-bar centre at (-0.45, 0, 0.95) m in {b}, behind the base where the user
#: stands, bar horizontal along y, sensor z pointing back toward the user (paper Fig 5a).
WALKER_TOOL_POS = (-0.45, 0.0, 0.95)
WALKER_TOOL_ROT = ((0.0, 0.0, -1.0), (0.0, -1.0, 0.0), (-1.0, 0.0, 0.0))
#: Of the arm's self-motion through that pose, the posture that bears the largest lean on the
#: handle (:func:`wmm_assist.robot.support.most_supportive_posture`: 73.8 N straight down at the
#: bar centre within the torque limits, rad; since 0.8.0). Continuous joints wrapped to (-pi, pi].
WALKER_ARM_Q = (
    -2.10924684,
    0.65596368,
    1.39772213,
    -1.72746946,
    -0.90563413,
    0.77074546,
    -1.59936568,
)
#: The walker posture of 0.1.0-0.7.0 (an IK solution from the Gen3 home): the same handle pose,
#: 47.1 N of support, less than the population's heaviest leaners put on it (docs/equations.md).
WALKER_ARM_Q_IK = (
    2.5647047739,
    0.08683904,
    3.7823136972,
    -1.7694424616,
    0.22723776,
    0.2783491495,
    2.8708516595,
)

#: Co-manipulation start (paper Fig 12a, "arm reaching forward"): attachment grip point at
#: (0.95, 0, 0.70) m in {b}, tool z pointing forward (horizontal attachment, paper Fig 5b).
COMANIP_TOOL_POS = (0.95, 0.0, 0.70)
COMANIP_TOOL_ROT = ((0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
COMANIP_ARM_Q = (
    -0.0154492715,
    0.7349048598,
    3.1705207138,
    -1.6418149243,
    0.0083361987,
    0.8058493054,
    1.5456278444,
)


def q_full(arm_q, base=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Generalised coordinates (10,) from a base pose (x, y, yaw) and arm angles (7,)."""
    return np.concatenate((np.asarray(base, dtype=float), np.asarray(arm_q, dtype=float)))
