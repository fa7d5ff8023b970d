"""The learned co-manipulation skill: GMMs per step, virtual springs (eqs 25-26), carry GMR
(eq 27), one convergent dynamical system per step (:mod:`wmm_assist.learning.ds`), targets,
step lengths, the object's mass and the payload load; saved as kind ``"comanip-model"``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...core.errors import ModelFileError, ParameterError
from ...core.validation import finite_array, positive
from ...io.modelfile import load_model, save_model
from ...learning.ds import LpvDs
from ...learning.mixture.gmm import GaussianMixture
from ...learning.mixture.gmr import GMR
from ...learning.mixture.springs import VirtualSpringModel
from .steps import STEPS

MODEL_KIND = "comanip-model"
MODEL_VERSION = 2
"""2: one LPV dynamical system per step, the object mass and the payload load (issue 16)."""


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
    motion : dict of LpvDs or None
        ``{"lift", "carry", "lower"}`` -> the step's convergent motion (1-D ``dz`` for lift and
        lower, 2-D ``(dx, dy)`` for the carry; m, m/s; attractor at the step's mean demonstrated
        displacement). None: a model without them (cannot be reproduced).
    mass : float
        The object's mass the demonstrations were made with, kg (NaN: unknown).
    static_load : array, shape (3,)
        N, the payload's static force on the robot's F/T sensor (its weight share, world frame)
        that the learner subtracted from the measured wrench; the reproduction subtracts it too.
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
    motion: dict | None = None
    mass: float = float("nan")
    static_load: np.ndarray = field(default_factory=lambda: np.zeros(3))
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        positive("spring_bandwidth", self.spring_bandwidth)
        if self.motion is not None:
            dims = {"lift": 1, "carry": 2, "lower": 1}
            if not isinstance(self.motion, dict) or set(self.motion) != set(STEPS):
                raise ParameterError("motion", self.motion, f"a dict with keys {list(STEPS)}")
            for s, ds in self.motion.items():
                if not isinstance(ds, LpvDs) or ds.n_dims != dims[s]:
                    raise ParameterError(f"motion[{s!r}]", ds, f"an LpvDs of {dims[s]} dims")
            object.__setattr__(self, "motion", dict(self.motion))
        m = float(self.mass)
        if not (math.isnan(m) or 0.0 < m <= 100.0):
            raise ParameterError("mass", self.mass, "NaN (unknown) or (0, 100] kg")
        object.__setattr__(self, "mass", m)
        sl = finite_array("static_load", self.static_load, (3,)).copy()
        sl.setflags(write=False)
        object.__setattr__(self, "static_load", sl)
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

    def ds(self, step: str) -> LpvDs:
        """The step's convergent motion (see ``motion``); ModelFileError-free: raises
        ParameterError for a model learned without them."""
        if step not in STEPS:
            raise ParameterError("step", step, f"one of {list(STEPS)}")
        if self.motion is None:
            raise ParameterError("motion", None, "a model learned with its step motions")
        return self.motion[step]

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
        arrays["static_load"] = self.static_load
        ds_params = {}
        for step, ds in (self.motion or {}).items():
            for key, arr in ds.gmm._arrays().items():
                arrays[f"ds_{step}_gmm_{key}"] = arr
            for key in ("A", "P", "goal", "start"):
                arrays[f"ds_{step}_{key}"] = getattr(ds, key)
            ds_params[step] = {"gmm": ds.gmm._params(), "size": ds.size, "rate": ds.rate,
                               "info": ds.info}  # fmt: skip
        params = {
            "n_demonstrations": int(self.n_demonstrations),
            "spring_bandwidth": float(self.spring_bandwidth),
            "mass_kg": None if math.isnan(self.mass) else float(self.mass),
            "motion": ds_params,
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
        motion = _load_motion(path, arrays, params.get("motion") or {})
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
                motion=motion,
                mass=math.nan if params.get("mass_kg") is None else float(params["mass_kg"]),
                static_load=arrays.get("static_load", np.zeros(3)),
                info=params.get("info", {}),
            )
        except ParameterError as exc:
            raise ModelFileError(f"model file {path} holds an invalid model: {exc}") from exc


def _load_motion(path, arrays: dict, params: dict) -> dict | None:
    """The per-step LpvDs of a model file (None when it has none)."""
    if not params:
        return None
    out = {}
    for step in STEPS:
        p = params.get(step)
        pre = f"ds_{step}_"
        need = [pre + k for k in ("A", "P", "goal", "start")]
        if p is None or any(n not in arrays for n in need):
            raise ModelFileError(f"model file {path} lacks the {step} motion arrays {need}")
        sub = {k[len(pre) + 4 :]: v for k, v in arrays.items() if k.startswith(pre + "gmm_")}
        try:
            gmm = GaussianMixture._from_file(path, sub, p.get("gmm", {}))
            out[step] = LpvDs(gmm, arrays[pre + "A"], arrays[pre + "P"], arrays[pre + "goal"],
                              arrays[pre + "start"], p.get("size"), p.get("rate"),
                              p.get("info", {}))  # fmt: skip
        except ParameterError as exc:
            raise ModelFileError(f"model file {path}: invalid {step} motion: {exc}") from exc
    return out


def spring_weights(gmm: GaussianMixture, bandwidth: float = 1.0) -> GaussianMixture:
    """The 1-D mixture whose responsibilities weight eq 25: the position marginal (dimension
    0) of ``gmm`` with its standard deviations scaled by ``bandwidth``."""
    m = gmm.marginal([0])
    b2 = float(bandwidth) ** 2
    return GaussianMixture(m.priors, m.means, m.covariances * b2, reg_covar=m.reg_covar * b2)
