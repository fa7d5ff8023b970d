"""The population prior of the simulated people: distributions in a TOML file, sampled by seed.

API::

    prior = load_prior()                      # the packaged data/people_prior.toml (or a path)
    people = prior.walker.sample(n, seed)     # list[WalkingPersonParams]
    pairs = prior.comanip.sample(n, seed)     # list[ComanipPerson] (mass, demonstrator, co-carrier)

Person ``i`` is drawn from its own generator ``SeedSequence(seed, spawn_key=(i,))``: its
parameters depend on ``(seed, i)`` only, never on ``n`` (``sample(n, seed, start=k)`` draws
persons ``k .. k + n - 1``). Every drawn person is built through the validated parameter
dataclasses, so a prior that could produce an implausible person is refused when it is loaded
(bounds checked against :mod:`~wmm_assist.sim.people.plausible`). Sources: docs/people.md.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, fields
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ...core.errors import ConfigError, ParameterError
from ...core.validation import in_range
from .cocarrier import CoCarrierParams
from .comanip_plan import ComanipTaskParams
from .demonstrator import DemonstratorParams
from .plausible import RANGES
from .walking_params import WalkingPersonParams

_KINDS = MappingProxyType(
    {
        "uniform": ("low", "high"),
        "loguniform": ("low", "high"),
        "normal": ("mean", "sd", "low", "high"),
        "lognormal": ("median", "sigma", "low", "high"),
        "fixed": ("value",),
        "speed_law": ("ref_speed", "ref_period", "exponent", "log_sd", "low", "high"),
    }
)


@dataclass(frozen=True)
class Dist:
    """One parameter's distribution: ``kind`` (see the TOML header) and its numbers."""

    kind: str
    args: tuple[tuple[str, float], ...]

    @classmethod
    def parse(cls, key: str, raw: Any) -> Dist:
        if not isinstance(raw, dict) or "dist" not in raw:
            raise ConfigError(key, raw, "a table {dist = ..., ...}")
        kind = raw["dist"]
        if kind not in _KINDS:
            raise ConfigError(f"{key}.dist", kind, f"one of {list(_KINDS)}")
        want = _KINDS[kind]
        extra = sorted(set(raw) - {"dist", *want})
        if extra:
            raise ConfigError(f"{key}.{extra[0]}", raw[extra[0]], f"only {list(want)}")
        vals = {}
        for name in want:
            if name not in raw:
                raise ConfigError(f"{key}.{name}", None, f"a number (required by '{kind}')")
            v = raw[name]
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ConfigError(f"{key}.{name}", v, "a finite number")
            vals[name] = float(v)
        d = cls(kind, tuple(vals.items()))
        lo, hi = d.support()
        if not lo <= hi:
            raise ConfigError(f"{key}.high", hi, f"a number >= low = {lo}")
        if kind == "loguniform" and not lo > 0:
            raise ConfigError(f"{key}.low", lo, "a number > 0 (log-uniform)")
        for name in ("sd", "sigma", "log_sd"):
            if name in vals and not vals[name] >= 0:
                raise ConfigError(f"{key}.{name}", vals[name], "a number >= 0")
        for name in ("median", "ref_speed", "ref_period"):
            if name in vals and not vals[name] > 0:
                raise ConfigError(f"{key}.{name}", vals[name], "a number > 0")
        return d

    def get(self, name: str) -> float:
        return dict(self.args)[name]

    def support(self) -> tuple[float, float]:
        """The smallest and largest value it can draw."""
        if self.kind == "fixed":
            v = self.get("value")
            return v, v
        return self.get("low"), self.get("high")

    def draw(self, rng: np.random.Generator, speed: float | None = None) -> float:
        """One value (``speed``: the person's speed, for ``speed_law``)."""
        a = dict(self.args)
        k = self.kind
        if k == "fixed":
            return a["value"]
        lo, hi = a["low"], a["high"]
        if k == "uniform":
            return float(rng.uniform(lo, hi))
        if k == "loguniform":
            return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        if k == "speed_law":
            base = a["ref_period"] * (speed / a["ref_speed"]) ** (-a["exponent"])
            return float(min(max(base * math.exp(a["log_sd"] * rng.standard_normal()), lo), hi))
        for _ in range(1000):  # truncated by redrawing
            z = float(rng.standard_normal())
            v = a["mean"] + a["sd"] * z if k == "normal" else a["median"] * math.exp(a["sigma"] * z)
            if lo <= v <= hi:
                return v
        return min(max(v, lo), hi)


