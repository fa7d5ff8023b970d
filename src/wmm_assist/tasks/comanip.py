"""Heavy-object co-manipulation by learning from demonstration (paper Secs 6 and 7.3).

Three parts, one task:

- :class:`ComanipController` -- the whole-body task-space controller (100 Hz). Position
  compliance by the eq-3 admittance, orientation held by :class:`OrientationHold`, and
  ``v = J^+ x_dot + (I - J^+ J) v_N`` (eq 6, ``r = 6``; ``W = I_11`` with the wheels counted by
  rim speed, see :class:`ControlParams`) with the force-capability null-space velocity of eq 9
  when ``null_space=True`` plus a posture term. Demonstration mode (``skill=None``): 3-D
  admittance driven by the measured force minus the static load (the load a support surface
  takes, see :class:`ControlParams`). Reproduction mode (``skill`` a :class:`ComanipModel`): lift
  and lower by admittance in z only, driven by the measured force plus the estimated
  demonstrator force ``f_est(z)`` (eq 25); carry by GMR velocities in x, y (eq 27) blended with a
  convergence term toward the target.
- :func:`split_demonstration` -- automatic lift / carry / lower split of a recording.
- :func:`learn_from_recordings` -> :class:`ComanipModel` -- GMMs per step (eqs 23-24), the
  virtual-spring stiffness of lift and lower (eqs 25-26), GMR for the carry (eq 27), targets and
  step lengths; saved/loaded as kind ``"comanip-model"``.

Frames: world, z up. Positions in the models are displacements from the step's start point (m).
Forces: the force applied to the robot, N.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..control.admittance import Admittance, AdmittanceParams
from ..control.orientation import OrientationHold, OrientationHoldParams
from ..errors import LearningError, ModelFileError, ParameterError, RecordingError
from ..io.modelfile import load_model, save_model
from ..io.recording import Recording
from ..learning.gmm import GaussianMixture, GMMParams, fit_gmm
from ..learning.gmr import GMR
from ..learning.impedance import StiffnessParams, VirtualSpringModel, fit_stiffness
from ..robot.model import N_V, WmmModel
from ..robot.pinv import WeightedPinv, rim_speed_weights
from ..robot.spec import ARM_VELOCITY_LIMITS
from ..sim.robot_iface import Command, RobotState
from ..validation import finite_array, in_range, nonnegative, positive, positive_int

__all__ = [
    "STEPS",
    "ComanipController",
    "ComanipModel",
    "ControlParams",
    "LearnParams",
    "ReproductionParams",
    "SplitParams",
    "StepSplit",
    "learn_from_recordings",
    "split_demonstration",
    "step_data",
]

STEPS = ("lift", "carry", "lower")
"""The three manipulation steps, in order (the paper's i = 1, 2, 3)."""

MODEL_KIND = "comanip-model"
MODEL_VERSION = 1
_MODE_CODES = {"wait": 0.0, "lift": 1.0, "carry": 2.0, "lower": 3.0, "done": 4.0, "stop": -1.0}


# ============================================================================ parameters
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
        s; on a bad measurement the joint/wheel command ramps linearly to zero over this time.
    velocity_scale : float
        Fraction (0, 1] of the wheel and joint velocity limits the command may reach (the whole
        command is scaled uniformly, so the task direction is kept).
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
    stop_time: float = 0.2
    velocity_scale: float = 0.9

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


@dataclass(frozen=True)
class ReproductionParams:
    """How a learned :class:`ComanipModel` is reproduced (SI units).

    Attributes
    ----------
    targets : tuple of 4 floats or None
        ``(lift dz, carry dx, carry dy, lower |dz|)`` in m; None: the model's (the mean
        demonstrated displacements). Sec 7.3 uses (0.16, 0.9, -1.35, 0.16).
    reach_tolerance : float
        A step's target counts as reached when the remaining displacement is within this
        fraction of the target on every axis (relative, > 0).
    onset_fraction : float
        Lift/lower: the step's clock starts when the displacement exceeds this fraction of the
        target (the robot waits for the user before that).
    timeout_factor : float
        A step also ends when its clock exceeds this times the longest demonstration of the step
        (Sec 7.3: "the number of iterations outstretched the demonstration samples' length").
    wait_max : float
        s; a lift or lower that has not started after this long is abandoned (robot holds).
    blend_start, blend_end : float
        Carry convergence: with progress ``s`` (projection of the displacement on the target
        direction over the target length), the command is ``(1 - b) v_GMR + b v_att``, ``b``
        rising smoothly from 0 at ``blend_start`` to 1 at ``blend_end``.
    attractor_gain : float
        1/s; ``v_att = attractor_gain (target - d)``, its norm capped at
        ``max(|v_GMR|, attractor_speed_min)``.
    attractor_speed_min : float
        m/s, see ``attractor_gain``.
    """

    targets: tuple[float, float, float, float] | None = None
    reach_tolerance: float = 0.01
    onset_fraction: float = 0.03
    timeout_factor: float = 1.0
    wait_max: float = 15.0
    blend_start: float = 0.7
    blend_end: float = 0.95
    attractor_gain: float = 2.0
    attractor_speed_min: float = 0.02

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
        in_range("blend_start", self.blend_start, 0.0, 1.0)
        in_range("blend_end", self.blend_end, self.blend_start, 1.0, low_open=True)
        positive("attractor_gain", self.attractor_gain)
        positive("attractor_speed_min", self.attractor_speed_min)


# ============================================================================ the model
@dataclass(frozen=True, eq=False)
class ComanipModel:
    """What the robot learned from the demonstrations (plain data; save/load).

    Attributes
    ----------
    lift_gmm, lower_gmm : GaussianMixture
        Over ``[dz (m), dz_dot (m/s), f_z (N)]`` of the step (``dz`` from the step's start).
    carry_gmm : GaussianMixture
        Over ``[dx, dy (m), dx_dot, dy_dot (m/s), f_x, f_y (N)]``.
    lift_stiffness, lower_stiffness : array, shape (K,)
        Virtual-spring stiffness per Gaussian, N/m (eq 26, position-marginal weights).
    targets : array, shape (4,)
        Mean demonstrated displacements ``(lift dz, carry dx, carry dy, lower |dz|)``, m.
    step_durations : array, shape (3,)
        Longest demonstration of each step (lift, carry, lower), s.
    spring_ranges : array, shape (2, 2)
        Per lift/lower row: the [min, max] of the demonstrated ``dz`` (m). :meth:`f_est`
        evaluates eq 25 at ``dz`` clamped into it (eq 25 extrapolates without bound outside the
        data; the clamped value is the force at the nearest demonstrated position).
    n_demonstrations : int
    spring_bandwidth : float
        Eq 25's weights ``w_k(z)`` are the responsibilities of the position-marginal mixture
        with every standard deviation multiplied by this factor (1: the EM components as fitted;
        see :class:`LearnParams`).
    info : dict
        How it was learned (JSON-serialisable).
    """

    lift_gmm: GaussianMixture
    carry_gmm: GaussianMixture
    lower_gmm: GaussianMixture
    lift_stiffness: np.ndarray
    lower_stiffness: np.ndarray
    targets: np.ndarray
    step_durations: np.ndarray
    spring_ranges: np.ndarray | None = None
    n_demonstrations: int = 0
    spring_bandwidth: float = 1.0
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        positive("spring_bandwidth", self.spring_bandwidth)
        for name in ("lift_gmm", "carry_gmm", "lower_gmm"):
            if not isinstance(getattr(self, name), GaussianMixture):
                raise ParameterError(name, getattr(self, name), "a GaussianMixture")
        for name, gmm, d in (("lift_gmm", self.lift_gmm, 3), ("lower_gmm", self.lower_gmm, 3)):
            if gmm.n_dims != d:
                raise ParameterError(f"{name}.n_dims", gmm.n_dims, str(d))
        if self.carry_gmm.n_dims != 6:
            raise ParameterError("carry_gmm.n_dims", self.carry_gmm.n_dims, "6")
        ks = finite_array("lift_stiffness", self.lift_stiffness, (self.lift_gmm.n_components,))
        kl = finite_array("lower_stiffness", self.lower_stiffness, (self.lower_gmm.n_components,))
        tg = finite_array("targets", self.targets, (4,))
        sd = finite_array("step_durations", self.step_durations, (3,))
        rng = self.spring_ranges
        rng = np.array([[-np.inf, np.inf]] * 2) if rng is None else np.asarray(rng, dtype=float)
        if rng.shape != (2, 2) or np.any(np.isnan(rng)) or np.any(rng[:, 0] > rng[:, 1]):
            raise ParameterError("spring_ranges", self.spring_ranges, "(2, 2) [min, max] rows")
        rng = rng.copy()
        rng.setflags(write=False)
        object.__setattr__(self, "spring_ranges", rng)
        if np.any(sd <= 0):
            raise ParameterError("step_durations", sd, "three durations > 0 s")
        for name, arr in (
            ("lift_stiffness", ks),
            ("lower_stiffness", kl),
            ("targets", tg),
            ("step_durations", sd),
        ):
            arr = arr.copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        # the reproduction objects: eq 25 on the position-marginal mixture, eq 27 on (dx, dy)
        bw = float(self.spring_bandwidth)
        object.__setattr__(
            self, "lift_spring", VirtualSpringModel(spring_weights(self.lift_gmm, bw), ks)
        )
        object.__setattr__(
            self, "lower_spring", VirtualSpringModel(spring_weights(self.lower_gmm, bw), kl)
        )
        object.__setattr__(self, "carry_gmr", GMR(self.carry_gmm, [0, 1], [2, 3]))

    def spring(self, step: str) -> VirtualSpringModel:
        """The eq-25 model of ``"lift"`` or ``"lower"``."""
        if step == "lift":
            return self.lift_spring
        if step == "lower":
            return self.lower_spring
        raise ParameterError("step", step, "'lift' or 'lower'")

    def gmm(self, step: str) -> GaussianMixture:
        """The step's GMM (``"lift"``, ``"carry"`` or ``"lower"``)."""
        if step not in STEPS:
            raise ParameterError("step", step, f"one of {list(STEPS)}")
        return getattr(self, f"{step}_gmm")

    def f_est(self, step: str, dz: float) -> float:
        """Eq 25: estimated demonstrator force (N, vertical) at displacement ``dz`` (m), with
        ``dz`` clamped into the demonstrated range (``spring_ranges``)."""
        lo, hi = self.spring_ranges[0 if step == "lift" else 1]
        z = min(max(float(dz), lo), hi)
        return float(self.spring(step).force(np.array([z]))[0])

    def carry_velocity(self, d) -> np.ndarray:
        """Eq 27: GMR carry velocity (2,) m/s at the displacement ``d`` (2,) m."""
        return self.carry_gmr.query(np.asarray(d, dtype=float))

    # -- io -----------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the model (kind ``"comanip-model"``, version 1); returns the path written."""
        arrays = {}
        for step in STEPS:
            for key, arr in self.gmm(step)._arrays().items():
                arrays[f"{step}_{key}"] = arr
        arrays["lift_stiffness"] = self.lift_stiffness
        arrays["lower_stiffness"] = self.lower_stiffness
        arrays["targets"] = self.targets
        arrays["step_durations"] = self.step_durations
        arrays["spring_ranges"] = self.spring_ranges
        params = {
            "n_demonstrations": int(self.n_demonstrations),
            "spring_bandwidth": float(self.spring_bandwidth),
            "info": self.info,
            **{f"{s}_gmm": self.gmm(s)._params() for s in STEPS},
        }
        return save_model(path, MODEL_KIND, MODEL_VERSION, arrays, params)

    @classmethod
    def load(cls, path: str | Path) -> ComanipModel:
        """Read a file written by :meth:`save`; raises ModelFileError if corrupt/mismatched."""
        arrays, params, _ = load_model(path, MODEL_KIND, (MODEL_VERSION,))
        gmms = {}
        for step in STEPS:
            sub = {k[len(step) + 1 :]: v for k, v in arrays.items() if k.startswith(f"{step}_")}
            gmms[step] = GaussianMixture._from_file(path, sub, params.get(f"{step}_gmm", {}))
        need = ("lift_stiffness", "lower_stiffness", "targets", "step_durations")
        missing = [n for n in need if n not in arrays]
        if missing:
            raise ModelFileError(f"model file {path} lacks the arrays {missing}")
        try:
            return cls(
                gmms["lift"],
                gmms["carry"],
                gmms["lower"],
                arrays["lift_stiffness"],
                arrays["lower_stiffness"],
                arrays["targets"],
                arrays["step_durations"],
                spring_ranges=arrays.get("spring_ranges"),
                n_demonstrations=int(params.get("n_demonstrations", 0)),
                spring_bandwidth=float(params.get("spring_bandwidth", 1.0)),
                info=params.get("info", {}),
            )
        except ParameterError as exc:
            raise ModelFileError(f"model file {path} holds an invalid model: {exc}") from exc


def spring_weights(gmm: GaussianMixture, bandwidth: float = 1.0) -> GaussianMixture:
    """The 1-D mixture whose responsibilities weight eq 25: the position marginal (dimension
    0) of ``gmm`` with its standard deviations scaled by ``bandwidth``."""
    m = gmm.marginal([0])
    b2 = float(bandwidth) ** 2
    return GaussianMixture(m.priors, m.means, m.covariances * b2, reg_covar=m.reg_covar * b2)


# ============================================================================ controller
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

    Attributes
    ----------
    mode : str
        "wait" (demonstration) / "lift", "carry", "lower", "done" (reproduction), or "stop"
        after a bad measurement (the command ramps to zero and stays there until reset).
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
        else:
            self.targets = None
        self.capability = None
        if self.params.null_space:
            if capability is None:
                from ..robot.capability import ForceCapability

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
        self._sig = dict.fromkeys(
            ("mode", "f_in_z", "f_est", "vx_cmd", "vy_cmd", "vz_cmd", "blend", "table", "rot_err"),
            0.0,
        )
        self._f_last = np.zeros(3)

    def signals(self) -> dict[str, float]:
        """Log columns (the runner prefixes ``ctrl_``): mode code, the z admittance input (N),
        f_est (N), commanded tool velocity (m/s), carry blend factor, table contact (0/1)."""
        return dict(self._sig)

    # -- the loop --------------------------------------------------------------------------
    def step(self, dt: float, state: RobotState) -> Command:
        """One control period: measurement in, wheel and joint rates out (never NaN)."""
        dt = positive("dt", dt)
        if self.mode == "stop":
            return self._ramp(dt)
        bad = self._check(state)
        if bad:
            return self._start_stop(state, bad, dt)
        q = np.asarray(state.q, dtype=float)
        x = np.asarray(state.tool_pos, dtype=float)
        t = float(state.t)
        if self._x_ref is None:
            self._x_ref = x.copy()
            self._z_table = x[2]
            self._q0 = q[3:].copy()
            self._enter(self.mode, t, x)
        force = self._f_last if state.wrench_world is None else np.asarray(state.wrench_world[:3])
        self._f_last = force
        if self.skill is None:
            lin = self._demonstration(dt, x, force)
        else:
            lin = self._reproduce(dt, t, x, force)
        lin = _cap_norm(lin, self.params.linear_speed_max)
        omega = self.orientation.step(dt, state.tool_rot, state.tool_vel[3:])
        self._sig["rot_err"] = float(np.linalg.norm(self.orientation.error_))
        xdot = np.concatenate((lin, omega))
        J = self.model.jacobian(q, "tool")
        v_n = self._null_velocity(q)
        try:
            v = self._pinv.solve(J, xdot, v_n)
        except ParameterError:
            return self._start_stop(state, "singular", dt)
        ratio = float(np.max(np.abs(v) / self.velocity_limits))
        if ratio > 1.0:
            v = v / ratio
        if not np.isfinite(v).all():
            return self._start_stop(state, "non_finite_command", dt)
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
        rp = self.reproduction
        kp = self.params.position_gain
        mode = self.mode
        if mode == "done":
            self._sig.update(f_est=0.0, blend=0.0)
            return kp * (self._x_ref - x)
        d = x - self._step_start
        i = STEPS.index(mode)
        limit = rp.timeout_factor * float(self.skill.step_durations[i])
        if mode in ("lift", "lower"):
            target = self.targets[0] if mode == "lift" else self.targets[3]
            sign = 1.0 if mode == "lift" else -1.0
            f_est = self.skill.f_est(mode, d[2])
            vz = self._z_admittance(dt, force[2] + f_est)
            progress = sign * d[2]
            # convergence: near the target the admittance velocity is blended into a
            # proportional approach to it (as in the carry)
            b = _smoothstep(progress / target, rp.blend_start, rp.blend_end)
            err = self._x_ref - x
            v_adm = vz + self.params.tracking_gain * err[2]
            v_att = rp.attractor_gain * (sign * target - d[2])
            cap = max(abs(v_adm), rp.attractor_speed_min)
            v_att = max(-cap, min(cap, v_att))
            if b > 0.0:
                self._x_ref[2] = x[2]
            self._sig.update(f_est=f_est, blend=b)
            lin = np.array([kp * err[0], kp * err[1], (1.0 - b) * v_adm + b * v_att])
            if math.isnan(self._onset_t) and progress > rp.onset_fraction * target:
                self._onset_t = t
            on_table = self._sig["table"] > 0 and progress > 0.9 * target
            if progress >= (1.0 - rp.reach_tolerance) * target:
                self._finish(t, x, "reached")
            elif mode == "lower" and on_table:
                self._finish(t, x, "table")
            elif not math.isnan(self._onset_t) and t - self._onset_t > limit:
                self._finish(t, x, "timeout")
            elif math.isnan(self._onset_t) and t - self._step_t0 > rp.wait_max:
                self._finish(t, x, "abandoned")
            return lin
        # carry: GMR velocity in x, y blended with a convergence term; z held
        goal = self.targets[1:3]
        v_xy, blend = self._carry_velocity(d[:2], goal)
        self._x_ref[:2] = x[:2]
        self._sig.update(f_est=0.0, blend=blend, f_in_z=0.0, table=0.0)
        lin = np.array([v_xy[0], v_xy[1], kp * (self._x_ref[2] - x[2])])
        tol = rp.reach_tolerance * np.abs(goal)
        if np.all(np.abs(goal - d[:2]) <= tol):
            self._finish(t, x, "reached")
        elif t - self._onset_t > limit:
            self._finish(t, x, "timeout")
        return lin

    def _carry_velocity(self, d: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, float]:
        rp = self.reproduction
        length = float(np.linalg.norm(goal))
        s = float(d @ goal) / (length * length)
        try:
            v_g = self.skill.carry_velocity(d)
        except ParameterError:  # far outside the demonstrations: attractor only
            v_g = np.zeros(2)
        b = _smoothstep(s, rp.blend_start, rp.blend_end)
        cap = max(float(np.linalg.norm(v_g)), rp.attractor_speed_min)
        v_a = _cap_norm(rp.attractor_gain * (goal - d), cap)
        return (1.0 - b) * v_g + b * v_a, b

    # -- safety ----------------------------------------------------------------------------
    def _check(self, state: RobotState) -> str:
        for name, val in (("q", state.q), ("tool_pos", state.tool_pos), ("tool_rot", state.tool_rot),
                          ("tool_vel", state.tool_vel)):  # fmt: skip
            if not np.all(np.isfinite(np.asarray(val, dtype=float))):
                return f"non_finite_{name}"
        if state.wrench_world is not None:
            w = np.asarray(state.wrench_world, dtype=float)
            if w.shape != (6,) or not np.all(np.isfinite(w)):
                return "non_finite_wrench"
        return ""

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
        v_n = np.zeros(N_V)
        if self.capability is not None:
            v_c = self.capability.null_velocity(q)
            if np.all(np.isfinite(v_c)):
                v_n += v_c
        v_n[4:] += self.params.posture_gain * (self._q0 - q[3:])
        # do not drive a joint that is close to its limit further into it
        qm = q[3:]
        lo, hi = self.model.q_lower, self.model.q_upper
        push = ((qm - lo < 0.05) & (v_n[4:] < 0)) | ((hi - qm < 0.05) & (v_n[4:] > 0))
        v_n[4:][push] = 0.0
        return v_n


def _smoothstep(s: float, lo: float, hi: float) -> float:
    """0 below ``lo``, 1 above ``hi``, ``3u^2 - 2u^3`` between (``u`` the position in it)."""
    if s <= lo:
        return 0.0
    if s >= hi:
        return 1.0
    u = (s - lo) / (hi - lo)
    return u * u * (3.0 - 2.0 * u)


def _cap_norm(v: np.ndarray, cap: float) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v * (cap / n) if n > cap else v


# ============================================================================ splitting
@dataclass(frozen=True)
class SplitParams:
    """Thresholds of :func:`split_demonstration` (SI units).

    Attributes
    ----------
    smooth : float
        Width of the moving-average filter on the velocities, s.
    vertical_on, horizontal_on : float
        m/s; a step is detected where the vertical speed (lift, lower) or the horizontal speed
        (carry) exceeds this.
    edge_fraction, end_fraction : float
        The detected interval is extended backward while the speed stays above
        ``edge_fraction`` of the interval's peak speed, and forward while it stays above
        ``end_fraction`` of it (hysteresis: the "off" thresholds are low; the end one is
        higher because a step ends with a slow settling creep, the onset is crisp).
    min_duration : float
        s; shorter detections are ignored.
    """

    smooth: float = 0.05
    vertical_on: float = 0.02
    horizontal_on: float = 0.05
    edge_fraction: float = 0.01
    end_fraction: float = 0.01
    min_duration: float = 0.5

    def __post_init__(self):
        nonnegative("smooth", self.smooth)
        positive("vertical_on", self.vertical_on)
        positive("horizontal_on", self.horizontal_on)
        in_range("edge_fraction", self.edge_fraction, 0.0, 0.5, low_open=True)
        in_range("end_fraction", self.end_fraction, 0.0, 0.5, low_open=True)
        nonnegative("min_duration", self.min_duration)


@dataclass(frozen=True)
class StepSplit:
    """Sample ranges ``[start, stop)`` and times (s) of the three steps of one recording."""

    lift: tuple[int, int]
    carry: tuple[int, int]
    lower: tuple[int, int]
    times: dict

    def bounds(self, step: str) -> tuple[int, int]:
        if step not in STEPS:
            raise ParameterError("step", step, f"one of {list(STEPS)}")
        return getattr(self, step)


def _velocity(rec: Recording, axis: str) -> np.ndarray:
    name = f"tool_v{axis}"
    if name in rec:
        return np.asarray(rec[name], dtype=float)
    return np.gradient(np.asarray(rec[f"tool_{axis}"], dtype=float), np.asarray(rec["t"]))


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    if n <= 1:
        return x
    kernel = np.ones(n) / n
    pad = n // 2
    xp = np.pad(x, (pad, n - 1 - pad), mode="edge")
    return np.convolve(xp, kernel, mode="valid")


def _intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    m = np.concatenate(([False], mask, [False])).astype(np.int8)
    edges = np.flatnonzero(np.diff(m))
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))


