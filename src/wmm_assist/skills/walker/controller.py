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
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...control.walker_vac import VacAxis, WalkerVac, WalkerVacParams
from ...core.errors import ParameterError, RecordingError
from ...core.types import Command, RobotState
from ...core.validation import positive
from ...io.recording import Recording
from ...io.schema import validate_recording
from ...learning.dmp.cooperative import CoopDmpParams, CooperativeDmp
from ...learning.dmp.follower import FollowerParams, SpeedFollower
from ...learning.dmp.gait import GaitParams, learn_gait
from ...learning.dmp.gait_model import GaitModel
from ...robot.model import WmmModel
from ...robot.pinv import WeightedPinv, base_only_weights
from ...safety.base import Action, MonitorFault
from ...safety.falls import UserProfile
from ...safety.limits import EMERGENCY_DECEL
from ...safety.stop import StopState
from ...safety.supervisor import FAULT_CODES
from ...safety.walker import WalkerSafety, WalkerSafetyParams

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


class WalkerController:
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
            from dataclasses import replace as _replace

            dp = dmp_params or CoopDmpParams()
            lead = opts.follower.sync_lead
            dmp_params = _replace(dp, phase_sync=_replace(dp.phase_sync, reference_lead=lead))
        self.dmp = CooperativeDmp(model, dmp_params) if mode == "dmp" else None
        self.dmp_options = dmp_options if dmp_options is not None else WalkerDmpOptions()
        if not isinstance(self.dmp_options, WalkerDmpOptions):
            raise ParameterError("dmp_options", dmp_options, "a WalkerDmpOptions")
        sp = safety if safety is not None else WalkerSafetyParams()
        if not isinstance(sp, WalkerSafetyParams):
            raise ParameterError("safety", safety, "a WalkerSafetyParams")
        if self.dmp_options.emergency_decel != EMERGENCY_DECEL:
            from dataclasses import replace

            sp = replace(sp, brake=replace(sp.brake, decel_linear=self.dmp_options.emergency_decel))
        self.safety = WalkerSafety(sp, profile, dt)
        self.follower = (
            SpeedFollower(self.dmp_options.follower, model.t_demo)
            if mode == "dmp" and self.dmp_options.xf_path == "follow"
            else None
        )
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
        self._pinv = WeightedPinv(base_only_weights())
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
            ok = q.shape == (10,) and bool(np.all(np.isfinite(q)))
        except (TypeError, ValueError, AttributeError):
            q, ok = np.full(10, np.nan), False
        if ok:
            if self._origin is None:
                self._origin = (float(q[0]), float(q[1]), float(q[2]))
            self._q_good = q
        return t, q, ok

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
        fwx, fwy = float(w[0]), float(w[1])
        # yaw torque about the handle-bar centre (the tool frame), not the sensor origin
        try:
            p_s = self.robot_model.fk(q, "ft_sensor")[0]
            tool = np.asarray(state.tool_pos, dtype=float)
            rx, ry = float(tool[0] - p_s[0]), float(tool[1] - p_s[1])
        except (TypeError, ValueError, IndexError, ParameterError):
            rx = ry = math.nan
        tz = float(w[5]) - (rx * fwy - ry * fwx)
        return (c * fwx + s * fwy, -s * fwx + c * fwy, float(w[2]), tz), stamp, oor

    def _base_velocity(self, state, q) -> tuple[float, float, float]:
        try:
            qd = np.asarray(state.q_dot, dtype=float)
            vwx, vwy, wz = float(qd[0]), float(qd[1]), float(qd[2])
        except (TypeError, ValueError, IndexError, AttributeError):
            return (math.nan,) * 3
        c, s = math.cos(float(q[2])), math.sin(float(q[2]))
        return (c * vwx + s * vwy, -s * vwx + c * vwy, wz)

    def _update_wheel_map(self, q: np.ndarray) -> None:
        """``M`` (4, 3): base-frame twist of the handle -> wheel rates (eq 2, this state)."""
        try:
            J = self.robot_model.jacobian(q, "tool")[PLANAR_ROWS, :]
            P = self._pinv.pinv(J)[:4]
        except (ParameterError, ValueError, np.linalg.LinAlgError):
            return
        if not np.all(np.isfinite(P)):
            return
        c, s = math.cos(float(q[2])), math.sin(float(q[2]))
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self._M = P @ R

    def _wheels(self, v) -> np.ndarray:
        """Wheel rates (4,) rad/s for the base-frame handle twist ``v`` (zero without a map)."""
        if self._M is None:
            return np.zeros(4)
        wheels = self._M @ np.asarray(v, dtype=float)
        if not np.all(np.isfinite(wheels)):  # unreachable for a finite map; never send NaN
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
    def _dmp_step(self, dt: float, t: float, q, vx: float, obs) -> float:
        dmp = self.dmp
        if self._dmp_anchor:
            dmp.reset(self.progress(q))
            self._dmp_anchor = False
            if self._last_delta2:
                self.events.append((t, "dmp:released", "safety reset"))
            self._last_delta2 = 0
            self._last_delta1 = 0
        opt = self.dmp_options
        if self.follower is not None:
            return self._follow_step(dt, t, obs)
        feed = opt.xf_path == "velocity"
        w = obs.wrench
        own_falls = not self.safety.params.falls_check
        # soft resume: after a reset the attractor's speed (eq 17) rises with the soft start,
        # g_dot = k_g m_dot_ave + k_f xdot_f: the learned gait speed within one second (the walker
        # walks off with the user, no long lag), the user's part over the whole soft start (the
        # push that built up while the walker stood still must not wind the attractor up)
        k_f, k_g = self._soft_coupling(t)
        x_in = 0.0 if feed else vx
        if k_f < 1.0 or k_g < 1.0:
            x_in = k_f * x_in - (1.0 - k_g) * dmp.model.m_dot_ave
        out = dmp.step(
            dt,
            x_in,
            w[0],
            w[2],
            contact=bool(obs.hands_on),
            emergency=None if own_falls else False,
        )
        self._dmp_events(t, out)
        if opt.anchor_on_release and self._last_delta1 and not out.delta1 and not out.delta2:
            # contact lost (not an emergency): re-anchor as on emergency release, g = m, n = 0
            dmp.g = dmp.m
            dmp.n = 0.0
            out = out._replace(g=dmp.m, m_dot=0.0)
        self._last_delta1 = out.delta1
        self._dmp_signals(out)
        v = out.m_dot if math.isfinite(out.m_dot) else 0.0
        if feed and out.delta1:
            v += vx  # "velocity" reading: the user's part added to the DMP's command
        return v

    def _soft_coupling(self, t: float) -> tuple[float, float]:
        """``(k_f, k_g)``: 1 in normal running; after a reset ``k_f`` rises linearly from 0 to
        1 over the soft-start time and ``k_g`` over its first second."""
        lim = self.safety.supervisor.limiter
        if t >= lim.soft_until:
            return 1.0, 1.0
        T = self.safety.params.limits.soft_time
        since = T - (lim.soft_until - t)
        return min(1.0, max(0.0, since / T)), min(1.0, max(0.0, since / min(1.0, T)))

    def _follow_step(self, dt: float, t: float, obs) -> float:
        """``xf_path="follow"``: the DMP runs at its learned speed (``g_dot = m_dot_ave``) as
        the phase-synchronised gait-ripple generator; the follower gives the command."""
        dmp, fol, sig = self.dmp, self.follower, self._sig
        w = obs.wrench
        own_falls = not self.safety.params.falls_check
        out = dmp.step(
            dt, 0.0, w[0], w[2], contact=bool(obs.hands_on),
            emergency=None if own_falls else False,
        )  # fmt: skip
        self._dmp_events(t, out)
        if self._last_delta1 and not out.delta1:
            fol.release()  # contact lost: the walker must not travel on
        self._last_delta1 = out.delta1
        self._dmp_signals(out)
        v_ave = dmp.model.m_dot_ave
        ripple = out.m_dot - v_ave if out.delta1 and math.isfinite(out.m_dot) else 0.0
        f = w[0] if (obs.hands_on and out.delta1) else 0.0
        v = fol.step(dt, f, ripple, v_ave)
        if out.delta1:
            fol.observe_clock(dt, 1.0 + out.sync_rate)
        if out.delta2:
            v = 0.0
        sig["follow_v_hat"], sig["follow_u"], sig["follow_period"] = fol.v_hat, fol.u, fol.period
        return v

    def _dmp_stopped(self, dt: float, t: float, q, ok_q: bool) -> None:
        """While the safety layer is stopped: the DMP holds its emergency (Delta2 = 1, eq 18
        barrier) if the stop is an emergency; it restarts from the measured position on reset."""
        dmp = self.dmp
        if dmp is None:
            return
        if self.follower is not None:
            self.follower.reset()  # a stop forgets the speed: the resume starts from rest
        sig = self._sig
        if self.safety.supervisor.latch.emergency and ok_q and not self._dmp_anchor:
            out = dmp.step(dt, 0.0, 0.0, 0.0, contact=False, emergency=True)
            self._dmp_events(t, out)
            self._dmp_signals(out)
            return
        self._dmp_anchor = True
        self._last_delta1 = 0
        sig["dmp_m"] = self.progress(q) if ok_q else math.nan
        sig["dmp_delta1"] = 0.0
        sig["dmp_delta2"] = 1.0 if self.safety.supervisor.latch.emergency else 0.0
        sig["dmp_barrier"] = 0.0

    def _dmp_events(self, t: float, out) -> None:
        if out.delta2 != self._last_delta2:
            name = "dmp:emergency" if out.delta2 else "dmp:released"
            self.events.append((t, name, out.reason))
            self._last_delta2 = out.delta2
            if out.delta2 and self.dmp_options.emergency_brake and self.safety.running:
                # the DMP's own rule fired (fall patterns off): the same latched brake
                fault = MonitorFault("dmp_emergency", "cooperative_dmp", t, Action.EMERGENCY,
                                     out.reason or "Delta2")  # fmt: skip
                self.safety.supervisor.trip(fault)

    def _dmp_signals(self, out) -> None:
        sig = self._sig
        sig["dmp_m"] = out.m
        sig["dmp_m_dot"] = out.m_dot
        sig["dmp_g"] = out.g
        sig["dmp_kappa"] = out.kappa
        sig["dmp_delta1"] = float(out.delta1)
        sig["dmp_delta2"] = float(out.delta2)
        sig["dmp_barrier"] = out.barrier
        sig["dmp_gait_s"] = out.gait_s
        sig["dmp_sync_rate"] = out.sync_rate


