"""Walker variable admittance (VAC), eqs 4-5, with the vertical coupling G_xz, G_yz.

Input: the wrench ``(f_x, f_y, f_z, tau_z)`` the person applies to the handles, in the base
(handle) frame, x forward, z up, bias-compensated (tared) -- so leaning on the handles gives
``f_z < 0`` (N, N m). Output: ``(xdot_x, xdot_y, omega_z)`` of the walker, base frame (m/s, rad/s).

Per channel ``i in {x, y, yaw}`` (eq 4 diagonal, eq 5 parameters)::

    Lambda_i(f) u_i' + Upsilon_i(f) u_i = f_i,
    Upsilon_i(f) = max(Upsilon_i0 - alpha_i min(|f_i|, f_work_i), Upsilon_min_i),
    Lambda_i(f)  = Lambda_i0 Upsilon_i(f) / Upsilon_i0.

The time constant ``Lambda_i / Upsilon_i = Lambda_i0 / Upsilon_i0`` is constant, so with the force
held over a period the exact update is ``u <- a u + (1 - a) f / Upsilon_i(f)``,
``a = exp(-dt Upsilon_i0 / Lambda_i0)``: a constant pole and a force-dependent gain.

Vertical coupling (``j in {x, y}``): the downward load ``d = max(0, -f_z)`` is filtered by
``1 / (Lambda_jz s + Upsilon_jz)`` into a speed reduction ``c_j >= 0`` and::

    xdot_j = sign(u_j) max(|u_j| - c_j, 0),

i.e. eq 4's ``G_jz f_z`` term with its sign taken so that it always opposes the motion. A larger
load never speeds the walker up and never reverses it; see docs (control.md) for why the printed
``-sign(f_j)`` with a measured ``f_z < 0`` would do the opposite.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import ParameterError
from ..core.validation import nonnegative, positive

LOAD_MODES = ("downward", "magnitude")


@dataclass(frozen=True)
class VacAxis:
    """One variable-admittance channel ``G_ii = 1 / (Lambda_i s + Upsilon_i)`` with eq 5.

    Parameters
    ----------
    inertia0 : float
        Lambda_i0, > 0 (N s^2/m; N m s^2/rad for yaw).
    damping0 : float
        Upsilon_i0, > 0 (N s/m; N m s/rad for yaw).
    gain : float
        alpha / beta / gamma of eq 5, >= 0 (s/m; s/rad for yaw). 0 gives a constant admittance.
    force_work : float
        Working-force limit, > 0 (N; N m for yaw): eq 5 uses ``min(|f|, force_work)``, so the
        damping stops falling beyond it (the speed still grows linearly with the force).
    damping_min : float, optional
        Floor Upsilon_min, in (0, damping0]; default ``0.2 * damping0``. Construction fails when
        ``damping0 - gain * force_work < damping_min``.
    """

    inertia0: float
    damping0: float
    gain: float = 0.0
    force_work: float = 50.0
    damping_min: float | None = None

    def __post_init__(self):
        lam = positive("VacAxis.inertia0", self.inertia0)
        ups = positive("VacAxis.damping0", self.damping0)
        gain = nonnegative("VacAxis.gain", self.gain)
        fw = positive("VacAxis.force_work", self.force_work)
        if self.damping_min is None:
            umin = 0.2 * ups
        else:
            umin = positive("VacAxis.damping_min", self.damping_min)
            if umin > ups:
                raise ParameterError(
                    "VacAxis.damping_min", self.damping_min, f"a number in (0, damping0 = {ups}]"
                )
        if ups - gain * fw < umin:
            limit = (ups - umin) / fw
            raise ParameterError(
                "VacAxis.gain",
                self.gain,
                f"a number in [0, {limit:.6g}] so that damping0 - gain * force_work "
                f"({ups:g} - gain * {fw:g}) >= damping_min = {umin:g} inside the working range",
            )
        for name, val in (
            ("inertia0", lam),
            ("damping0", ups),
            ("gain", gain),
            ("force_work", fw),
            ("damping_min", umin),
        ):
            object.__setattr__(self, name, val)

    @property
    def time_constant(self) -> float:
        """Lambda_i / Upsilon_i = Lambda_i0 / Upsilon_i0, s (independent of the force)."""
        return self.inertia0 / self.damping0

    def damping(self, force: float) -> float:
        """Upsilon_i(f) of eq 5 with the working-force clip and the floor (N s/m)."""
        a = min(abs(float(force)), self.force_work)
        return max(self.damping0 - self.gain * a, self.damping_min)

    def inertia(self, force: float) -> float:
        """Lambda_i(f) = Lambda_i0 Upsilon_i(f) / Upsilon_i0 (N s^2/m)."""
        return self.inertia0 * self.damping(force) / self.damping0

    def steady_velocity(self, force: float) -> float:
        """Steady-state output under a constant force: f / Upsilon_i(f) (m/s or rad/s)."""
        return float(force) / self.damping(force)


@dataclass(frozen=True)
class CouplingAxis:
    """Vertical coupling filter ``1 / (Lambda_jz s + Upsilon_jz)`` (constant parameters).

    Parameters
    ----------
    inertia : float
        Lambda_jz, > 0 (N s^2/m).
    damping : float
        Upsilon_jz, > 0 (N s/m); a steady load d reduces the speed by d / Upsilon_jz.
    """

    inertia: float = 100.0
    damping: float = 200.0

    def __post_init__(self):
        object.__setattr__(self, "inertia", positive("CouplingAxis.inertia", self.inertia))
        object.__setattr__(self, "damping", positive("CouplingAxis.damping", self.damping))


def _paper_xy() -> VacAxis:
    return VacAxis(inertia0=75.0, damping0=150.0, gain=2.0, force_work=50.0)


def _paper_yaw() -> VacAxis:
    return VacAxis(inertia0=5.0, damping0=10.0, gain=0.2, force_work=20.0)


@dataclass(frozen=True)
class WalkerVacParams:
    """Parameters of the walker VAC (eqs 4-5). Defaults: Sec. 7.2 for x and y.

    Parameters
    ----------
    x, y : VacAxis
        Forward and lateral channels; default Lambda_0 = 75 N s^2/m, Upsilon_0 = 150 N s/m,
        alpha = 2 s/m, f_work = 50 N (so Upsilon >= 50 N s/m), floor 30 N s/m.
    yaw : VacAxis
        Rotation channel (not given in the paper): Lambda_z0 = 5 N m s^2/rad,
        Upsilon_z0 = 10 N m s/rad (same 0.5 s time constant as x), gamma = 0.2 s/rad,
        tau_work = 20 N m (the sensor's whole torque range), so Upsilon_z >= 6 N m s/rad.
    coupling_x, coupling_y : CouplingAxis
        G_xz, G_yz filters; default Lambda_jz = 100 N s^2/m, Upsilon_jz = 200 N s/m.
    vertical_coupling : bool
        ``False`` gives the conventional VAC (G_xz = G_yz = 0).
    load : {"downward", "magnitude"}
        Vertical load fed to the coupling: ``max(0, -f_z)`` (leaning only, default) or
        ``|f_z|`` (any vertical force slows the walker).
    """

    x: VacAxis = field(default_factory=_paper_xy)
    y: VacAxis = field(default_factory=_paper_xy)
    yaw: VacAxis = field(default_factory=_paper_yaw)
    coupling_x: CouplingAxis = field(default_factory=CouplingAxis)
    coupling_y: CouplingAxis = field(default_factory=CouplingAxis)
    vertical_coupling: bool = True
    load: str = "downward"

    def __post_init__(self):
        for name in ("x", "y", "yaw"):
            if not isinstance(getattr(self, name), VacAxis):
                raise ParameterError(f"WalkerVacParams.{name}", getattr(self, name), "a VacAxis")
        for name in ("coupling_x", "coupling_y"):
            if not isinstance(getattr(self, name), CouplingAxis):
                raise ParameterError(
                    f"WalkerVacParams.{name}", getattr(self, name), "a CouplingAxis"
                )
        if not isinstance(self.vertical_coupling, bool | np.bool_):
            raise ParameterError(
                "WalkerVacParams.vertical_coupling", self.vertical_coupling, "True or False"
            )
        object.__setattr__(self, "vertical_coupling", bool(self.vertical_coupling))
        if self.load not in LOAD_MODES:
            raise ParameterError("WalkerVacParams.load", self.load, f"one of {LOAD_MODES}")

    @classmethod
    def paper(cls) -> WalkerVacParams:
        """The proposed VAC of Sec. 7.2 (with vertical coupling)."""
        return cls()

    @classmethod
    def conventional(cls) -> WalkerVacParams:
        """The conventional VAC of Sec. 7.2: same parameters, vertical force neglected."""
        return cls(vertical_coupling=False)

    @classmethod
    def learning_phase(cls) -> WalkerVacParams:
        """Learning-phase admittance (Sec. 7.2): Lambda = 40 N s^2/m, Upsilon = 80 N s/m,
        alpha = 0, no coupling; yaw keeps its default inertia and damping with gamma = 0."""
        xy = VacAxis(inertia0=40.0, damping0=80.0, gain=0.0)
        yaw = VacAxis(inertia0=5.0, damping0=10.0, gain=0.0, force_work=20.0)
        return cls(x=xy, y=xy, yaw=yaw, vertical_coupling=False)


class WalkerVac:
    """Walker variable admittance: wrench ``(f_x, f_y, f_z, tau_z)`` -> ``(v_x, v_y, omega_z)``.

    Parameters
    ----------
    params : WalkerVacParams, optional
        Defaults to :meth:`WalkerVacParams.paper`.
    """

    n_inputs = 4
    n_outputs = 3

    def __init__(self, params: WalkerVacParams | None = None):
        if params is None:
            params = WalkerVacParams()
        if not isinstance(params, WalkerVacParams):
            raise ParameterError("params", params, "a WalkerVacParams")
        self.params = params
        p = params
        self._ax = (p.x.damping0, p.x.gain, p.x.force_work, p.x.damping_min)
        self._ay = (p.y.damping0, p.y.gain, p.y.force_work, p.y.damping_min)
        self._az = (p.yaw.damping0, p.yaw.gain, p.yaw.force_work, p.yaw.damping_min)
        self._rates = (
            1.0 / p.x.time_constant,
            1.0 / p.y.time_constant,
            1.0 / p.yaw.time_constant,
            p.coupling_x.damping / p.coupling_x.inertia,
            p.coupling_y.damping / p.coupling_y.inertia,
        )
        self._ucx = p.coupling_x.damping
        self._ucy = p.coupling_y.damping
        self._coupled = p.vertical_coupling
        self._magnitude = p.load == "magnitude"
        self._dt = math.nan
        self._poles = (0.0,) * 5
        self.reset()

    def reset(self) -> None:
        """Zero every channel and the coupling filters."""
        self._ux = self._uy = self._wz = 0.0
        self._cx = self._cy = 0.0
        self._out = (0.0, 0.0, 0.0)

    @property
    def velocity(self) -> tuple[float, float, float]:
        """Last output ``(v_x, v_y, omega_z)``, m/s and rad/s."""
        return self._out

    @property
    def uncoupled_velocity(self) -> tuple[float, float, float]:
        """The VAC state without the vertical coupling ``(u_x, u_y, omega_z)``."""
        return (self._ux, self._uy, self._wz)

    @property
    def coupling_speed(self) -> tuple[float, float]:
        """Speed reductions ``(c_x, c_y) >= 0`` from the filtered vertical load, m/s."""
        return (self._cx, self._cy)

    def _set_dt(self, dt: float) -> None:
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ParameterError("dt", dt, "a finite period > 0 s")
        self._poles = tuple(math.exp(-dt * r) for r in self._rates)
        self._dt = dt

    def step(self, dt: float, wrench) -> tuple[float, float, float]:
        """Advance one control period (wrench held over it, exact update).

        Parameters
        ----------
        dt : float
            Control period, s (> 0).
        wrench : sequence of float, shape (4,)
            ``(f_x, f_y, f_z, tau_z)`` applied by the person, base frame, z up; N, N m; finite.

        Returns
        -------
        tuple of float, shape (3,)
            ``(v_x, v_y, omega_z)``, m/s, m/s, rad/s.
        """
        if dt != self._dt:
            self._set_dt(dt)
        try:
            fx, fy, fz, tz = wrench
        except (TypeError, ValueError) as exc:
            raise ParameterError("wrench", wrench, "4 components (f_x, f_y, f_z, tau_z)") from exc
        if not (
            -math.inf < fx < math.inf
            and -math.inf < fy < math.inf
            and -math.inf < fz < math.inf
            and -math.inf < tz < math.inf
        ):
            raise ParameterError("wrench", wrench, "finite values (no NaN or inf)")
        px, py, pz, pcx, pcy = self._poles

        u0, g, fw, umin = self._ax
        a = -fx if fx < 0.0 else fx
        ups = u0 - g * (fw if a > fw else a)
        ux = px * self._ux + (1.0 - px) * fx / (umin if ups < umin else ups)

        u0, g, fw, umin = self._ay
        a = -fy if fy < 0.0 else fy
        ups = u0 - g * (fw if a > fw else a)
        uy = py * self._uy + (1.0 - py) * fy / (umin if ups < umin else ups)

        u0, g, fw, umin = self._az
        a = -tz if tz < 0.0 else tz
        ups = u0 - g * (fw if a > fw else a)
        wz = pz * self._wz + (1.0 - pz) * tz / (umin if ups < umin else ups)

        self._ux, self._uy, self._wz = ux, uy, wz
        if self._coupled:
            if self._magnitude:
                load = -fz if fz < 0.0 else fz
            else:
                load = -fz if fz < 0.0 else 0.0
            cx = pcx * self._cx + (1.0 - pcx) * load / self._ucx
            cy = pcy * self._cy + (1.0 - pcy) * load / self._ucy
            self._cx, self._cy = cx, cy
            if ux > 0.0:
                ux = ux - cx if ux > cx else 0.0
            elif ux < 0.0:
                ux = ux + cx if -ux > cx else 0.0
            if uy > 0.0:
                uy = uy - cy if uy > cy else 0.0
            elif uy < 0.0:
                uy = uy + cy if -uy > cy else 0.0
        out = (ux, uy, wz)
        self._out = out
        return out