def _grow(speed: np.ndarray, a: int, b: int, low: float, high: float) -> tuple[int, int]:
    while a > 0 and speed[a - 1] > low:
        a -= 1
    while b < speed.size and speed[b] > high:
        b += 1
    return a, b


def split_demonstration(rec: Recording, params: SplitParams | None = None) -> StepSplit:
    """Split a demonstration into lift / carry / lower from the tool velocity.

    The lift is the first interval of upward vertical speed above ``vertical_on`` (lasting at
    least ``min_duration``), the carry the first interval of horizontal speed above
    ``horizontal_on`` after it, the lower the first downward vertical interval after the carry.
    Each is then grown outward while the speed exceeds ``edge_fraction`` of its peak (so the
    boundaries sit at the motion's onset and end, not at the detection threshold).

    Raises
    ------
    RecordingError
        Missing columns, or one of the steps is not found.
    """
    params = params or SplitParams()
    for name in ("t", "tool_x", "tool_y", "tool_z"):
        rec[name]  # raises RecordingError naming the column
    t = np.asarray(rec["t"], dtype=float)
    if t.size < 10:
        raise RecordingError(f"recording has {t.size} rows: too short to split")
    dt = float(np.median(np.diff(t)))
    n = max(1, int(round(params.smooth / dt)))
    vz = _smooth(_velocity(rec, "z"), n)
    vh = _smooth(np.hypot(_velocity(rec, "x"), _velocity(rec, "y")), n)
    min_len = int(round(params.min_duration / dt))

    def core(speed, mask, after):
        for a, b in _intervals(mask):
            if a >= after and b - a >= min_len:
                return a, b
        return None

    def grow(speed, c):
        peak = float(speed[c[0] : c[1]].max())
        return _grow(speed, c[0], c[1], params.edge_fraction * peak, params.end_fraction * peak)

    avz = np.abs(vz)
    lift_c = core(avz, (vz > 0) & (avz > params.vertical_on), 0)
    if lift_c is None:
        raise RecordingError(f"{_label(rec)}: no lift (upward tool motion) found")
    carry_c = core(vh, vh > params.horizontal_on, lift_c[1])
    if carry_c is None:
        raise RecordingError(f"{_label(rec)}: no carry (horizontal motion) after the lift")
    lower_c = core(avz, (vz < 0) & (avz > params.vertical_on), carry_c[1])
    if lower_c is None:
        raise RecordingError(f"{_label(rec)}: no lower (downward tool motion) after the carry")
    lift, carry, lower = grow(avz, lift_c), grow(vh, carry_c), grow(avz, lower_c)
    # neighbouring steps never overlap: a slow creep at the end of one step (or a drift before
    # the next) belongs to it only until the neighbour's detected core begins
    lift = (lift[0], min(lift[1], carry[0], carry_c[0]))
    carry = (max(carry[0], lift[1], lift_c[1]), min(carry[1], lower[0], lower_c[0]))
    lower = (max(lower[0], carry[1], carry_c[1]), lower[1])
    times = {
        s: (float(t[a]), float(t[min(b, t.size - 1)]))
        for s, (a, b) in zip(STEPS, (lift, carry, lower), strict=True)
    }
    return StepSplit(lift, carry, lower, times)