def _gait_peak_speed(model: GaitModel) -> float:
    """The learned gait's peak forward speed (m/s): the largest speed of one demonstrated gait
    (``m_demo`` over ``T_demo``), at least ``m_dot_ave``."""
    md = np.asarray(model.m_demo, dtype=float)
    v = float(model.m_dot_ave)
    if md.size >= 3 and model.t_demo > 0.0:
        vd = np.gradient(md, np.linspace(0.0, model.t_demo, md.size))
        if np.all(np.isfinite(vd)):
            v = max(v, float(np.max(vd)))
    return v if math.isfinite(v) and v > 0.0 else math.inf


def learn_user_profile(recordings) -> UserProfile:
    """The user's normal handle forces (:class:`~wmm_assist.safety.falls.UserProfile`) from
    learning-walk recordings (Recordings or paths with ``fx``, ``fz`` and optionally ``fy``
    columns, base frame, N); samples with ``-fz >= 5 N`` or ``|fx| >= 5 N`` count as hands on."""
    if isinstance(recordings, Recording | str | Path):
        items: Sequence = [recordings]
    else:
        items = list(recordings)
    if not items:
        raise RecordingError("no recordings given to learn the user's profile from")
    fx, fy, fz = [], [], []
    for item in items:
        rec = item if isinstance(item, Recording) else Recording.load(item)
        rec = validate_recording(rec, kind="walker", purpose="to learn the user's profile")
        x = np.asarray(rec["fx"], dtype=float)
        z = np.asarray(rec["fz"], dtype=float)
        y = np.asarray(rec["fy"], dtype=float) if "fy" in rec else np.zeros_like(x)
        fx.append(x)
        fy.append(y)
        fz.append(z)
    fx_a, fy_a, fz_a = (np.concatenate(v) for v in (fx, fy, fz))
    on = (-fz_a >= 5.0) | (np.abs(fx_a) >= 5.0)
    return UserProfile.from_walks(fx_a, fy_a, fz_a, on)


def learn_from_recordings(
    recordings: Recording | str | Path | Iterable[Recording | str | Path],
    params: GaitParams | None = None,
) -> GaitModel:
    """Algorithm 1 from learning-phase recordings (Recordings or CSV/Parquet paths).

    Each recording is validated as a walker recording (``t``, ``base_x`` or ``tool_x``, ``fx``,
    ``fz`` present and finite, ``t`` increasing) and passed to
    :func:`~wmm_assist.learning.dmp.gait.learn_gait`.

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
    "WalkerDmpOptions",
    "XF_PATHS",
    "default_vac_params",
    "learn_from_recordings",
    "learn_user_profile",
]
