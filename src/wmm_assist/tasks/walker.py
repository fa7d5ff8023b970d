"""The smart-walker task (Secs 4.2, 5, 7.2): VAC, the cooperative DMP and eq 2 on the base.

One tick of :class:`WalkerController` (measurement in, command out):

1. the F/T sample ``wrench_world`` (6,) (world frame, at the sensor origin, tool weight removed,
   applied-to-robot, z up) is rotated into the base frame by the base yaw:
   ``(f_x, f_y) = R(yaw)^T (f_wx, f_wy)``, ``f_z``, ``tau_z`` unchanged;
2. :class:`~wmm_assist.control.safety.SafetyGuard` checks it (NaN, range, staleness) and runs the
   walker VAC (eqs 4-5) -> ``(v_x, v_y, omega_z)`` in the base frame;
3. mode ``"dmp"``: the forward speed is replaced by the cooperative DMP's (Algorithm 2,
   eqs 15-19) ``m_dot = CooperativeDmp.step(dt, xdot_f=v_x, f_x, f_z).m_dot``; when the guard
   reports a sensor fault its stop ramp wins and the DMP restarts from the measured position
   once the guard resumes;
4. the handle's planar velocity in the world ``x_dot = (R(yaw) (v_x, v_y), omega_z)`` is mapped
   by eq 2, ``v = J^+ x_dot`` with ``W = diag(I_4, 0_7)`` and ``J`` the rows (x, y, yaw) of the
   WMM Jacobian at the ``"tool"`` frame, to the wheel rates ``v[:4]``; the arm rates are exactly
   zero (Sec. 7.2).

Modes: ``"vac"`` (the proposed VAC, with vertical coupling), ``"conventional"`` (the same VAC
without G_xz, G_yz), ``"learning"`` (learning-phase admittance Lambda = 40, Upsilon = 80) and
``"dmp"`` (proposed VAC + cooperative DMP).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from ..control.safety import Fault, Mode, SafetyGuard, SafetyLimits
from ..control.walker_vac import WalkerVac, WalkerVacParams
from ..errors import ParameterError, RecordingError
from ..io.recording import Recording
from ..io.schema import validate_recording
from ..learning.coop_dmp import CoopDmpParams, CooperativeDmp
from ..learning.gait import GaitParams, learn_gait
from ..learning.gait_model import GaitModel
from ..robot.model import WmmModel
from ..robot.pinv import WeightedPinv, base_only_weights
from ..sim.robot_iface import Command, RobotState

MODES = ("vac", "conventional", "learning", "dmp")
#: Planar rows of the 6-row WMM Jacobian: linear x, linear y, angular z.
PLANAR_ROWS = (0, 1, 5)
MODE_CODES = {Mode.RUNNING: 0.0, Mode.STOPPING: 1.0, Mode.STOPPED: 2.0}
FAULT_CODES = {f: float(i) for i, f in enumerate(Fault)}


def default_vac_params(mode: str) -> WalkerVacParams:
    """The VAC each mode uses by default (Sec. 7.2)."""
    if mode == "conventional":
        return WalkerVacParams.conventional()
    if mode == "learning":
        return WalkerVacParams.learning_phase()
    return WalkerVacParams.paper()


class WalkerController:
    """The walker task as a controller: ``reset()``, ``step(dt, state) -> Command``.

    Parameters
    ----------
    mode : {"vac", "conventional", "learning", "dmp"}
    vac_params : WalkerVacParams, optional
        Default per mode (:func:`default_vac_params`).
    limits : SafetyLimits, optional
        Default :meth:`SafetyLimits.walker`; ``velocity_max`` also bounds the DMP's command.
    model : GaitModel, optional
        The learned gait; required for ``mode="dmp"``.
    dmp_params : CoopDmpParams, optional
        Algorithm 2 thresholds and Table 1 barrier parameters (defaults).
    robot_model : WmmModel, optional
        Kinematic model for the Jacobian (default ``WmmModel(end_effector="walker")``).

    Attributes
    ----------
    events : list of (t, name, detail)
        Guard faults and DMP emergencies (the simulation runner logs them).
    """

    def __init__(
        self,
        mode: str = "vac",
        *,
        vac_params: WalkerVacParams | None = None,
        limits: SafetyLimits | None = None,
        model: GaitModel | None = None,
        dmp_params: CoopDmpParams | None = None,
        robot_model: WmmModel | None = None,
    ):
        if mode not in MODES:
            raise ParameterError("mode", mode, f"one of {list(MODES)}")
        if mode == "dmp" and not isinstance(model, GaitModel):
            raise ParameterError("model", model, "a GaitModel (required for mode='dmp')")
        self.mode = mode
        self.vac_params = vac_params if vac_params is not None else default_vac_params(mode)
        self.limits = limits if limits is not None else SafetyLimits.walker()
        if len(self.limits.velocity_max) != 3:
            raise ParameterError("limits.velocity_max", self.limits.velocity_max, "3 entries")
        self.vac = WalkerVac(self.vac_params)
        self.guard = SafetyGuard(self.vac, self.limits)
        self.model = model
        self.dmp = CooperativeDmp(model, dmp_params) if mode == "dmp" else None
        self.robot_model = robot_model or WmmModel(end_effector="walker")
        self._pinv = WeightedPinv(base_only_weights())
        self._vmax = self.limits.velocity_max
        self.events: list[tuple[float, str, str]] = []
        self.reset()

    def reset(self) -> None:
        """Back to rest: VAC, guard and DMP reset; the DMP re-anchors at the next step."""
        self.guard.reset()
        self.events = []
        self._dmp_anchor = True
        self._ramp_v0 = 0.0
        self._ramp_t = 0.0
        self._seen_sample = False
        self._origin: tuple[float, float, float] | None = None
        self._last_mode = Mode.RUNNING
        self._last_delta2 = 0
        nan = math.nan
        self._sig = {
            "fx_base": nan, "fy_base": nan, "fz_base": nan, "tz_base": nan,
            "vac_vx": 0.0, "vac_vy": 0.0, "vac_wz": 0.0,
            "cmd_vx": 0.0, "cmd_vy": 0.0, "cmd_wz": 0.0,
            "guard_mode": 0.0, "guard_fault": 0.0,
            "dmp_m": nan, "dmp_m_dot": nan, "dmp_g": nan, "dmp_kappa": nan,
            "dmp_delta1": nan, "dmp_delta2": nan, "dmp_barrier": nan,
        }  # fmt: skip

    def progress(self, q) -> float:
        """Forward progress (m) of the base along its heading at the first step (world)."""
        if self._origin is None:
            return 0.0
        x0, y0, yaw0 = self._origin
        return (float(q[0]) - x0) * math.cos(yaw0) + (float(q[1]) - y0) * math.sin(yaw0)

    def signals(self) -> dict[str, float]:
        """Log columns: base-frame wrench (N, N m), VAC output and command (m/s, rad/s), guard
        mode (0 running, 1 stopping, 2 stopped) and fault code, DMP state (NaN unless dmp)."""
        return dict(self._sig)

    def step(self, dt: float, state: RobotState) -> Command:
        """One control tick from the robot's state; the command is always finite."""
        q = state.q
        yaw = float(q[2])
        if self._origin is None:
            self._origin = (float(q[0]), float(q[1]), yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        w = state.wrench_world
        if w is None or state.wrench is None:
            if not self._seen_sample:
                # the sensor has not delivered its first sample yet: stand still, no fault
                self._sig["guard_mode"] = MODE_CODES[Mode.STOPPED]
                return Command(wheel_rates=np.zeros(4), arm_rates=np.zeros(7))
            wrench = (math.nan,) * 4
            stamp = math.nan
        else:
            self._seen_sample = True
            fwx, fwy = float(w[0]), float(w[1])
            # yaw torque about the handle-bar centre (the tool frame), not the sensor origin
            p_s = self.robot_model.fk(q, "ft_sensor")[0]
            rx = float(state.tool_pos[0] - p_s[0])
            ry = float(state.tool_pos[1] - p_s[1])
            tz = float(w[5]) - (rx * fwy - ry * fwx)
            wrench = (c * fwx + s * fwy, -s * fwx + c * fwy, float(w[2]), tz)
            stamp = float(state.wrench.stamp)
        t = float(state.t)
        cmd = self.guard.step(dt, wrench, t, stamp)
        vx, vy, wz = cmd.velocity
        sig = self._sig
        sig["vac_vx"], sig["vac_vy"], sig["vac_wz"] = vx, vy, wz
        if cmd.mode is not self._last_mode:
            self.events.append((t, f"guard:{cmd.mode.value}", cmd.reason.value))
            self._last_mode = cmd.mode
        if self.dmp is not None:
            vx = self._dmp_step(dt, t, q, cmd, vx, wrench)
        vm0, vm1, vm2 = self._vmax
        vx = min(max(vx, -vm0), vm0)
        sig["fx_base"], sig["fy_base"], sig["fz_base"], sig["tz_base"] = wrench
        sig["cmd_vx"], sig["cmd_vy"], sig["cmd_wz"] = vx, vy, wz
        sig["guard_mode"] = MODE_CODES[cmd.mode]
        sig["guard_fault"] = FAULT_CODES[cmd.reason]
        wheels = self._wheels(q, (c * vx - s * vy, s * vx + c * vy, wz))
        return Command(wheel_rates=wheels, arm_rates=np.zeros(7))

    def _dmp_step(self, dt: float, t: float, q, cmd, vx: float, wrench) -> float:
        dmp = self.dmp
        sig = self._sig
        if cmd.mode is not Mode.RUNNING:
            # the guard's stop wins: a linear ramp from the last forward command to zero in the
            # guard's stop_time; the DMP restarts from the measured position on resume
            if not self._dmp_anchor:
                self._dmp_anchor = True
                self._ramp_v0 = self._sig["cmd_vx"]
                self._ramp_t = 0.0
            self._ramp_t += dt
            vx = self._ramp_v0 * max(0.0, 1.0 - self._ramp_t / self.limits.stop_time)
            sig["dmp_m"] = self.progress(q)
            sig["dmp_m_dot"] = vx
            sig["dmp_delta1"] = 0.0
            sig["dmp_delta2"] = 0.0
            sig["dmp_barrier"] = 0.0
            return vx
        if self._dmp_anchor:
            dmp.reset(self.progress(q))
            self._dmp_anchor = False
        out = dmp.step(dt, vx, wrench[0], wrench[2])
        if out.delta2 != self._last_delta2:
            name = "dmp:emergency" if out.delta2 else "dmp:released"
            self.events.append((t, name, out.reason))
            self._last_delta2 = out.delta2
        sig["dmp_m"] = out.m
        sig["dmp_m_dot"] = out.m_dot
        sig["dmp_g"] = out.g
        sig["dmp_kappa"] = out.kappa
        sig["dmp_delta1"] = float(out.delta1)
        sig["dmp_delta2"] = float(out.delta2)
        sig["dmp_barrier"] = out.barrier
        v = out.m_dot
        return v if math.isfinite(v) else 0.0

    def _wheels(self, q, x_dot) -> np.ndarray:
        """Eq 2 on the base: wheel rates (4,) rad/s for the handle's planar velocity (world)."""
        J = self.robot_model.jacobian(q, "tool")[PLANAR_ROWS, :]
        v = self._pinv.solve(J, np.asarray(x_dot, dtype=float))
        wheels = v[:4].copy()
        if not np.all(np.isfinite(wheels)):  # unreachable for a finite J; never send NaN
            wheels[:] = 0.0
        return wheels


def learn_from_recordings(
    recordings: Recording | str | Path | Iterable[Recording | str | Path],
    params: GaitParams | None = None,
) -> GaitModel:
    """Algorithm 1 from learning-phase recordings (Recordings or CSV/Parquet paths).

    Each recording is validated as a walker recording (``t``, ``base_x`` or ``tool_x``, ``fx``,
    ``fz`` present and finite, ``t`` increasing) and passed to
    :func:`~wmm_assist.learning.gait.learn_gait`.

    Raises
    ------
    RecordingError
        No recordings, or one that fails validation.
    LearningError
        Too few gaits found.
    """
    if isinstance(recordings, Recording | str | Path):
        items: Sequence = [recordings]
    else:
        items = list(recordings)
    if not items:
        raise RecordingError("no recordings given to learn the walker gait from")
    recs = []
    for item in items:
        rec = item if isinstance(item, Recording) else Recording.load(item)
        recs.append(validate_recording(rec, kind="walker", purpose="to learn the walker gait"))
    return learn_gait(recs, params)


def load_model(path: str | Path) -> GaitModel:
    """Read a gait model written by :meth:`GaitModel.save` (``wmm-assist sim walker``)."""
    return GaitModel.load(path)


MODEL_CLASS = GaitModel

__all__ = [
    "MODEL_CLASS",
    "MODES",
    "load_model",
    "WalkerController",
    "default_vac_params",
    "learn_from_recordings",
]
