"""The smart-walker task (Secs 4.2, 5, 7.2): VAC, the cooperative DMP and eq 2 on the base.

One tick of :class:`WalkerController` (measurement in, command out; it never raises on bad
data):

1. the F/T sample ``wrench_world`` (6,) (world frame, at the sensor origin, tool weight removed,
   applied-to-robot, z up) is rotated into the base frame by the base yaw:
   ``(f_x, f_y) = R(yaw)^T (f_wx, f_wy)``, ``f_z``, ``tau_z`` about the handle-bar centre; a
   malformed sample, a NaN joint state or an unusable kinematic state reach the safety layer as
   such (never an exception);
2. :class:`~wmm_assist.safety.walker.WalkerSafety` checks it (input validity, range, staleness,
   frozen signal, bias drift, hands-on and the hands-off timeout, fall and misuse patterns,
   measured motion; docs/safety.md) and decides whether a person holds the walker;
3. while the safety layer runs, the walker VAC (eqs 4-5) gives ``(v_x, v_y, omega_z)`` in the
   base frame from the wrench, or from a zero wrench while the hands are off; mode ``"dmp"``:
   the forward speed is the cooperative DMP's (Algorithm 2, eqs 15-19), whose contact
   (``Delta1``) is the safety layer's hands-on decision and whose emergency (``Delta2``) is the
   safety layer's latched emergency;
4. the command of every mode passes :class:`~wmm_assist.safety.motion.WalkerMotionLimits`
   (per-axis speed and acceleration, and the wheels: ``max |wheels| <= 13.1 rad/s``); while the
   safety layer is stopped the command is its declared brake profile (all axes, direction
   kept, zero within 100 ms), latched until a reset (:meth:`WalkerController.request_reset`,
   or the re-grip gesture), after which it restarts from rest with a soft start;
5. the handle's planar velocity in the world ``x_dot = (R(yaw) (v_x, v_y), omega_z)`` is mapped
   by eq 2, ``v = J^+ x_dot`` with ``W = diag(I_4, 0_7)`` and ``J`` the rows (x, y, yaw) of the
   WMM Jacobian at the ``"tool"`` frame, to the wheel rates ``v[:4]``; the arm rates are exactly
   zero (Sec. 7.2).

Emergency brake (mode ``"dmp"``, :class:`WalkerDmpOptions`): ``emergency_brake=False`` is the
paper's Algorithm 2 as printed (the DMP's barrier of eq 18 alone stops the walker) and is only
meaningful with the fall patterns of the safety layer switched off
(``WalkerSafetyParams(falls_check=False)``); it is kept for the paper-literal variant.

Modes: ``"vac"`` (the proposed VAC, with vertical coupling), ``"conventional"`` (the same VAC
without G_xz, G_yz), ``"learning"`` (learning-phase admittance Lambda = 40, Upsilon = 80) and
``"dmp"`` (proposed VAC + cooperative DMP).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ...control.walker_vac import VacAxis, WalkerVac, WalkerVacParams
from ...core.errors import ParameterError
from ...core.types import Command, RobotState
from ...core.validation import positive
from ...learning.dmp.cooperative import CoopDmpParams, CooperativeDmp
from ...learning.dmp.follower import SpeedFollower
from ...learning.dmp.gait_model import GaitModel
from ...robot.base_ik import BaseOnlyIK
from ...robot.model import WmmModel
from ...robot.support import support_capacity
from ...safety.falls import UserProfile
from ...safety.limits import EMERGENCY_DECEL
from ...safety.supervisor import FAULT_CODES
from ...safety.walker import WalkerSafety, WalkerSafetyParams
from .dmp_mode import DmpModeSteps
from .learner import (
    MODEL_CLASS,
    _gait_peak_speed,
    learn_from_recordings,
    learn_user_profile,
    load_model,
)
from .options import (
    _MODE_NAMES,
    _ZERO4,
    MODE_CODES,
    MODES,
    XF_PATHS,
    WalkerDmpOptions,
    default_vac_params,
)


class WalkerController(DmpModeSteps):
    """The walker task as a controller: ``reset()``, ``step(dt, state) -> Command``.

    Parameters
    ----------
    mode : {"vac", "conventional", "learning", "dmp"}
    vac_params : WalkerVacParams, optional
        Default per mode (:func:`default_vac_params`).
    model : GaitModel, optional
        The learned gait; required for ``mode="dmp"``.
    dmp_params : CoopDmpParams, optional
        Algorithm 2 and Table 1 barrier parameters (defaults).
    robot_model : WmmModel, optional
        Kinematic model for the Jacobian (default ``WmmModel(end_effector="walker")``).
    dmp_options : WalkerDmpOptions, optional
    safety : WalkerSafetyParams, optional
        The safety layer (default: every monitor on, docs/safety.md).
    profile : UserProfile, optional
        The user's normal handle forces from the learning walks
        (:func:`learn_user_profile`): the fall patterns' thresholds are set from them.
    dt : float
        Nominal control period (s) for the safety layer's windows (default 0.01).

    Attributes
    ----------
    events : list of (t, name, detail)
        Safety faults (``safety:<code>``, detail ``"<monitor>: ..."``), resets, stop-state
        changes (``guard:<state>``) and DMP emergencies (the simulation runner logs them).
    safety : WalkerSafety
    """

    def __init__(
        self,
        mode: str = "vac",
        *,
        vac_params: WalkerVacParams | None = None,
        model: GaitModel | None = None,
        dmp_params: CoopDmpParams | None = None,
        robot_model: WmmModel | None = None,
        dmp_options: WalkerDmpOptions | None = None,
        safety: WalkerSafetyParams | None = None,
        profile: UserProfile | None = None,
        dt: float = 0.01,
    ):
        if mode not in MODES:
            raise ParameterError("mode", mode, f"one of {list(MODES)}")
        if mode == "dmp" and not isinstance(model, GaitModel):
            raise ParameterError("model", model, "a GaitModel (required for mode='dmp')")
        self.mode = mode
        self.vac_params = vac_params if vac_params is not None else default_vac_params(mode)
        self.vac = WalkerVac(self.vac_params)
        self.model = model
        opts = dmp_options if isinstance(dmp_options, WalkerDmpOptions) else None
        if mode == "dmp" and opts is not None and opts.xf_path == "follow":
            dp = dmp_params or CoopDmpParams()
            lead = opts.follower.sync_lead
            dmp_params = replace(dp, phase_sync=replace(dp.phase_sync, reference_lead=lead))
        self.dmp = CooperativeDmp(model, dmp_params) if mode == "dmp" else None
        self.dmp_options = dmp_options if dmp_options is not None else WalkerDmpOptions()
        if not isinstance(self.dmp_options, WalkerDmpOptions):
            raise ParameterError("dmp_options", dmp_options, "a WalkerDmpOptions")
        sp = safety if safety is not None else WalkerSafetyParams()
        if not isinstance(sp, WalkerSafetyParams):
            raise ParameterError("safety", safety, "a WalkerSafetyParams")
        if self.dmp_options.emergency_decel != EMERGENCY_DECEL:
            sp = replace(sp, brake=replace(sp.brake, decel_linear=self.dmp_options.emergency_decel))
        self.safety = WalkerSafety(sp, profile, dt)
        self.follower = None
        if mode == "dmp" and self.dmp_options.xf_path == "follow":
            # a speed estimate above what the walker may command only winds up: the user then
            # pulls the walker down from its limit at every slower step
            fp = self.dmp_options.follower
            fp = replace(fp, v_max=min(fp.v_max, sp.limits.v_forward))
            self.follower = SpeedFollower(fp, model.t_demo)
        if self.follower is not None:
            # sideways and yaw: the follower's admittances (x is the follower's own)
            fp = self.dmp_options.follower
            self.vac = WalkerVac(
                WalkerVacParams(
                    x=VacAxis(fp.inertia, fp.damping),
                    y=VacAxis(fp.lateral_inertia, fp.lateral_damping),
                    yaw=VacAxis(fp.yaw_inertia, fp.yaw_damping),
                    vertical_coupling=False,
                )
            )
        self.robot_model = robot_model or WmmModel(end_effector="walker")
        self._base_ik = BaseOnlyIK(self.robot_model, "tool")
        self._v_peak = _gait_peak_speed(model) if mode == "dmp" else math.inf
        self.events: list[tuple[float, str, str]] = []
        self.reset()

    @property
    def limits(self):
        """The declared command limits (:class:`~wmm_assist.safety.motion.WalkerMotionLimits`)."""
        return self.safety.params.limits

    def reset(self) -> None:
        """Back to rest: VAC, safety layer (nothing latched) and DMP reset."""
        self.vac.reset()
        if self.follower is not None:
            self.follower.reset()
        self.safety.reset()
        self.events = []
        self._dmp_anchor = True
        self._seen_sample = False
        self._origin: tuple[float, float, float] | None = None
        #: the downward lean (N) the arm bears at the first good posture (NaN before it)
        self.support_capacity_N = math.nan
        self._last_mode = 0.0
        self._last_delta2 = 0
        self._last_delta1 = 0
        self._n_safety_events = 0
        self._M: np.ndarray | None = None  # base-frame twist -> wheel rates, last good state
        self._q_good: np.ndarray | None = None
        self._pending_reset: str | None = None
        self._resets = 0
        nan = math.nan
        self._sig = {
            "fx_base": nan, "fy_base": nan, "fz_base": nan, "tz_base": nan,
            "vac_vx": 0.0, "vac_vy": 0.0, "vac_wz": 0.0,
            "cmd_vx": 0.0, "cmd_vy": 0.0, "cmd_wz": 0.0,
            "guard_mode": 0.0, "guard_fault": 0.0,
            "dmp_m": nan, "dmp_m_dot": nan, "dmp_g": nan, "dmp_kappa": nan,
            "dmp_delta1": nan, "dmp_delta2": nan, "dmp_barrier": nan, "brake": 0.0,
            "dmp_gait_s": nan, "dmp_sync_rate": nan,
            "follow_v_hat": nan, "follow_u": nan, "follow_period": nan,
            "safety_state": 0.0, "safety_fault": 0.0, "safety_emergency": 0.0, "hands_on": 0.0,
        }  # fmt: skip

    def request_reset(self, source: str = "api") -> None:
        """Ask to reset a latched stop; it is applied at the next tick (refused unless the
        walker is latched at standstill; see :class:`~wmm_assist.safety.stop.LatchedStop`)."""
        self._pending_reset = str(source)

    def progress(self, q) -> float:
        """Forward progress (m) of the base along its heading at the first step (world)."""
        if self._origin is None:
            return 0.0
        x0, y0, yaw0 = self._origin
        return (float(q[0]) - x0) * math.cos(yaw0) + (float(q[1]) - y0) * math.sin(yaw0)

    def signals(self) -> dict[str, float]:
        """Log columns: base-frame wrench (N, N m), VAC output and command (m/s, rad/s),
        ``guard_mode`` (0 running, 1 braking, 2 stopped), ``guard_fault`` and ``safety_fault``
        (:data:`~wmm_assist.safety.supervisor.FAULT_CODES`), ``safety_state``
        (:class:`~wmm_assist.safety.stop.StopState`), ``safety_emergency``, ``hands_on``, DMP
        state (NaN unless dmp), ``brake`` (1 while an emergency brakes, else 0)."""
        return dict(self._sig)

    # -- the tick ------------------------------------------------------------------------------
    def step(self, dt: float, state: RobotState) -> Command:
        """One control tick from the robot's state; the command is always finite and limited."""
        if type(dt) is not float or not 0.0 < dt < math.inf:  # the usual float: no call
            dt = positive("dt", dt)
        sig = self._sig
        t, q, ok_q = self._time_and_q(state)
        sample = getattr(state, "wrench", None)
        w = getattr(state, "wrench_world", None)
        if (w is None or sample is None) and not self._seen_sample:
            # the sensor has not delivered its first sample yet: stand still, no fault
            sig["guard_mode"] = 2.0
            return Command(wheel_rates=np.zeros(4), arm_rates=np.zeros(7))
        self._seen_sample = True
        wrench, stamp, oor = self._base_wrench(state, q, ok_q)
        vel = self._base_velocity(state, q) if ok_q else (math.nan,) * 3
        safety = self.safety
        if self._pending_reset is not None:
            safety.request_reset(t, self._pending_reset)
            self._pending_reset = None
        raw = getattr(getattr(state, "wrench", None), "wrench", None)
        obs = safety.observe(t, wrench, stamp, oor, vel, q if ok_q else (math.nan,), raw)
        if ok_q:
            self._update_wheel_map(q)
        running = safety.running
        desired = None
        if running:
            if safety.supervisor.resets != self._resets:
                self._restart(q)
            f = obs.wrench if obs.hands_on else _ZERO4
            vx, vy, wz = self.vac.step(dt, f)
            sig["vac_vx"], sig["vac_vy"], sig["vac_wz"] = vx, vy, wz
            if self.dmp is not None:
                vx = self._dmp_step(dt, t, q, vx, obs)
                if t < safety.supervisor.limiter.soft_until:
                    # soft resume: not faster than the learned gait's own peak speed until the
                    # soft start is over (the user has just stumbled)
                    vx = min(vx, self._v_peak)
            desired = (vx, vy, wz)
        else:
            self._dmp_stopped(dt, t, q, ok_q)
        self._resets = safety.supervisor.resets
        cmd = safety.command(dt, desired, t, self._M)
        vx, vy, wz = cmd.velocity
        self._log(t, obs, cmd)
        sig["cmd_vx"], sig["cmd_vy"], sig["cmd_wz"] = vx, vy, wz
        wheels = self._wheels((vx, vy, wz))
        return Command(wheel_rates=wheels, arm_rates=np.zeros(7), emergency=cmd.emergency)

    # -- pieces of the tick --------------------------------------------------------------------
    def _time_and_q(self, state) -> tuple[float, np.ndarray, bool]:
        try:
            t = float(state.t)
        except (TypeError, ValueError, AttributeError):
            t = math.nan
        try:
            q = np.asarray(state.q, dtype=float)
            # a finite q.q means every entry is finite; only NaN/inf (or an overflow of absurd
            # values) goes to the exact element-wise test
            ok = q.shape == (10,) and (math.isfinite(q.dot(q)) or bool(np.all(np.isfinite(q))))
        except (TypeError, ValueError, AttributeError):
            q, ok = np.full(10, np.nan), False
        if ok:
            if self._origin is None:
                self._origin = (float(q[0]), float(q[1]), float(q[2]))
                self._check_support(t, q)
            self._q_good = q
        return t, q, ok

    def _check_support(self, t: float, q) -> None:
        """Once, at the first good state: the lean the arm bears at this posture
        (:attr:`support_capacity_N`, :func:`~wmm_assist.robot.support.support_capacity`); an event
        ``walker:support`` if the user's normal lean (their profile's 99th percentile) is more."""
        m = self.robot_model
        try:
            self.support_capacity_N = support_capacity(m, q, m.torque_limits)
        except ParameterError:  # a tick never raises; the safety layer judges the state
            return
        profile = self.safety.profile
        if profile is not None and profile.load_p99 > self.support_capacity_N:
            self.events.append((t, "walker:support", (
                f"the user's normal lean ({profile.load_p99:.1f} N, 99th percentile) is more than "
                f"the arm bears at this posture ({self.support_capacity_N:.1f} N): the handle "
                "will give way; use presets.WALKER_ARM_Q (robot/support.py)")))  # fmt: skip

    def _base_wrench(self, state, q, ok_q):
        """The walker wrench ``(f_x, f_y, f_z, tau_z)`` in the base frame, as far as it can be
        formed (anything malformed is passed on as it is, for the safety layer to reject)."""
        sample = getattr(state, "wrench", None)
        w = getattr(state, "wrench_world", None)
        stamp = getattr(sample, "stamp", math.nan)
        oor = getattr(sample, "out_of_range", False)
        if w is None or sample is None:
            return None, math.nan, False
        try:
            w = np.asarray(w, dtype=float)
            if w.shape != (6,):
                return w, stamp, oor
        except (TypeError, ValueError):
            return w, stamp, oor
        if not ok_q:
            return (math.nan,) * 4, stamp, oor
        yaw = float(q[2])
        c, s = math.cos(yaw), math.sin(yaw)
        fwx, fwy, fwz, _, _, twz = w.tolist()  # the same Python floats as float(w[i])
        # yaw torque about the handle-bar centre (the tool frame), not the sensor origin
        try:
            sx, sy = self.robot_model.position_xy(q, "ft_sensor")
            tool = np.asarray(state.tool_pos, dtype=float)
            rx, ry = float(tool[0]) - sx, float(tool[1]) - sy
        except (TypeError, ValueError, IndexError, ParameterError):
            rx = ry = math.nan
        tz = twz - (rx * fwy - ry * fwx)
        return (c * fwx + s * fwy, -s * fwx + c * fwy, fwz, tz), stamp, oor

    def _base_velocity(self, state, q) -> tuple[float, float, float]:
        try:
            qd = np.asarray(state.q_dot, dtype=float)
            vwx, vwy, wz = float(qd[0]), float(qd[1]), float(qd[2])
        except (TypeError, ValueError, IndexError, AttributeError):
            return (math.nan,) * 3
        c, s = math.cos(float(q[2])), math.sin(float(q[2]))
        return (c * vwx + s * vwy, -s * vwx + c * vwy, wz)

    def _update_wheel_map(self, q: np.ndarray) -> None:
        """``M`` (4, 3): base-frame twist of the handle -> wheel rates (eq 2 with the base-only
        weighting, in closed form: :class:`~wmm_assist.robot.base_ik.BaseOnlyIK`)."""
        try:
            rows = self._base_ik.wheel_map_rows(q)
        except ParameterError:
            return
        # finiteness on the floats, before the array is made (the same test as on the array)
        if not all(map(math.isfinite, rows[0] + rows[1] + rows[2] + rows[3])):
            return
        self._M = np.array(rows)

    def _wheels(self, v) -> np.ndarray:
        """Wheel rates (4,) rad/s for the base-frame handle twist ``v`` (zero without a map)."""
        if self._M is None:
            return np.zeros(4)
        wheels = self._M @ np.asarray(v, dtype=float)
        # unreachable for a finite map; never send NaN (a finite w.w: every entry finite)
        if not math.isfinite(wheels.dot(wheels)) and not np.isfinite(wheels).all():
            wheels[:] = 0.0
        return wheels

    def _restart(self, q) -> None:
        """Start (or restart after a reset) from rest: VAC at rest, the DMP re-anchored."""
        self.vac.reset()
        if self.follower is not None:
            self.follower.reset()
        self._dmp_anchor = True

    def _log(self, t: float, obs, cmd) -> None:
        sig = self._sig
        w = obs.wrench if obs.wrench is not None else (math.nan,) * 4
        sig["fx_base"], sig["fy_base"], sig["fz_base"], sig["tz_base"] = w
        sig.update(self.safety.signals())
        mode = MODE_CODES[cmd.state]
        sig["guard_mode"] = mode
        sig["guard_fault"] = float(FAULT_CODES.get(cmd.fault or "none", 0)) if mode else 0.0
        sig["brake"] = 1.0 if cmd.emergency else 0.0
        ev = self.safety.events
        if len(ev) > self._n_safety_events:
            self.events.extend(ev[self._n_safety_events :])
            self._n_safety_events = len(ev)
        if mode != self._last_mode:
            self.events.append((t, f"guard:{_MODE_NAMES[mode]}", cmd.fault or "reset"))
            self._last_mode = mode

    # -- the cooperative DMP -------------------------------------------------------------------


__all__ = [
    "MODEL_CLASS",
    "MODES",
    "load_model",
    "WalkerController",
    "WalkerDmpOptions",
    "XF_PATHS",
    "default_vac_params",
    "learn_from_recordings",
    "learn_user_profile",
]
