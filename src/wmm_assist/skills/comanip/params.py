"""Parameters of the co-manipulation controller: whole-body control and reproduction."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ...control.admittance import AdmittanceParams
from ...control.orientation import OrientationHoldParams
from ...core.errors import ParameterError
from ...core.validation import finite_array, in_range, nonnegative, positive
from ...safety.comanip import ToolForceParams, TorqueSaturationParams
from ...safety.guard import AXIA80_RANGE
from ...safety.input import FrozenSignalParams, SensorRangeParams, StalenessParams
from .capacity import CarryCapacityParams


@dataclass(frozen=True)
class ComanipSafetyParams:
    """The co-manipulation monitors (docs/safety.md): sensor range on the force channels
    (Axia80, strict at the range: the paper's 1.6 m object drives the 20 N m torque channels
    into clipping in normal carries, so their flag is logged, not a stop), staleness (50 ms),
    frozen signal (50 ms), tool force (150 N, steps of 60 N), joint torque saturation (0.98 of
    the limit while the joint fails to follow its command by 0.05 rad/s: ``torque`` in
    demonstrations, for 8 s, since the simulated demonstrators stall joint 1 or 2 at its limit
    for up to about 6 s in demonstrations that succeed; ``torque_reproduction`` while the robot
    drives the task, for 1 s, about three times the longest stall of the 40 tuning people's
    reproductions, 0.35 s), the
    joint acceleration limit of the command (rad/s^2; the wheels use the base's
    13.1 rad/s^2) and the check before a carry that the arm could hold the object alone
    (``capacity``, :mod:`.capacity`; default: refuse a carry it could not)."""

    range: SensorRangeParams = field(
        default_factory=lambda: SensorRangeParams(AXIA80_RANGE, margin=1.0)
    )
    staleness: StalenessParams = field(default_factory=StalenessParams)
    frozen: FrozenSignalParams = field(default_factory=FrozenSignalParams)
    tool_force: ToolForceParams = field(default_factory=ToolForceParams)
    torque: TorqueSaturationParams = field(
        default_factory=lambda: TorqueSaturationParams(hold_time=8.0)
    )
    torque_reproduction: TorqueSaturationParams = field(
        default_factory=lambda: TorqueSaturationParams(hold_time=1.0)
    )
    joint_accel_max: float = 20.0
    capacity: CarryCapacityParams = field(default_factory=CarryCapacityParams)

    def __post_init__(self):
        kinds = {"range": SensorRangeParams, "staleness": StalenessParams,
                 "frozen": FrozenSignalParams, "tool_force": ToolForceParams,
                 "torque": TorqueSaturationParams, "torque_reproduction": TorqueSaturationParams,
                 "capacity": CarryCapacityParams}  # fmt: skip
        for name, cls in kinds.items():
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(name, getattr(self, name), f"a {cls.__name__}")
        positive("joint_accel_max", self.joint_accel_max)


@dataclass(frozen=True)
class ControlParams:
    """Parameters of :class:`ComanipController` shared by both modes (SI units).

    Attributes
    ----------
    admittance : AdmittanceParams
        Eq 3 for x, y, z (Sec 7.3: Lambda = diag(100, 100, 200), Upsilon = diag(200, 200, 400),
        Gamma = 0).
    orientation : OrientationHoldParams
        PD gains of the orientation hold.
    position_gain : float
        1/s. Holding an axis (not under admittance or GMR): ``x_dot = position_gain (x_ref - x)``.
    tracking_gain : float
        1/s. The admittance velocity is integrated into a position reference ``x_ref`` and the
        tool is servoed to it: ``x_dot = v_adm + tracking_gain (x_ref - x)`` (0: the plain
        velocity admittance of eq 3; the arm's deflection under load is then left uncorrected).
    posture_gain : float
        1/s. Null-space return of the arm joints to the configuration at the first step,
        ``v_N += posture_gain [0_4; q_m0 - q_m]`` (keeps the arm from stretching out over a long
        whole-body carry; 0 disables it).
    linear_speed_max : float
        Norm limit of the commanded tool linear velocity, m/s.
    table : bool
        Emulate a support surface under the object at the start height (the object starts and
        ends on a table in the lab; the simulator has none, its robot holds the object from
        t = 0). While the admittance position is on the table, downward force is the table's
        static load and is not passed to the admittance, and the position cannot go below it.
    null_space : bool
        Add the force-capability velocity v_N of eq 9 (robot/capability.py) in eq 6.
    wheel_weight : float or None
        Diagonal of eq 6's ``W`` for the four wheel rates (the arm joints get 1). None (default):
        ``1 / r_w^2``, i.e. ``W = I_11`` with the wheels measured by their rim speed (m/s) and
        the joints in rad/s (see docs/equations.md: with literal rad/s wheels the
        minimum-norm solution leaves a 1.6 m carry almost entirely to the arm).
    stop_time : float
        s; on a bad measurement the joint/wheel command ramps linearly to zero over this time
        (default 0.09 s: commanded standstill within 100 ms of the fault, as the walker's
        brake profile; the direction of every rate is kept on the way down).
    velocity_scale : float
        Fraction (0, 1] of the wheel and joint velocity limits the command may reach (the whole
        command is scaled uniformly, so the task direction is kept).
    safety : ComanipSafetyParams
        The safety monitors and the command's rate limits (docs/safety.md).
    """

    admittance: AdmittanceParams = field(default_factory=AdmittanceParams.demonstration)
    orientation: OrientationHoldParams = field(default_factory=OrientationHoldParams)
    position_gain: float = 3.0
    tracking_gain: float = 1.0
    posture_gain: float = 1.0
    linear_speed_max: float = 0.5
    table: bool = True
    null_space: bool = True
    wheel_weight: float | None = None
    stop_time: float = 0.09
    velocity_scale: float = 0.9
    safety: ComanipSafetyParams = field(default_factory=ComanipSafetyParams)

    def __post_init__(self):
        if not isinstance(self.admittance, AdmittanceParams) or self.admittance.n_axes != 3:
            raise ParameterError("admittance", self.admittance, "an AdmittanceParams of 3 axes")
        if not isinstance(self.orientation, OrientationHoldParams):
            raise ParameterError("orientation", self.orientation, "an OrientationHoldParams")
        nonnegative("position_gain", self.position_gain)
        nonnegative("tracking_gain", self.tracking_gain)
        nonnegative("posture_gain", self.posture_gain)
        positive("linear_speed_max", self.linear_speed_max)
        positive("stop_time", self.stop_time)
        if self.wheel_weight is not None:
            positive("wheel_weight", self.wheel_weight)
        in_range("velocity_scale", self.velocity_scale, 0.0, 1.0, low_open=True)
        if not isinstance(self.safety, ComanipSafetyParams):
            raise ParameterError("safety", self.safety, "a ComanipSafetyParams")


@dataclass(frozen=True)
class ReproductionParams:
    """How a learned :class:`ComanipModel` is reproduced (SI units).

    Attributes
    ----------
    targets : tuple of 4 floats or None
        ``(lift dz, carry dx, carry dy, lower |dz|)`` in m; None: the model's (the mean
        demonstrated displacements). Sec 7.3 uses (0.16, 0.9, -1.35, 0.16).
    reach_tolerance : float
        A step's target counts as reached when the distance to it (the norm of the remaining
        displacement) is within this fraction of the step's length (the norm of its target).
    onset_fraction : float
        Lift/lower: the step's clock starts when the displacement exceeds this fraction of the
        target (the robot waits for the user before that).
    timeout_factor : float
        A step also ends (logged fallback "timeout") when its clock exceeds this times the
        longest demonstration of the step (Sec 7.3: "the number of iterations outstretched the
        demonstration samples' length").
    wait_max : float
        s; a lift or lower that has not started after this long is abandoned (robot holds).
    accel_max : float
        m/s^2; the step's motion (the learned dynamical system's velocity) is rate limited to
        this acceleration norm (the DS leaves a start at cruising speed).
    compliance : float
        [0, 1]; gain of the eq-3 admittance velocity, driven by the measured force minus the
        payload's static load, added to the lift/lower motion in z (0: stiff, the motion alone).
    min_speed : float
        m/s (>= 0); until the target is reached, the step's DS velocity is scaled up to at least
        this speed (0: the DS as learned). A positive scaling keeps the DS's Lyapunov function
        decreasing, so the motion still converges, and reaches the tolerance in finite time
        instead of creeping towards it (docs/equations.md, "Finite-time arrival").
    """

    targets: tuple[float, float, float, float] | None = None
    reach_tolerance: float = 0.01
    onset_fraction: float = 0.03
    timeout_factor: float = 1.5
    wait_max: float = 15.0
    accel_max: float = 0.3
    compliance: float = 1.0
    min_speed: float = 0.03

    def __post_init__(self):
        if self.targets is not None:
            t = finite_array("targets", self.targets, (4,))
            if t[0] <= 0 or t[3] <= 0 or math.hypot(t[1], t[2]) < 1e-3:
                raise ParameterError(
                    "targets", self.targets, "(lift > 0, dx, dy with |(dx, dy)| > 0, lower > 0) m"
                )
            object.__setattr__(self, "targets", tuple(float(v) for v in t))
        in_range("reach_tolerance", self.reach_tolerance, 0.0, 0.2, low_open=True)
        in_range("onset_fraction", self.onset_fraction, 0.0, 0.5, low_open=True)
        positive("timeout_factor", self.timeout_factor)
        positive("wait_max", self.wait_max)
        positive("accel_max", self.accel_max)
        in_range("compliance", self.compliance, 0.0, 1.0)
        in_range("min_speed", self.min_speed, 0.0, 0.2)
