"""The walker's modes, their default admittances and the cooperative-DMP options."""

from __future__ import annotations

from dataclasses import dataclass, field

from ...control.walker_vac import WalkerVacParams
from ...core.errors import ParameterError
from ...core.validation import positive
from ...learning.dmp.follower import FollowerParams
from ...safety.limits import EMERGENCY_DECEL
from ...safety.stop import StopState

MODES = ("vac", "conventional", "learning", "dmp")
#: Planar rows of the 6-row WMM Jacobian: linear x, linear y, angular z.
PLANAR_ROWS = (0, 1, 5)
#: ``guard_mode`` log codes: 0 running (or soft start), 1 braking, 2 stopped (latched).
MODE_CODES = {
    StopState.RUNNING: 0.0,
    StopState.RESUMING: 0.0,
    StopState.BRAKING: 1.0,
    StopState.LATCHED: 2.0,
}
_MODE_NAMES = {0.0: "running", 1.0: "stopping", 2.0: "stopped"}
#: Where the VAC's ``xdot_f`` enters the cooperative DMP (see :class:`WalkerDmpOptions`).
XF_PATHS = ("follow", "attractor", "velocity")
_ZERO4 = (0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class WalkerDmpOptions:
    """How the walker runs the cooperative DMP (mode ``"dmp"``).

    Parameters
    ----------
    emergency_brake : bool
        ``True`` (default): an emergency stops the walker along the safety layer's brake
        profile. ``False``: the DMP's barrier of eq 18 alone (the paper's Algorithm 2 as
        printed; use with ``WalkerSafetyParams(falls_check=False)``, module docstring).
    emergency_decel : float
        Kept for compatibility: the brake's deceleration is the safety layer's
        (``WalkerSafetyParams.brake.decel_linear``, default :data:`EMERGENCY_DECEL`); a value
        here overrides it for this controller (> 0 m/s^2).
    anchor_on_release : bool
        When contact is lost (``Delta1`` falls without an emergency) re-anchor the DMP at its
        position, ``g = m`` and ``n = 0``, so the walker does not close the tracking error
        ``g - m`` after the user lets go (default ``True``: the paper's stated intent, "the
        walker would not be activated if no force was detected"). ``False``: Algorithm 2 step 5
        literally (``g_dot = 0``, g kept), the walker travels on by the tracking error.
    xf_path : {"follow", "attractor", "velocity"}
        ``"follow"`` (issue 15; the default of the experiments and studies, ``DmpConfig``):
        the user leads; the forward command is
        :class:`~wmm_assist.learning.dmp.follower.SpeedFollower`'s (an assist admittance, the
        online estimate of the user's speed and the DMP's phase-synchronised gait ripple scaled
        to it; stable with margin for the population, :mod:`.stability`). ``"attractor"``
        (eq 17 as printed; this class's default, kept for compatibility: its loop has almost no
        margin and it drives on a lean without a push): ``g_dot = m_dot_ave + xdot_f``.
        ``"velocity"`` (opt-in reading of Fig 8): the DMP follows ``g_dot = m_dot_ave`` and
        ``xdot_f`` is added to its command while ``Delta1 = 1``.
    follower : FollowerParams
        Parameters of the ``"follow"`` path.
    """

    emergency_brake: bool = True
    emergency_decel: float = EMERGENCY_DECEL
    anchor_on_release: bool = True
    xf_path: str = "attractor"
    follower: FollowerParams = field(default_factory=FollowerParams)

    def __post_init__(self):
        positive("emergency_decel", self.emergency_decel)
        for name in ("emergency_brake", "anchor_on_release"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(name, getattr(self, name), "True or False")
        if self.xf_path not in XF_PATHS:
            raise ParameterError("xf_path", self.xf_path, f"one of {list(XF_PATHS)}")
        if not isinstance(self.follower, FollowerParams):
            raise ParameterError("follower", self.follower, "a FollowerParams")


def default_vac_params(mode: str) -> WalkerVacParams:
    """The VAC each mode uses by default (Sec. 7.2)."""
    if mode == "conventional":
        return WalkerVacParams.conventional()
    if mode == "learning":
        return WalkerVacParams.learning_phase()
    return WalkerVacParams.paper()
