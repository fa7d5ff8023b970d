"""Learning a :class:`ComanipModel` from demonstrations: GMMs per step (eqs 23-24), the
virtual-spring stiffness of lift and lower (eqs 25-26), GMR for the carry (eq 27), and each
step's convergent motion (an LPV dynamical system, :mod:`wmm_assist.learning.ds`).

Forces: by default the F/T sensor's wrench as the robot measures it (``fx, fy, fz``; the tool's
own weight already removed by the sensor driver / SimRobot) minus the payload's static load (the
object's weight share on the robot, ``static_load``), i.e. what a real robot can compute. The
simulator's ground-truth ``demonstrator_f*`` columns, when present, are used only to report how
far that estimate is from the truth (``info["force_estimate_error_rms_N"]``)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ...core.errors import LearningError, ParameterError
from ...core.validation import finite_array, positive, positive_int
from ...io.recording import Recording
from ...learning.ds import DSParams
from ...learning.ds import fit as fit_ds
from ...learning.mixture.gmm import GMMParams, fit_gmm
from ...learning.mixture.springs import StiffnessParams, fit_stiffness
from .model import ComanipModel, spring_weights
from .steps import STEPS, SplitParams, StepSplit, _velocity, split_demonstration

_SPRING_DATA = ("displacement", "samples")
_DS_1D = DSParams(n_components=4)
_DS_2D = DSParams(n_components=6)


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
        Eq 26 settings (ridge 1e-9 m^2: nearly the paper's plain least squares, defined when
        Phi is rank deficient; docs/equations.md "Lower-step force").
    force_column : str
        ``"f"`` (default): the measured F/T wrench ``fx, fy, fz`` (tool weight compensated),
        with ``static_load`` subtracted. ``"demonstrator"``: the simulator's ground truth
        ``demonstrator_fx/fy/fz`` (for checking only; a robot does not have it).
    static_load : tuple of 3 floats or None
        N, the payload's static force on the sensor, subtracted from the force columns: the
        object's weight share on the robot, ``(0, 0, -share m g)`` (what the sensor reads while
        the object is held still by the robot and the co-carrier). None: the recordings'
        metadata ``payload_static_load_N`` (the simulator writes it), else zero.
    mass : float or None
        The object's mass, kg, stored in the model. None: the recordings' metadata ``mass``,
        else unknown (NaN).
    motion : tuple of 3 DSParams
        The convergent motion of lift, carry, lower (:func:`wmm_assist.learning.ds.fit`).
    spring_bandwidth : float
        Scale of the position-marginal standard deviations in eq 25's weights (default 7; 5
        up to 0.5.0).
        With the EM components' own widths (1) the components barely overlap in z, so eq 25
        is close to ``K_k (mu_k - z)`` near each centre: zero force at every centre, and the
        least squares of eq 26 leaves ~30 N RMS on a 50 N profile. Widened weights overlap and
        the same eq 26 fits the demonstrated force to ~3-4 N RMS (docs/equations.md).
    spring_data : str
        What eq 26's least squares fits. ``"displacement"`` (default): each demonstration's
        force averaged in ``spring_grid`` equal bins of the step's displacement, a
        demonstration that ended short holding its last force beyond its end, the
        demonstrations averaged (:func:`step_force_profile`): every demonstration counts
        equally at every displacement. ``"samples"``: every time sample is a row (the paper's
        literal reading), which weights a displacement by how long the demonstrators stayed
        there and, beyond where most demonstrations ended, follows the one or two that went
        further (docs/equations.md "Lower-step force (issue 16)").
    spring_grid : int
        Bins of the ``"displacement"`` profile (>= 10).
    split : SplitParams
    stride : int
        Keep every ``stride``-th sample (100 Hz recordings: 1).
    """

    n_components: tuple[int, int, int] = (10, 12, 10)
    gmm: GMMParams = field(default_factory=lambda: GMMParams(reg_covar=1e-6, seed=0))
    stiffness: StiffnessParams = field(default_factory=lambda: StiffnessParams(ridge=1e-9))
    force_column: str = "f"
    static_load: tuple[float, float, float] | None = None
    mass: float | None = None
    motion: tuple = field(default_factory=lambda: (_DS_1D, _DS_2D, _DS_1D))
    spring_bandwidth: float = 7.0
    spring_data: str = "displacement"
    spring_grid: int = 400
    split: SplitParams = field(default_factory=SplitParams)
    stride: int = 1

    def __post_init__(self):
        if len(self.n_components) != 3:
            raise ParameterError(
                "n_components", self.n_components, "three ints (lift, carry, lower)"
            )
        for i, k in enumerate(self.n_components):
            positive_int(f"n_components[{i}]", k)
        if self.static_load is not None:
            finite_array("static_load", self.static_load, (3,))
        if not isinstance(self.force_column, str) or not self.force_column:
            raise ParameterError("force_column", self.force_column, "a column-name prefix")
        positive_int("stride", self.stride)
        positive("spring_bandwidth", self.spring_bandwidth)
        if self.spring_data not in _SPRING_DATA:
            raise ParameterError("spring_data", self.spring_data, f"one of {list(_SPRING_DATA)}")
        if positive_int("spring_grid", self.spring_grid) < 10:
            raise ParameterError("spring_grid", self.spring_grid, "an integer >= 10")
        if len(self.motion) != 3 or not all(isinstance(m, DSParams) for m in self.motion):
            raise ParameterError("motion", self.motion, "three DSParams (lift, carry, lower)")
        if self.mass is not None and not (np.isnan(self.mass) or 0.0 < self.mass <= 100.0):
            raise ParameterError("mass", self.mass, "NaN (unknown) or (0, 100] kg")


