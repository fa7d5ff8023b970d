"""F/T sensor tare at start: hands off, the robot still, a few seconds of samples -> the bias.

What a wrist F/T sensor reports at rest is ``w_raw = w_tool(R_s) + b + noise``: the weight of
everything mounted after it (the end-effector and, if any, a payload) seen in the sensor frame,
plus the sensor's offset ``b`` (mounting preload, temperature; a few N to tens of N on an Axia80)
plus noise. :func:`tare` holds the robot still with zero commands, collects ``duration_s`` of
samples, and estimates

``b = mean(w_raw) - w_tool(R_s)``,  ``w_tool = [R_s^T (0, 0, -m g),  c x R_s^T (0, 0, -m g)]``

with ``m`` and ``c`` (the centre of mass in the sensor frame, m) from the model
(:func:`tool_load`, robot/spec.py; a payload adds its own mass and centre). The orientation
``R_s`` is the mean sensor orientation of the samples (the robot does not move). The bias is in
the sensor frame and does not change with the pose; whatever the model's masses get wrong is
absorbed into ``b`` at the tare pose (so tare at the pose of the run).

The tare refuses (:class:`TareError`, the message says which check and by how much) when:

- the robot moves: a joint rate above ``max_joint_rate`` or a base speed above
  ``max_base_speed`` in any sample (someone pushes the base, the arm is not braked);
- the samples vary beyond the sensor's noise: the standard deviation of a force (torque)
  component above ``noise_factor`` times the sensor's noise sigma, or the mean of the second
  half differing from the first's by more than ``drift_factor`` noise sigmas (a hand on the
  handle is never as still as the sensor's noise);
- the bias is implausibly large (above ``max_bias_force_N`` / ``max_bias_torque_Nm``: a steady
  lean, a payload the model does not know), or too few samples arrived (the sensor is silent).

:class:`TaredRobot` wraps a :class:`~wmm_assist.core.types.Robot` and subtracts the bias from
every sample it reads: ``wrench`` (sensor frame) by ``b``, and ``wrench_world`` (world frame at
the sensor origin, tool weight already removed by the backend) by ``[R_s b_f, R_s b_tau]``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.constants import GRAVITY
from ..core.errors import ParameterError, WmmAssistError
from ..core.types import Command, Robot, RobotState, WrenchSample
from ..core.validation import finite_array, in_range, nonnegative, positive, positive_int
from ..robot.spec import RobotSpec


class TareError(WmmAssistError):
    """The tare was refused: the robot moved, the wrench varied beyond the sensor's noise
    (somebody touches it), the bias is implausible, or too few samples arrived."""

    exit_code = 6


def tool_load(
    spec: RobotSpec | None = None,
    end_effector: str = "walker",
    payload_mass: float = 0.0,
    payload_com=(0.0, 0.0, 0.0),
) -> tuple[float, np.ndarray]:
    """Mass (kg) and centre of mass (3,) in the sensor frame (m) of what hangs on the sensor.

    The end-effector's from ``spec`` (walker handle: ``walker.mass`` at ``standoff`` along the
    sensor's z; object attachment: ``attachment.mass`` at ``length / 2``), plus a payload of
    ``payload_mass`` (kg, >= 0) at ``payload_com`` (sensor frame, m).
    """
    spec = spec or RobotSpec()
    if end_effector == "walker":
        m, c = spec.walker.mass, np.array([0.0, 0.0, spec.walker.standoff])
    elif end_effector == "attachment":
        m, c = spec.attachment.mass, np.array([0.0, 0.0, spec.attachment.length / 2.0])
    else:
        raise ParameterError("end_effector", end_effector, "'walker' or 'attachment'")
    mp = nonnegative("payload_mass", payload_mass)
    cp = finite_array("payload_com", payload_com, (3,))
    total = m + mp
    return total, (m * c + mp * cp) / total


def load_wrench(sensor_rot, mass: float, com) -> np.ndarray:
    """The wrench (6,) the weight of ``mass`` (kg) at ``com`` (sensor frame, m) applies to the
    sensor, in the sensor frame, for a sensor orientation ``sensor_rot`` (3, 3; sensor -> world)."""
    R = finite_array("sensor_rot", sensor_rot, (3, 3))
    f = R.T @ np.array([0.0, 0.0, -GRAVITY * float(mass)])
    return np.concatenate((f, np.cross(np.asarray(com, dtype=float), f)))


@dataclass(frozen=True)
class TareParams:
    """How the tare samples and what it accepts.

    duration_s : float
        Time over which samples are collected, s in (0, 60] (default 2 s: 200 samples at 100 Hz).
    min_samples : int
        Fewest distinct samples (by stamp) accepted, >= 10.
    force_noise_N, torque_noise_Nm : float
        The sensor's noise sigma (> 0; defaults: Axia80, 0.2 N and 0.05 Nm, as the simulator).
    noise_factor : float
        A component's standard deviation may reach this many noise sigmas (> 1; default 3).
    drift_factor : float
        The second half's mean may differ from the first's by this many noise sigmas (> 0;
        default 1.5; a half's mean of 100 samples has a sigma of 0.14 noise sigmas).
    max_joint_rate, max_base_speed : float
        Largest |joint rate| (rad/s) and base speed (m/s, rad/s for yaw) still "still" (> 0).
    max_bias_force_N, max_bias_torque_Nm : float
        Largest plausible bias per component (> 0; defaults 60 N and 4 Nm, about 12 % and 20 % of
        the Axia80's range).
    period_s : float
        Time between reads while sampling (s, > 0; default 10 ms).
    timeout_s : float
        Longest wait for the samples (s, > ``duration_s``; default ``duration_s + 5``).
    """

    duration_s: float = 2.0
    min_samples: int = 50
    force_noise_N: float = 0.2
    torque_noise_Nm: float = 0.05
    noise_factor: float = 3.0
    drift_factor: float = 1.5
    max_joint_rate: float = 0.01
    max_base_speed: float = 0.01
    max_bias_force_N: float = 60.0
    max_bias_torque_Nm: float = 4.0
    period_s: float = 0.01
    timeout_s: float | None = None

    def __post_init__(self):
        in_range("duration_s", self.duration_s, 0.0, 60.0, low_open=True)
        positive_int("min_samples", self.min_samples, 10)
        positive("force_noise_N", self.force_noise_N)
        positive("torque_noise_Nm", self.torque_noise_Nm)
        if not (isinstance(self.noise_factor, int | float) and self.noise_factor > 1.0):
            raise ParameterError("noise_factor", self.noise_factor, "a number > 1")
        for name in (
            "drift_factor",
            "max_joint_rate",
            "max_base_speed",
            "max_bias_force_N",
            "max_bias_torque_Nm",
            "period_s",
        ):
            positive(name, getattr(self, name))
        if self.timeout_s is not None and not self.timeout_s > self.duration_s:
            raise ParameterError("timeout_s", self.timeout_s, f"> duration_s = {self.duration_s}")

    @property
    def sigma(self) -> np.ndarray:
        """The noise sigma per component (6,)."""
        return np.array([self.force_noise_N] * 3 + [self.torque_noise_Nm] * 3)


@dataclass(frozen=True)
class Tare:
    """The result of :func:`tare`, all in the sensor frame.

    bias (6,): N, Nm; mean (6,): the mean raw sample; std (6,): its standard deviation; load
    (6,): the modelled tool/payload wrench subtracted; sensor_rot (3, 3); n: samples used;
    t0, t1: the first and last sample's stamp (s); mass (kg) and com (3,) (m) used.
    """

    bias: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    load: np.ndarray
    sensor_rot: np.ndarray
    n: int
    t0: float
    t1: float
    mass: float
    com: np.ndarray

    def as_dict(self) -> dict:
        out = {}
        for k, v in self.__dict__.items():
            out[k] = v.tolist() if isinstance(v, np.ndarray) else v
        return out

    def summary(self) -> str:
        """One line: the bias and the noise."""
        b, s = self.bias, self.std
        return (
            f"tare: {self.n} samples over {self.t1 - self.t0:.2f} s, bias f = "
            f"({b[0]:+.2f}, {b[1]:+.2f}, {b[2]:+.2f}) N, tau = ({b[3]:+.3f}, {b[4]:+.3f}, "
            f"{b[5]:+.3f}) Nm, noise {s[:3].max():.2f} N / {s[3:].max():.3f} Nm"
        )


_AXES = ("f_x", "f_y", "f_z", "tau_x", "tau_y", "tau_z")


def tare(
    robot: Robot,
    params: TareParams | None = None,
    *,
    mass: float | None = None,
    com=None,
    spec: RobotSpec | None = None,
    end_effector: str = "walker",
    wait: Callable[[], None] | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> Tare:
    """Hold ``robot`` still (zero commands), collect ``params.duration_s`` of F/T samples and
    return the :class:`Tare`, or raise :class:`TareError` (see the module docstring).

    ``mass``/``com``: the load on the sensor (default :func:`tool_load` of ``spec`` and
    ``end_effector``). ``wait()`` is called between reads (default: sleep ``params.period_s``;
    the simulator passes a function that advances the physics). The duration is measured on the
    samples' stamps; ``timeout_s`` on ``clock`` (wall time).
    """
    p = params or TareParams()
    if mass is None:
        mass, com = tool_load(spec, end_effector)
    else:
        mass = nonnegative("mass", mass)
        com = finite_array("com", (0.0, 0.0, 0.0) if com is None else com, (3,))
    wait = wait or (lambda: time.sleep(p.period_s))
    timeout = p.timeout_s if p.timeout_s is not None else p.duration_s + 5.0
    stop = Command(np.zeros(4), np.zeros(7))
    samples: list[np.ndarray] = []
    rots = np.zeros((3, 3))
    stamps: list[float] = []
    last = None
    end = clock() + timeout
    while True:
        robot.send(stop)
        state = robot.read()
        _check_still(state, p)
        w = state.wrench
        if w is not None and w.stamp != last:
            last = w.stamp
            if not np.isfinite(w.wrench).all() or w.out_of_range:
                raise TareError(
                    f"tare refused: the F/T sample at t = {w.stamp:.3f} s is "
                    + ("out of range" if w.out_of_range else "not finite")
                    + f" ({np.round(w.wrench, 2).tolist()})"
                )
            samples.append(np.array(w.wrench, dtype=float))
            stamps.append(float(w.stamp))
            rots += state.sensor_rot
            if stamps[-1] - stamps[0] >= p.duration_s - 1e-9 and len(samples) >= p.min_samples:
                break
        if clock() > end:
            raise TareError(
                f"tare refused: {len(samples)} F/T samples in {timeout:.1f} s, need "
                f"{p.min_samples} over {p.duration_s} s (is the sensor publishing?)"
            )
        wait()
    robot.send(stop)
    W = np.array(samples)
    R = _nearest_rotation(rots / len(samples))
    load = load_wrench(R, mass, com)
    mean, std = W.mean(axis=0), W.std(axis=0, ddof=1)
    sigma = p.sigma
    _check_noise(W, mean, std, sigma, p)
    bias = mean - load
    _check_bias(bias, p)
    return Tare(bias, mean, std, load, R, len(samples), stamps[0], stamps[-1], float(mass), com)


def _check_still(state: RobotState, p: TareParams) -> None:
    qd = np.asarray(state.q_dot, dtype=float)
    base = float(np.max(np.abs(qd[:3])))
    arm = float(np.max(np.abs(qd[3:])))
    if not (base <= p.max_base_speed):
        raise TareError(
            f"tare refused: the base moves ({base:.4f} m/s or rad/s > {p.max_base_speed} at "
            f"t = {state.t:.3f} s); keep the robot still and hands off"
        )
    if not (arm <= p.max_joint_rate):
        raise TareError(
            f"tare refused: the arm moves ({arm:.4f} rad/s > {p.max_joint_rate} at "
            f"t = {state.t:.3f} s); keep the robot still and hands off"
        )


def _check_noise(W, mean, std, sigma, p: TareParams) -> None:
    worst = int(np.argmax(std / sigma))
    if std[worst] > p.noise_factor * sigma[worst]:
        raise TareError(
            f"tare refused: {_AXES[worst]} varies by {std[worst]:.3f} (std) > "
            f"{p.noise_factor:g} x the sensor noise {sigma[worst]:g}; is somebody touching the "
            "robot? Hands off and retry"
        )
    half = len(W) // 2
    drift = np.abs(W[half:].mean(axis=0) - W[:half].mean(axis=0))
    worst = int(np.argmax(drift / sigma))
    if drift[worst] > p.drift_factor * sigma[worst]:
        raise TareError(
            f"tare refused: {_AXES[worst]} drifts by {drift[worst]:.3f} between the halves of "
            f"the tare (> {p.drift_factor:g} x the sensor noise {sigma[worst]:g}); is somebody "
            "touching the robot? Hands off and retry"
        )


def _check_bias(bias, p: TareParams) -> None:
    limit = np.array([p.max_bias_force_N] * 3 + [p.max_bias_torque_Nm] * 3)
    worst = int(np.argmax(np.abs(bias) / limit))
    if abs(bias[worst]) > limit[worst]:
        raise TareError(
            f"tare refused: the {_AXES[worst]} bias {bias[worst]:+.2f} exceeds "
            f"+-{limit[worst]:g} (a steady lean on the robot, or a load the model does not know)"
        )


def _nearest_rotation(M: np.ndarray) -> np.ndarray:
    U, _, Vt = np.linalg.svd(M)
    R = U @ Vt
    if np.linalg.det(R) < 0:
        U[:, -1] = -U[:, -1]
        R = U @ Vt
    return R


class TaredRobot:
    """A :class:`~wmm_assist.core.types.Robot` whose F/T samples have the tare's bias removed
    (``wrench`` and ``wrench_world``, see the module docstring); everything else passes through.

    ``tare`` may be replaced later (:meth:`retare`), e.g. after a hands-off check of the bias.
    """

    def __init__(self, robot: Robot, tare: Tare):
        self.robot = robot
        self.retare(tare)

    def retare(self, tare: Tare) -> None:
        b = finite_array("tare.bias", tare.bias, (6,))
        self.tare = tare
        self._bf, self._bt = b[:3].copy(), b[3:].copy()
        self._b = b.copy()

    @property
    def t(self) -> float:
        return self.robot.t

    def read(self) -> RobotState:
        s = self.robot.read()
        w = s.wrench
        if w is None:
            return s
        s.wrench = WrenchSample(w.stamp, w.wrench - self._b, w.out_of_range)
        if s.wrench_world is not None:
            R = s.sensor_rot
            s.wrench_world = s.wrench_world - np.concatenate((R @ self._bf, R @ self._bt))
        return s

    def send(self, command: Command) -> None:
        self.robot.send(command)

    def __getattr__(self, name):  # stop(), close(), matched(), ... of the wrapped robot
        return getattr(self.robot, name)


def residual(tare_: Tare, samples) -> np.ndarray:
    """Mean residual (6,) of hands-off samples (n, 6, sensor frame, same pose) after the tare:
    ``mean(samples) - load - bias``; near zero (within noise / sqrt(n)) when the bias holds."""
    W = finite_array("samples", samples, (None, 6))
    if len(W) == 0:
        raise ParameterError("samples", samples, "at least one sample (n, 6)")
    out = W.mean(axis=0) - tare_.load - tare_.bias
    return out if math.isfinite(float(out.sum())) else np.full(6, np.nan)
