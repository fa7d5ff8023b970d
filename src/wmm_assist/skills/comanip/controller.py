"""Heavy-object co-manipulation by learning from demonstration (paper Secs 6 and 7.3).

- :class:`ComanipController` -- the whole-body task-space controller (100 Hz). Position
  compliance by the eq-3 admittance, orientation held by :class:`OrientationHold`, and
  ``v = J^+ x_dot + (I - J^+ J) v_N`` (eq 6, ``r = 6``; ``W = I_11`` with the wheels counted by
  rim speed, see :class:`ControlParams`) with the force-capability null-space velocity of eq 9
  when ``null_space=True`` plus a posture term. Demonstration mode (``skill=None``): 3-D
  admittance driven by the measured force minus the static load (the load a support surface
  takes, see :class:`ControlParams`). Reproduction mode (``skill`` a :class:`ComanipModel`): each
  step (lift, carry, lower) follows its learned LPV-DS (``skill.ds(step)``, retargeted) at the
  displacement from the step's start, at least at ``min_speed``, rate limited to ``accel_max``;
  lift and lower add the eq-3 admittance velocity of the payload-compensated force in z and log
  the eq-25 estimate ``f_est(z)``. A step switches when the distance to its target is within
  ``reach_tolerance`` of its length; timeout, table contact and abandonment are logged
  fallbacks. If the co-carrier lets go (fault ``grip_loss``),
  :class:`~.grip_loss.GripLossReaction` holds the object, lowers it slowly and stops.

Frames: world, z up; positions in the models are displacements from the step's start (m);
forces are those applied to the robot (N).
"""

from __future__ import annotations

import math

import numpy as np

from ...control.admittance import Admittance, AdmittanceParams
from ...control.orientation import OrientationHold
from ...core.constants import GRAVITY
from ...core.errors import ParameterError
from ...core.types import Command, RobotState
from ...core.validation import positive
from ...learning.ds.model import with_min_speed
from ...robot.model import N_V, WmmModel
from ...robot.pinv import WeightedPinv, rim_speed_weights
from ...robot.spec import ARM_VELOCITY_LIMITS
from ...safety.comanip import RateLimiter
from .capacity import CarryCapacity
from .grip_loss import GRIP_MODES, WATCHED, GripLossReaction, GripLossReactionParams
from .inputs import ComanipInputs
from .model import ComanipModel
from .params import ControlParams, ReproductionParams
from .steps import STEPS
from .vectors import cap_norm, norm

_MODE_CODES = {"wait": 0.0, "lift": 1.0, "carry": 2.0, "lower": 3.0, "done": 4.0, "stop": -1.0,
               "grip_hold": 5.0, "grip_lower": 6.0, "grip_rest": 7.0}  # fmt: skip


