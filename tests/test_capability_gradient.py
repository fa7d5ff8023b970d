"""The fast analytic capability gradient against its direct transcription (robot/capability.py)."""

import numpy as np
import pytest

from wmm_assist.robot import WmmModel
from wmm_assist.robot.capability import CapabilityParams, ForceCapability, _spd3_solve2
from wmm_assist.robot.presets import COMANIP_ARM_Q, q_full

MODEL = WmmModel(None, "attachment")
Q0 = q_full(COMANIP_ARM_Q)


@pytest.mark.parametrize("u", [(0.0, 0.0, 1.0), (0.6, 0.0, 0.8), (0.0, -1.0, 0.0)])
def test_gradient_equals_the_tensor_form(u):
    cap = ForceCapability(MODEL, CapabilityParams(u=u))
    rng = np.random.default_rng(21)
    for _ in range(60):
        q = Q0.copy()
        q[:3] = rng.normal(0.0, 1.0, 3)
        q[3:] += rng.normal(0.0, 0.6, 7)
        g, ref = cap.gradient(q), cap._gradient_reference(q)
        assert g.shape == (7,)
        np.testing.assert_allclose(g, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_spd3_solve_matches_lapack_and_falls_back():
    rng = np.random.default_rng(4)
    for _ in range(50):
        B = rng.normal(size=(3, 3))
        A = B @ B.T + 0.1 * np.eye(3)
        b = rng.normal(size=3)
        x, y = _spd3_solve2(A, b)
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(y, np.linalg.solve(A, np.linalg.solve(A, b)), rtol=1e-11)
    # indefinite: the Cholesky pivots fail, LAPACK's LU answers
    A = np.diag([1.0, -2.0, 3.0])
    x, y = _spd3_solve2(A, np.array([1.0, 1.0, 1.0]))
    np.testing.assert_allclose(x, [1.0, -0.5, 1.0 / 3.0], rtol=1e-15)
    np.testing.assert_allclose(y, [1.0, 0.25, 1.0 / 9.0], rtol=1e-15)
    with pytest.raises(np.linalg.LinAlgError):
        _spd3_solve2(np.zeros((3, 3)), np.ones(3))