def step_motion(rec: Recording, split: StepSplit, step: str) -> tuple[np.ndarray, np.ndarray]:
    """One step's path for the dynamical system: displacements from the step's start, (T, 1)
    ``dz`` (lift, lower) or (T, 2) ``(dx, dy)`` (carry), m, and the times (T,), s."""
    a, b = split.bounds(step)
    pos = rec.stack(["tool_x", "tool_y", "tool_z"])[a:b]
    d = pos - pos[0]
    t = np.asarray(rec["t"], dtype=float)[a:b]
    return (d[:, :2] if step == "carry" else d[:, 2:3]), t


def _forces(rec: Recording, params: LearnParams) -> np.ndarray:
    pre = params.force_column
    names = ("fx", "fy", "fz") if pre == "f" else tuple(f"{pre}_f{a}" for a in "xyz")
    f = rec.stack(list(names))
    if pre != "f":  # the ground truth is the demonstrator's own force: no payload in it
        return f
    load = np.zeros(3) if params.static_load is None else params.static_load
    return f - np.asarray(load, dtype=float)


def _from_metadata(recs, key: str, default):
    """The value all recordings' metadata agree on for ``key`` (``default`` when absent)."""
    vals = [r.metadata.get(key) for r in recs if key in (r.metadata or {})]
    if not vals:
        return default
    first = np.asarray(vals[0], dtype=float)
    if len(vals) < len(recs) or any(not np.allclose(np.asarray(v, float), first) for v in vals):
        raise LearningError(
            f"the recordings disagree on their metadata {key!r} ({vals}); pass it in LearnParams"
        )
    return first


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