class ComanipController:
    """Whole-body co-manipulation controller: ``reset()``, ``step(dt, state) -> Command``.

    Parameters
    ----------
    model : WmmModel
        The controller's robot model (end-effector ``"attachment"``).
    params : ControlParams, optional
    skill : ComanipModel, optional
        None: demonstration mode (3-D admittance). A model: reproduction mode.
    reproduction : ReproductionParams, optional
    capability : ForceCapability, optional
        Supplies v_N (eq 9) when ``params.null_space``; default: built from ``model`` with the
        paper's Sec 7.3 parameters.
    grip_loss : GripLossReactionParams, optional
        Reproduction: detecting the co-carrier letting go and the hold-then-lower (needs the
        model's mass; default: on).

    Attributes
    ----------
    mode : str
        "wait" (demonstration) / "lift", "carry", "lower", "done" (reproduction), or "stop"
        after a bad measurement (the command ramps to zero and stays there until reset);
        "grip_hold", "grip_lower", "grip_rest" after the co-carrier let go.
    fault : str
        Why the controller stopped ("" while running).
    events : list of (t, name, detail)
        Step switches and faults (the runner copies them into the recording).
    reached_ : dict
        Reproduction: displacement reached by each finished step, m (lift dz, carry (dx, dy),
        lower |dz|) and why it ended ("reached", "timeout", "abandoned").
    """

    def __init__(
        self,
        model: WmmModel,
        params: ControlParams | None = None,
        skill: ComanipModel | None = None,
        reproduction: ReproductionParams | None = None,
        capability=None,
        grip_loss: GripLossReactionParams | None = None,
    ):
        if not isinstance(model, WmmModel):
            raise ParameterError("model", model, "a WmmModel")
        self.model = model
        self.params = params or ControlParams()
        if not isinstance(self.params, ControlParams):
            raise ParameterError("params", self.params, "a ControlParams")
        if skill is not None and not isinstance(skill, ComanipModel):
            raise ParameterError("skill", skill, "a ComanipModel or None")
        self.skill = skill
        self.reproduction = reproduction or ReproductionParams()
        if not isinstance(self.reproduction, ReproductionParams):
            raise ParameterError("reproduction", self.reproduction, "a ReproductionParams")
        if skill is not None:
            tg = self.reproduction.targets
            self.targets = np.asarray(skill.targets if tg is None else tg, dtype=float)
            if skill.motion is None:
                raise ParameterError("skill.motion", None, "a model learned with step motions")
            # each step's goal (displacement from its start) and its motion retargeted to it
            self._goals = {"lift": self.targets[0:1].copy(), "carry": self.targets[1:3].copy(),
                           "lower": -self.targets[3:4]}  # fmt: skip
            self._motion = {}
            for step in STEPS:
                ds, g = skill.ds(step), self._goals[step]
                same = np.allclose(ds.goal, g, rtol=0.0, atol=1e-9)
                self._motion[step] = ds if same else ds.retargeted(g, np.zeros_like(g))
        else:
            self.targets = None
        self.capability = None
        if self.params.null_space:
            if capability is None:
                from ...robot.capability import ForceCapability

                capability = ForceCapability(model)
            self.capability = capability
        adm = self.params.admittance
        self._adm_xy = AdmittanceParams(inertia=adm.inertia[:2], damping=adm.damping[:2],
                                        stiffness=adm.stiffness[:2])  # fmt: skip
        self._adm_z = AdmittanceParams(inertia=adm.inertia[2:], damping=adm.damping[2:],
                                       stiffness=adm.stiffness[2:])  # fmt: skip
        self.orientation = OrientationHold(self.params.orientation)
        ww = self.params.wheel_weight
        if ww is None:
            self.W = rim_speed_weights(model.spec.base.wheel_radius)
        else:
            self.W = np.diag(np.concatenate((np.full(4, ww), np.ones(7))))
        self._pinv = WeightedPinv(self.W)
        vlim = np.concatenate((np.full(4, model.spec.base.wheel_speed_limit), ARM_VELOCITY_LIMITS))
        self.velocity_limits = self.params.velocity_scale * vlim
        sp = self.params.safety
        alim = np.concatenate(
            (np.full(4, model.spec.base.wheel_accel_limit), np.full(7, sp.joint_accel_max))
        )
        self.rate_limiter = RateLimiter(self.velocity_limits, alim)
        self.inputs = ComanipInputs(sp, reproduction=skill is not None)
        self.grip = None
        weight = GRAVITY * skill.mass if skill is not None else math.nan
        if weight > 0.0 and -float(skill.static_load[2]) < weight:
            self.grip = GripLossReaction(grip_loss or GripLossReactionParams(), weight,
                                         max(-float(skill.static_load[2]), 0.0),
                                         self.params.position_gain)  # fmt: skip
        self.carry_capacity = None  # the check before the carry
        if skill is not None:
            self.carry_capacity = CarryCapacity(model, sp.capacity, sp.torque.limits, skill.mass)
        self.reset()

    # -- life cycle ------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget everything: the next step latches the start pose and begins from rest."""
        self.xy = Admittance(self._adm_xy)
        self.z = Admittance(self._adm_z)
        self.orientation.reset()
        self.mode = "wait" if self.skill is None else "lift"
        self.fault = ""
        self.events: list[tuple[float, str, str]] = []
        self.reached_: dict = {}
        self._x_ref: np.ndarray | None = None
        self._z_table = math.nan
        self._v_last = np.zeros(N_V)
        self._ramp_from = np.zeros(N_V)
        self._ramp_t = 0.0
        self._step_start: np.ndarray | None = None
        self._step_t0 = math.nan  # time the step entered
        self._onset_t = math.nan  # time the step's motion began (its clock)
        keys = ("mode", "f_in_z", "f_est", "vx_cmd", "vy_cmd", "vz_cmd", "remaining", "table",
                "rot_err")  # fmt: skip
        self._sig = dict.fromkeys(keys, 0.0)
        self._f_last = np.zeros(3)
        self.inputs.reset()
        if self.grip is not None:
            self.grip.reset()
        self.rate_limiter.reset()
        self._v_nom = np.zeros(1)

    def signals(self) -> dict[str, float]:
        """Log columns (the runner prefixes ``ctrl_``): mode code, the z admittance input (N),
        f_est (N), commanded tool velocity (m/s), the distance to the step's target over the
        step's length (``remaining``), table contact (0/1)."""
        return dict(self._sig)

    # -- the loop --------------------------------------------------------------------------
    def step(self, dt: float, state: RobotState) -> Command:
        """One control period: measurement in, wheel and joint rates out (never NaN)."""
        if type(dt) is not float or not 0.0 < dt < math.inf:  # the usual float: no call
            dt = positive("dt", dt)
        if self.mode in ("stop", "grip_rest"):
            return self._ramp(dt)
        bad = self.inputs.unusable(state)
        if bad:
            return self._start_stop(state, bad, dt)
        q = np.asarray(state.q, dtype=float)
        x = np.asarray(state.tool_pos, dtype=float)
        t = float(state.t)
        fault = self.inputs.monitor(state, t, self._v_last, self.events)
        if fault is not None:
            self.events.append(fault.as_event())
            return self._start_stop(state, fault.code, dt)
        if self._x_ref is None:
            if (cap := self.carry_capacity and self.carry_capacity.check(t, q)) is not None:
                self.events.append(self.carry_capacity.event(cap))  # too heavy to hold alone
                if self.carry_capacity.refuses(cap):
                    return self._start_stop(state, "capacity", dt)
            self._x_ref = x.copy()
            self._z_table = x[2]
            self._q0 = q[3:].copy()
            self._enter(self.mode, t, x)
        w = state.wrench_world  # None only before the first sample (see _check)
        force = np.zeros(3) if w is None else np.asarray(w[:3], dtype=float)
        self._f_last = force
        if self.grip is not None and self.mode in WATCHED:
            lin0 = [self._sig[k] for k in ("vx_cmd", "vy_cmd", "vz_cmd")]
            z_tab = self._z_table if self.params.table else -math.inf
            if self.grip.watch(t, w, x, lin0, z_tab, self.events) is not None:
                self.mode, self.fault = "grip_hold", "grip_loss"
        if self.mode in GRIP_MODES:
            lin = self.grip.velocity(dt, t, x, force[2], float(state.tool_vel[2]), self.events)
            self.mode = self.grip.mode
            if self.mode == "grip_rest":  # released: every rate ramps to zero, then stays there
                self._ramp_from, self._ramp_t = self._v_last.copy(), 0.0
                self._sig.update(mode=_MODE_CODES[self.mode], vx_cmd=0.0, vy_cmd=0.0, vz_cmd=0.0)
                return self._ramp(dt)
        elif self.skill is None:
            lin = self._demonstration(dt, x, force)
        else:
            lin = self._reproduce(dt, t, x, force)
        lin = cap_norm(lin, self.params.linear_speed_max)
        omega = self.orientation.step(dt, state.tool_rot, state.tool_vel[3:])
        self._sig["rot_err"] = norm(self.orientation.error_)
        xdot = np.concatenate((lin, omega))
        J = self.model.jacobian(q, "tool")
        v_n = self._null_velocity(q)
        try:
            v = self._pinv.solve(J, xdot, v_n)
        except ParameterError:
            return self._start_stop(state, "singular", dt)
        ratio = float((np.abs(v) / self.velocity_limits).max())
        if ratio > 1.0:
            v = v / ratio
        if not (math.isfinite(v.dot(v)) or np.isfinite(v).all()):  # finite v.v: all finite
            return self._start_stop(state, "non_finite_command", dt)
        v = self.rate_limiter.step(dt, v)  # wheel and joint rates and accelerations
        self._v_last = v
        self._sig.update(mode=_MODE_CODES[self.mode], vx_cmd=lin[0], vy_cmd=lin[1], vz_cmd=lin[2])
        return Command.from_v(v)

    # -- demonstration: 3-D admittance -----------------------------------------------------
    def _demonstration(self, dt: float, x: np.ndarray, force: np.ndarray) -> np.ndarray:
        vxy = np.asarray(self.xy.step(dt, (force[0], force[1])))
        vz = self._z_admittance(dt, force[2])
        self._x_ref[:2] += vxy * dt
        return np.array([vxy[0], vxy[1], vz]) + self.params.tracking_gain * (self._x_ref - x)

    def _z_admittance(self, dt: float, f_z: float) -> float:
        """Eq 3 in z with the table's unilateral support; integrates ``_x_ref[2]``."""
        on_table = self.params.table and self._x_ref[2] <= self._z_table + 1e-9
        if on_table and f_z <= 0.0:
            # the table takes the downward load: the object stays on it, at rest
            self.z.reset()
            self._x_ref[2] = self._z_table
            self._sig.update(f_in_z=0.0, table=1.0)
            return 0.0
        vz = self.z.step(dt, (f_z,))[0]
        self._x_ref[2] += vz * dt
        table = 0.0
        if self.params.table and self._x_ref[2] < self._z_table:
            self._x_ref[2] = self._z_table
            self.z.reset()
            vz, table = 0.0, 1.0
        self._sig.update(f_in_z=f_z, table=table)
        return vz

    # -- reproduction ----------------------------------------------------------------------
    def _enter(self, mode: str, t: float, x: np.ndarray) -> None:
        self.mode = mode
        self._step_start = x.copy()
        self._x_ref = x.copy() if mode != "lift" else self._x_ref
        if mode == "lift":
            self._x_ref[2] = max(self._x_ref[2], self._z_table)
        self._step_t0 = t
        self._onset_t = t if mode == "carry" else math.nan
        self.z.reset()
        self.xy.reset()
        self._v_nom = np.zeros(2 if mode == "carry" else 1)
        if mode == "lower" and self.skill is not None and self.params.table:
            # the object cannot go below the table: the lower's goal is the table when nearer
            depth = min(float(self.targets[3]), float(x[2] - self._z_table))
            if depth > 1e-3:
                g = np.array([-depth])
                self._goals["lower"] = g
                self._motion["lower"] = self.skill.ds("lower").retargeted(g, np.zeros(1))
        self.events.append((t, f"comanip:{mode}", ""))

    def _finish(self, t: float, x: np.ndarray, why: str) -> None:
        d = x - self._step_start
        step = self.mode
        if step == "lift":
            self.reached_["lift"] = float(d[2])
        elif step == "carry":
            self.reached_["carry"] = (float(d[0]), float(d[1]))
        elif step == "lower":
            self.reached_["lower"] = float(-d[2])
            if self.params.table:
                # how far the table was below the object when the lower started (m)
                self.reached_["lower_to_table"] = float(self._step_start[2] - self._z_table)
        self.reached_[f"{step}_end"] = why
        self.events.append((t, f"comanip:{step}_end", why))
        nxt = STEPS[STEPS.index(step) + 1] if step != "lower" else "done"
        self._enter(nxt, t, x)

    def _reproduce(self, dt: float, t: float, x: np.ndarray, force: np.ndarray) -> np.ndarray:
        """One step of the learned motion: the step's dynamical system (``skill.ds(step)``,
        retargeted to the reproduction target) at the measured displacement from the step's
        start, rate limited, plus in z the compliance admittance; the step switches when the
        distance to the target is within ``reach_tolerance`` of the step's length (fallbacks,
        logged: "timeout", "table", "abandoned")."""
        rp = self.reproduction
        kp = self.params.position_gain
        mode = self.mode
        if mode == "done":
            self._sig.update(f_est=0.0, remaining=0.0)
            return kp * (self._x_ref - x)
        d = x - self._step_start
        i = STEPS.index(mode)
        limit = rp.timeout_factor * float(self.skill.step_durations[i])
        goal = self._goals[mode]
        pos = d[:2] if mode == "carry" else d[2:3]
        try:
            v_ds = self._motion[mode].velocity(pos)
        except ParameterError:  # non-finite state: hold (the checks stop the robot next tick)
            v_ds = np.zeros_like(pos)
        remaining = norm(goal - pos) / norm(goal)
        if remaining > rp.reach_tolerance:  # finite-time arrival (ReproductionParams.min_speed)
            v_ds = with_min_speed(v_ds, rp.min_speed)
        v_nom = self._rate_limit(v_ds, dt)
        if mode in ("lift", "lower"):
            # eq 25: the demonstrator force the robot now supplies (logged; the force MAE)
            f_est = self.skill.f_est(mode, d[2])
            f_c = force[2] - float(self.skill.static_load[2])  # payload-compensated wrench
            v_c = rp.compliance * self.z.step(dt, (f_c,))[0]
            vz = float(v_nom[0]) + v_c
            table = 0.0
            if self.params.table and x[2] <= self._z_table and vz < 0.0:
                vz, table = 0.0, 1.0  # the object rests on the table
                self.z.reset()
            self._sig.update(f_est=f_est, remaining=remaining, f_in_z=f_c, table=table)
            lin = np.array([kp * (self._x_ref[0] - x[0]), kp * (self._x_ref[1] - x[1]), vz])
            progress = float(pos[0] / goal[0])
            if math.isnan(self._onset_t) and progress > rp.onset_fraction:
                self._onset_t = t
            if remaining <= rp.reach_tolerance:
                self._finish(t, x, "reached")
            elif mode == "lower" and table > 0 and progress > 0.9:
                self._finish(t, x, "table")
            elif not math.isnan(self._onset_t) and t - self._onset_t > limit:
                self._finish(t, x, "timeout")
            elif math.isnan(self._onset_t) and t - self._step_t0 > rp.wait_max:
                self._finish(t, x, "abandoned")
            return lin
        # carry: the 2-D motion in x, y; z held
        self._sig.update(f_est=0.0, remaining=remaining, f_in_z=0.0, table=0.0)
        lin = np.array([v_nom[0], v_nom[1], kp * (self._x_ref[2] - x[2])])
        if remaining <= rp.reach_tolerance:
            self._finish(t, x, "reached")
        elif t - self._onset_t > limit:
            self._finish(t, x, "timeout")
        return lin

    def _rate_limit(self, v: np.ndarray, dt: float) -> np.ndarray:
        """``v`` with its change since the last tick capped at ``accel_max dt`` (norm)."""
        prev = self._v_nom if self._v_nom.shape == v.shape else np.zeros_like(v)
        dv = cap_norm(v - prev, self.reproduction.accel_max * dt)
        self._v_nom = prev + dv
        return self._v_nom

    def _start_stop(self, state, reason: str, dt: float) -> Command:
        self.mode = "stop"
        self.fault = reason
        t = float(state.t) if math.isfinite(float(state.t)) else math.nan
        self.events.append((t if math.isfinite(t) else 0.0, "comanip:stop", reason))
        self._ramp_from = self._v_last.copy()
        self._ramp_t = 0.0
        self._sig.update(mode=_MODE_CODES["stop"], vx_cmd=0.0, vy_cmd=0.0, vz_cmd=0.0)
        return self._ramp(dt)

    def _ramp(self, dt: float) -> Command:
        self._ramp_t += dt
        a = max(0.0, 1.0 - self._ramp_t / self.params.stop_time)
        v = a * self._ramp_from
        self._v_last = v
        return Command.from_v(v)

    def _null_velocity(self, q: np.ndarray) -> np.ndarray | None:
        if self.capability is None and self.params.posture_gain == 0.0:
            return None
        v_n = [0.0] * N_V  # Python floats: the arrays' operations, element by element
        if self.capability is not None:
            v_c = self.capability.null_velocity(q)
            if math.isfinite(v_c.dot(v_c)) or np.isfinite(v_c).all():  # as in step()
                v_n = [0.0 + v for v in v_c.tolist()]
        gain = self.params.posture_gain
        lo, hi = self.model.q_lower.tolist(), self.model.q_upper.tolist()
        for i, (qi, q0) in enumerate(zip(q[3:].tolist(), self._q0.tolist(), strict=True)):
            v = v_n[4 + i] + gain * (q0 - qi)
            # do not drive a joint that is close to its limit further into it
            near = (qi - lo[i] < 0.05 and v < 0) or (hi[i] - qi < 0.05 and v > 0)
            v_n[4 + i] = 0.0 if near else v
        return np.array(v_n)
