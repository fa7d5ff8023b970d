"""Admittance control (paper Sec. 4.2, 7.1, 7.2).

- :mod:`.admittance`: classical admittance, eq 3, exact zero-order-hold discretisation.
- :mod:`.walker_vac`: walker variable admittance, eqs 4-5, with vertical coupling.
- :mod:`.orientation`: PD orientation hold (log-map error), Sec. 7.1.

Controllers follow one pattern: built from a frozen, validated parameter dataclass;
``reset()``; ``step(dt, measurement) -> command``. The admittance controllers take and return
plain sequences (tuples of floats) -- cheaper than small numpy arrays at 3-6 channels; wrap with
``np.asarray`` where an array is needed. Wrenches are those the person applies to the robot, in
the named frame, z up (leaning on walker handles gives f_z < 0).
"""

from .admittance import Admittance, AdmittanceParams, zoh_matrices
from .orientation import OrientationHold, OrientationHoldParams, check_rotation, so3_exp, so3_log
from .walker_vac import CouplingAxis, VacAxis, WalkerVac, WalkerVacParams

__all__ = [
    "Admittance",
    "AdmittanceParams",
    "CouplingAxis",
    "OrientationHold",
    "OrientationHoldParams",
    "VacAxis",
    "WalkerVac",
    "WalkerVacParams",
    "check_rotation",
    "so3_exp",
    "so3_log",
    "zoh_matrices",
]