def _label(rec: Recording) -> str:
    return f"recording {rec.path}" if getattr(rec, "path", None) else "recording"


# ============================================================================ learning
@dataclass(frozen=True)
class LearnParams:
    """Parameters of :func:`learn_from_recordings`.

    Attributes
    ----------
    n_components : tuple of 3 ints
        K per step (Sec 7.3: 10, 12, 10).
    gmm : GMMParams
        EM settings (its ``n_components`` is replaced per step).
    stiffness : StiffnessParams
        Eq 26 settings.
    force_column : str
        Column with the demonstrator's force; ``"demonstrator"`` -> ``demonstrator_fx/fy/fz``
        (known in the simulator). For a lab recording give ``"f"`` (the measured ``fx, fy,
        fz``) together with ``static_load``.
    static_load : tuple of 3 floats
        N, subtracted from the force columns: for a lab recording the measured force while the
        object is held still (its weight share on the robot, e.g. ``(0, 0, -share m g)``).
    spring_bandwidth : float
        Scale of the position-marginal standard deviations in eq 25's weights (default 5).
        With the EM components' own widths (1) the components barely overlap in z, so eq 25
        is close to ``K_k (mu_k - z)`` near each centre: zero force at every centre, and the
        least squares of eq 26 leaves ~30 N RMS on a 50 N profile. Widened weights overlap and
        the same eq 26 fits the demonstrated force to ~3-4 N RMS (docs/equations.md).
    split : SplitParams
    stride : int
        Keep every ``stride``-th sample (100 Hz recordings: 1).
    """

    n_components: tuple[int, int, int] = (10, 12, 10)
    gmm: GMMParams = field(default_factory=lambda: GMMParams(reg_covar=1e-6, seed=0))
    stiffness: StiffnessParams = field(default_factory=lambda: StiffnessParams(ridge=1e-6))
    force_column: str = "demonstrator"
    static_load: tuple[float, float, float] = (0.0, 0.0, 0.0)
    spring_bandwidth: float = 5.0
    split: SplitParams = field(default_factory=SplitParams)
    stride: int = 1

    def __post_init__(self):
        if len(self.n_components) != 3:
            raise ParameterError(
                "n_components", self.n_components, "three ints (lift, carry, lower)"
            )
        for i, k in enumerate(self.n_components):
            positive_int(f"n_components[{i}]", k)
        finite_array("static_load", self.static_load, (3,))
        if not isinstance(self.force_column, str) or not self.force_column:
            raise ParameterError("force_column", self.force_column, "a column-name prefix")
        positive_int("stride", self.stride)
        positive("spring_bandwidth", self.spring_bandwidth)


