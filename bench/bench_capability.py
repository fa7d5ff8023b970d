"""Force-capability benchmarks: ``capability_grad`` (analytic grad_{q_m} sigma of eqs 7-8 at one
q) and, for context, ``capability_grad_fd`` (the same by central differences, 14 cost
evaluations through MuJoCo's Jacobian and RNE) and ``capability_nullspace_step`` (one step of
the eq 6 + eq 9 controller: pose error, Jacobian, gradient, solve).
"""

from __future__ import annotations

import numpy as np

from harness import Case
from wmm_assist.robot import WmmModel
from wmm_assist.robot.capability import ForceCapability, NullSpaceCapabilityController
from wmm_assist.robot.presets import COMANIP_ARM_Q, q_full


def cases() -> list[Case]:
    model = WmmModel(None, "attachment")
    cap = ForceCapability(model)
    rng = np.random.default_rng(0)
    q0 = q_full(COMANIP_ARM_Q)
    qs = [q0 + np.concatenate((np.zeros(3), 0.05 * rng.normal(size=7))) for _ in range(64)]
    it = iter(range(10**12))

    def grad():
        return cap.gradient(qs[next(it) & 63])

    def grad_fd():
        return cap.gradient_fd(qs[next(it) & 63])

    ctl = NullSpaceCapabilityController(cap)
    ctl.step(0.01, q0)  # latch the tool pose

    def ns_step():
        return ctl.step(0.01, qs[next(it) & 63])

    return [
        Case("capability_grad", grad),
        Case("capability_grad_fd", grad_fd, repeats=500),
        Case("capability_nullspace_step", ns_step, repeats=1000),
    ]