def _check_support(section: str, key: str, d: Dist, kind: str | None) -> None:
    if kind is None:
        return
    low, high, unit, low_open = RANGES[kind]
    lo, hi = d.support()
    if not ((lo > low if low_open else lo >= low) and hi <= high):
        lb = "(" if low_open else "["
        raise ConfigError(
            f"{section}.{key}", (lo, hi), f"bounds inside {lb}{low:g}, {high:g}] {unit}"
        )


def _parse(cls, section: str, raw: Any, kinds: dict[str, str]):
    if not isinstance(raw, dict):
        raise ConfigError(section, raw, "a table of distributions")
    names = [f.name for f in fields(cls)]
    unknown = sorted(set(raw) - set(names))
    if unknown:
        raise ConfigError(f"{section}.{unknown[0]}", raw[unknown[0]], f"one of {names}")
    missing = [n for n in names if n not in raw]
    if missing:
        raise ConfigError(f"{section}.{missing[0]}", None, "a distribution (required)")
    dists = {n: Dist.parse(f"{section}.{n}", raw[n]) for n in names}
    for n, d in dists.items():
        _check_support(section, n, d, kinds.get(n))
    return cls(**dists)


def _rng(seed: int, i: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))


def _check_seed(seed, start, n) -> None:
    for name, v, lo in (("seed", seed, 0), ("start", start, 0), ("n", n, 0)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo:
            raise ParameterError(name, v, f"an integer >= {lo}")


@dataclass(frozen=True)
class WalkerPrior:
    """Distributions of :class:`WalkingPersonParams` fields (and of derived margins)."""

    mean_speed: Dist
    gait_period: Dist
    speed_amplitude: Dist
    gait_phase: Dist
    body_mass: Dist
    propulsion_time: Dist
    integral_time: Dist
    arm_stiffness: Dist
    arm_damping: Dist
    comfort_force: Dist
    stop_margin: Dist
    push_margin: Dist
    lag_gain: Dist
    lead_gain: Dist
    support_load: Dist
    support_swing_fraction: Dist
    stride_period_cv: Dist
    stride_speed_cv: Dist
    stride_correlation: Dist
    trial_speed_cv: Dist
    trial_period_cv: Dist
    force_noise: Dist
    fatigue_speed_per_min: Dist
    fatigue_load_per_min: Dist
    regrip_hold: Dist

    KINDS = MappingProxyType(
        {
            "mean_speed": "mean_speed", "gait_period": "gait_period", "body_mass": "body_mass",
            "propulsion_time": "propulsion_time", "arm_stiffness": "arm_stiffness",
            "arm_damping": "arm_damping", "lag_gain": "reaction_gain",
            "lead_gain": "reaction_gain", "support_load": "support_load",
            "stride_period_cv": "cv", "stride_speed_cv": "cv", "trial_speed_cv": "cv",
            "trial_period_cv": "cv", "force_noise": "force_noise",
            "fatigue_speed_per_min": "fatigue_per_min", "fatigue_load_per_min": "fatigue_per_min",
        }
    )  # fmt: skip

    def person(self, seed: int, i: int) -> WalkingPersonParams:
        """Person ``i`` of the population drawn with ``seed``."""
        rng = _rng(seed, i)
        v = {f.name: None for f in fields(self)}
        for name in v:
            if name != "gait_period":
                v[name] = getattr(self, name).draw(rng)
        v["gait_period"] = self.gait_period.draw(rng, speed=v["mean_speed"])
        stop = v["comfort_force"] + v["stop_margin"]
        return WalkingPersonParams(
            mean_speed=v["mean_speed"], gait_period=v["gait_period"],
            speed_amplitude=v["speed_amplitude"], gait_phase=min(v["gait_phase"], 0.999),
            body_mass=v["body_mass"], propulsion_time=v["propulsion_time"],
            integral_time=v["integral_time"], arm_stiffness=v["arm_stiffness"],
            arm_damping=v["arm_damping"], comfort_force=v["comfort_force"], stop_force=stop,
            push_max=stop + v["push_margin"], lag_gain=v["lag_gain"], lead_gain=v["lead_gain"],
            support_load=v["support_load"],
            support_swing=v["support_swing_fraction"] * v["support_load"],
            stride_period_cv=v["stride_period_cv"], stride_speed_cv=v["stride_speed_cv"],
            stride_correlation=v["stride_correlation"], trial_speed_cv=v["trial_speed_cv"],
            trial_period_cv=v["trial_period_cv"], force_noise=v["force_noise"],
            fatigue_speed_per_min=v["fatigue_speed_per_min"],
            fatigue_load_per_min=v["fatigue_load_per_min"], regrip_hold=v["regrip_hold"],
        )  # fmt: skip

    def sample(self, n: int, seed: int, start: int = 0) -> list[WalkingPersonParams]:
        """Persons ``start .. start + n - 1`` of the population of ``seed``."""
        _check_seed(seed, start, n)
        return [self.person(int(seed), int(start) + i) for i in range(n)]


def robot_weight_share(
    mass: float, share_at_1kg: float = 0.5, share_heavy: float = 0.28667, mass_scale: float = 4.2553
) -> float:
    """The robot end's share of an object's weight, ``s(m) = s_inf + (s_1 - s_inf) e^{-(m-1)/m_c}``.

    The defaults pass through Sec 7.3's shares 0.50, 0.42, 0.37 at 1, 3, 5 kg (its stable
    support forces 4.92, 12.32, 18.39 N); clipped to [0.05, 0.95]. The co-carrier holds
    ``1 - s(m)``.
    """
    m = in_range("mass", mass, 0.0, RANGES["object_mass"][1])
    in_range("share_at_1kg", share_at_1kg, 0.0, 1.0)
    in_range("share_heavy", share_heavy, 0.0, 1.0)
    in_range("mass_scale", mass_scale, 0.1, 100.0)
    s = share_heavy + (share_at_1kg - share_heavy) * math.exp(-(m - 1.0) / mass_scale)
    return min(max(s, 0.05), 0.95)


@dataclass(frozen=True)
class ComanipPerson:
    """One drawn co-manipulation pair: the object's mass, the demonstrator and the co-carrier
    (both ``support="always"``, co-carrier leading on every axis: use ``dataclasses.replace``
    for ``follow_axes`` in a reproduction), and the weight-share function's parameters."""

    object_mass: float
    demonstrator: DemonstratorParams
    cocarrier: CoCarrierParams
    share_params: tuple[float, float, float]

    def as_row(self) -> dict[str, Any]:
        """Flat dict of plain numbers (one row of a people table)."""
        d, c, task = self.demonstrator, self.cocarrier, self.demonstrator.task
        row = {"object_mass": self.object_mass, "robot_weight_share": d.weight_share}
        names = ("share_at_1kg", "share_heavy", "share_mass_scale")
        row.update(zip(names, self.share_params, strict=True))
        for k, val in asdict(task).items():
            if isinstance(val, tuple):
                for j, x in enumerate(val):
                    row[f"task_{k}_{j}"] = float(x)
            else:
                row[f"task_{k}"] = float(val)
        for prefix, p in (("demonstrator", d), ("cocarrier", c)):
            for k in ("stiffness", "damping", "force_noise"):
                row[f"{prefix}_{k}"] = float(getattr(p, k))
        row["demonstrator_feedforward_gain"] = d.feedforward_gain
        row["cocarrier_delay"] = c.delay
        return row


@dataclass(frozen=True)
class ComanipPrior:
    """Distributions of the co-manipulation task, the demonstrator and the co-carrier."""

    object_mass: Dist
    share_at_1kg: Dist
    share_heavy: Dist
    share_mass_scale: Dist
    duration_scale: Dist
    duration_jitter: Dist
    pause_low: Dist
    pause_width: Dist
    displacement_jitter: Dist
    bulge_max: Dist
    demonstrator_stiffness: Dist
    demonstrator_damping: Dist
    feedforward_gain: Dist
    cocarrier_stiffness: Dist
    cocarrier_damping: Dist
    cocarrier_delay: Dist
    force_noise: Dist

    KINDS = MappingProxyType(
        {
            "object_mass": "object_mass", "demonstrator_stiffness": "hand_stiffness",
            "demonstrator_damping": "hand_damping", "cocarrier_stiffness": "hand_stiffness",
            "cocarrier_damping": "hand_damping", "cocarrier_delay": "reaction_delay",
            "force_noise": "force_noise",
        }
    )  # fmt: skip

    def person(self, seed: int, i: int, task: ComanipTaskParams | None = None) -> ComanipPerson:
        """Pair ``i`` of the population drawn with ``seed`` (``task``: the nominal task)."""
        rng = _rng(seed, i)
        v = {f.name: getattr(self, f.name).draw(rng) for f in fields(self)}
        base = task if task is not None else ComanipTaskParams()
        sc = v["duration_scale"]
        lo = v["pause_low"]
        task_i = ComanipTaskParams(
            lift_height=base.lift_height, carry_xy=base.carry_xy, lower_height=base.lower_height,
            lift_duration=base.lift_duration * sc, carry_duration=base.carry_duration * sc,
            lower_duration=base.lower_duration * sc, start_rest=base.start_rest,
            end_rest=base.end_rest, pause_range=(lo, lo + v["pause_width"]),
            duration_jitter=v["duration_jitter"], displacement_jitter=v["displacement_jitter"],
            bulge_max=v["bulge_max"],
        )  # fmt: skip
        share_p = (v["share_at_1kg"], v["share_heavy"], v["share_mass_scale"])
        mass = v["object_mass"]
        share = robot_weight_share(mass, *share_p)
        demo = DemonstratorParams(
            stiffness=v["demonstrator_stiffness"], damping=v["demonstrator_damping"],
            object_mass=mass, weight_share=share, support="always",
            feedforward_gain=v["feedforward_gain"], force_noise=v["force_noise"], task=task_i,
        )  # fmt: skip
        co = CoCarrierParams(
            stiffness=v["cocarrier_stiffness"], damping=v["cocarrier_damping"],
            object_mass=mass, weight_share=1.0 - share, support="always",
            delay=v["cocarrier_delay"], force_noise=v["force_noise"], task=task_i,
        )  # fmt: skip
        return ComanipPerson(mass, demo, co, share_p)

    def sample(self, n: int, seed: int, start: int = 0, task=None) -> list[ComanipPerson]:
        """Pairs ``start .. start + n - 1`` of the population of ``seed``."""
        _check_seed(seed, start, n)
        return [self.person(int(seed), int(start) + i, task) for i in range(n)]


@dataclass(frozen=True)
class PeoplePrior:
    """The whole prior: ``walker`` and ``comanip`` sections, and where it was read from."""

    walker: WalkerPrior
    comanip: ComanipPrior
    source: str = ""


def load_prior(path: str | Path | None = None) -> PeoplePrior:
    """Read and validate a prior TOML file (default: the packaged ``data/people_prior.toml``)."""
    if path is None:
        text = resources.files("wmm_assist").joinpath("data/people_prior.toml").read_text()
        source = "wmm_assist/data/people_prior.toml"
    else:
        try:
            text = Path(path).read_text()
        except OSError as exc:
            raise ConfigError("prior", str(path), f"a readable TOML file ({exc})") from exc
        source = str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("prior", source, f"valid TOML ({exc})") from exc
    return prior_from_dict(data, source)


def prior_from_dict(data: dict, source: str = "") -> PeoplePrior:
    """Build and validate a :class:`PeoplePrior` from a parsed TOML mapping."""
    if not isinstance(data, dict):
        raise ConfigError("prior", data, "a table with [walker] and [comanip]")
    extra = sorted(set(data) - {"version", "walker", "comanip"})
    if extra:
        raise ConfigError(extra[0], data[extra[0]], "one of ['version', 'walker', 'comanip']")
    if data.get("version", 1) != 1:
        raise ConfigError("version", data.get("version"), "1")
    for sec in ("walker", "comanip"):
        if sec not in data:
            raise ConfigError(sec, None, "a table of distributions (required)")
    walker = _parse(WalkerPrior, "walker", data["walker"], dict(WalkerPrior.KINDS))
    comanip = _parse(ComanipPrior, "comanip", data["comanip"], dict(ComanipPrior.KINDS))
    prior = PeoplePrior(walker, comanip, source)
    # the extremes must build valid people: draw a few and let the dataclasses check them
    try:
        walker.sample(8, 0)
        comanip.sample(8, 0)
    except ParameterError as exc:
        raise ConfigError(f"prior.{exc.name}", exc.value, exc.allowed) from exc
    return prior