def _forces(rec: Recording, params: LearnParams) -> np.ndarray:
    pre = params.force_column
    names = ("fx", "fy", "fz") if pre == "f" else tuple(f"{pre}_f{a}" for a in "xyz")
    f = rec.stack(list(names))
    return f - np.asarray(params.static_load, dtype=float)


def step_data(rec: Recording, split: StepSplit, step: str, params: LearnParams | None = None):
    """Data points of one step of one recording (Sec 6.1), positions from the step's start.

    Returns
    -------
    array, shape (T, 3) for lift/lower ``[dz, dz_dot, f_z]``, (T, 6) for the carry
    ``[dx, dy, dx_dot, dy_dot, f_x, f_y]`` (m, m/s, N).
    """
    params = params or LearnParams()
    a, b = split.bounds(step)
    sl = slice(a, b, params.stride)
    pos = rec.stack(["tool_x", "tool_y", "tool_z"])[sl]
    vel = np.column_stack([_velocity(rec, ax) for ax in "xyz"])[sl]
    f = _forces(rec, params)[sl]
    d = pos - pos[0]
    if step == "carry":
        return np.column_stack((d[:, :2], vel[:, :2], f[:, :2]))
    return np.column_stack((d[:, 2], vel[:, 2], f[:, 2]))


def learn_from_recordings(recordings, params: LearnParams | None = None) -> ComanipModel:
    """Learn the co-manipulation skill from demonstrations (Secs 6.1-6.3).

    Parameters
    ----------
    recordings : sequence of Recording or paths
        Demonstrations (columns t, tool_x/y/z, tool_vx/vy/vz (or derived), the force columns).
    params : LearnParams, optional

    Returns
    -------
    ComanipModel
        GMMs per step on ``[position, velocity, force]``, the lift/lower virtual-spring stiffness
        (eq 26 with position-marginal weights), GMR (dx, dy) -> (dx_dot, dy_dot), the mean step
        displacements (targets) and the longest step durations.

    Raises
    ------
    LearningError
        No recordings, or too little data for the requested K.
    """
    params = params or LearnParams()
    if isinstance(recordings, Recording | str | Path):
        recordings = [recordings]
    recs = [r if isinstance(r, Recording) else Recording.load(r) for r in recordings]
    if not recs:
        raise LearningError("learn_from_recordings needs at least one demonstration")
    data = {s: [] for s in STEPS}
    disp = {s: [] for s in STEPS}
    durations = {s: [] for s in STEPS}
    for rec in recs:
        split = split_demonstration(rec, params.split)
        t = np.asarray(rec["t"])
        pos = rec.stack(["tool_x", "tool_y", "tool_z"])
        for s in STEPS:
            a, b = split.bounds(s)
            data[s].append(step_data(rec, split, s, params))
            disp[s].append(pos[b - 1] - pos[a])
            durations[s].append(float(t[b - 1] - t[a]))
    gmms, springs = {}, {}
    for i, s in enumerate(STEPS):
        X = np.vstack(data[s])
        k = params.n_components[i]
        if X.shape[0] < 5 * k:
            raise LearningError(f"step {s}: {X.shape[0]} samples are too few for K = {k}")
        gp = GMMParams(**{**asdict(params.gmm), "n_components": k})
        gmms[s] = fit_gmm(X, gp)
        if s != "carry":
            w = spring_weights(gmms[s], params.spring_bandwidth)
            springs[s] = fit_stiffness(w, X[:, :1], [0], X[:, 2], params.stiffness)
    targets = np.array(
        [
            np.mean([d[2] for d in disp["lift"]]),
            np.mean([d[0] for d in disp["carry"]]),
            np.mean([d[1] for d in disp["carry"]]),
            -np.mean([d[2] for d in disp["lower"]]),
        ]
    )
    info = {
        "n_components": list(params.n_components),
        "force_column": params.force_column,
        "static_load": list(params.static_load),
        "reg_covar": params.gmm.reg_covar,
        "stiffness_ridge": params.stiffness.ridge,
        "spring_bandwidth": params.spring_bandwidth,
        "residual_rms_N": {s: springs[s].residual_rms for s in ("lift", "lower")},
        "mean_durations_s": {s: float(np.mean(durations[s])) for s in STEPS},
    }
    return ComanipModel(
        gmms["lift"],
        gmms["carry"],
        gmms["lower"],
        springs["lift"].stiffness,
        springs["lower"].stiffness,
        targets,
        np.array([max(durations[s]) for s in STEPS]),
        spring_ranges=np.array(
            [
                [np.vstack(data[s])[:, 0].min(), np.vstack(data[s])[:, 0].max()]
                for s in ("lift", "lower")
            ]
        ),
        n_demonstrations=len(recs),
        spring_bandwidth=params.spring_bandwidth,
        info=info,
    )