def step_force_profile(positions, forces, direction: float, n_bins: int = 100):
    """The demonstrations' mean force as a function of a 1-D step's displacement.

    Parameters
    ----------
    positions, forces : sequences of arrays, shape (T_i,)
        Per demonstration the step's displacement from its start (m) and the force (N).
    direction : float
        +1 (lift, displacement upward) or -1 (lower): the progress is ``direction * z``.
    n_bins : int
        Equal bins of progress from 0 to the largest demonstrated progress.

    Returns
    -------
    z, f : arrays, shape (n_bins,)
        The bin centres as displacements (m) and the mean over the demonstrations of each
        one's mean force in the bin (N). A demonstration's empty bins are interpolated
        between its neighbours; beyond its own end it holds its last force (as eq 25 does
        outside the demonstrated range, :meth:`ComanipModel.f_est`).
    """
    if len(positions) != len(forces) or not positions:
        raise ParameterError("positions", len(positions), f"{len(forces)} arrays (one per force)")
    sign = 1.0 if float(direction) >= 0.0 else -1.0
    prog = [sign * np.asarray(p, dtype=float).ravel() for p in positions]
    top = max(float(np.max(p)) for p in prog)
    if not top > 0.0:
        raise LearningError("step_force_profile: the step never moves in its direction")
    edges = np.linspace(0.0, top, int(n_bins) + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    out = np.zeros(centres.size)
    for p, f in zip(prog, forces, strict=True):
        f = np.asarray(f, dtype=float).ravel()
        if f.shape != p.shape:
            raise ParameterError("forces", f.shape, f"shape {p.shape} (one per position)")
        k = np.clip(np.searchsorted(edges, p, side="right") - 1, 0, centres.size - 1)
        count = np.bincount(k, minlength=centres.size)
        total = np.bincount(k, weights=f, minlength=centres.size)
        have = count > 0
        out += np.interp(centres, centres[have], total[have] / count[have])
    return sign * centres, out / len(prog)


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
    from dataclasses import replace

    load = params.static_load
    if load is None:
        load = tuple(float(v) for v in _from_metadata(recs, "payload_static_load_N", np.zeros(3)))
    mass = params.mass
    if mass is None:
        mass = float(_from_metadata(recs, "mass", np.nan))
    params = replace(params, static_load=load, mass=mass)
    data = {s: [] for s in STEPS}
    disp = {s: [] for s in STEPS}
    paths = {s: [] for s in STEPS}
    truth_err = []
    durations = {s: [] for s in STEPS}
    for rec in recs:
        split = split_demonstration(rec, params.split)
        t = np.asarray(rec["t"])
        pos = rec.stack(["tool_x", "tool_y", "tool_z"])
        for s in STEPS:
            a, b = split.bounds(s)
            data[s].append(step_data(rec, split, s, params))
            paths[s].append(step_motion(rec, split, s))
            disp[s].append(pos[b - 1] - pos[a])
            durations[s].append(float(t[b - 1] - t[a]))
        if params.force_column != "demonstrator" and "demonstrator_fz" in rec:
            est = _forces(rec, params)
            truth = rec.stack(["demonstrator_fx", "demonstrator_fy", "demonstrator_fz"])
            truth_err.append(np.sqrt(np.mean((est - truth) ** 2, axis=0)))
    motion = {}
    for i, s in enumerate(STEPS):
        try:
            motion[s] = fit_ds(paths[s], params.motion[i])
        except (ParameterError, LearningError) as exc:
            raise LearningError(f"step {s}: the motion could not be learned: {exc}") from exc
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
            if params.spring_data == "samples":
                z, f = X[:, 0], X[:, 2]
            else:
                z, f = step_force_profile([d[:, 0] for d in data[s]], [d[:, 2] for d in data[s]],
                                          1.0 if s == "lift" else -1.0, params.spring_grid)  # fmt: skip
            springs[s] = fit_stiffness(w, z[:, None], [0], f, params.stiffness)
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
        "static_load": [float(v) for v in params.static_load],
        "reg_covar": params.gmm.reg_covar,
        "stiffness_ridge": params.stiffness.ridge,
        "spring_bandwidth": params.spring_bandwidth,
        "spring_data": params.spring_data,
        "spring_grid": params.spring_grid,
        "residual_rms_N": {s: springs[s].residual_rms for s in ("lift", "lower")},
        "mean_durations_s": {s: float(np.mean(durations[s])) for s in STEPS},
        "motion_components": [m.n_components for m in params.motion],
    }
    if truth_err:
        # how far the F/T-based demonstrator force is from the simulator's truth (N, x y z)
        info["force_estimate_error_rms_N"] = [float(v) for v in np.mean(truth_err, axis=0)]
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
        motion=motion,
        mass=params.mass,
        static_load=np.asarray(params.static_load, dtype=float),
        info=info,
    )
