"""Fig 11 metrics (pure): reaction to a stumble and drift after a release.

Measured from the F/T sensor and the base:

- ``reaction_time_s``: from the first sample with ``f_z < -f_z_lim`` (base frame, sensor) to the
  first tick with base speed < 0.01 m/s (:data:`~..walker_metrics.STILL_SPEED`);
- ``distance_after_trigger_m``: distance travelled over that interval;
- ``drift_after_release_m``: distance travelled after the user lets go (either way);
- the latched stop and the soft resume (:func:`resume_metrics`): ``stop_latched``,
  ``reset_time_s``, ``resume_speed_overshoot_rel``, ``resume_min_force_N``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from ...core.errors import ParameterError, RecordingError
from ..walker_metrics import STILL_SPEED, arm_rates_max, first_time
from .config import EmergencyConfig


def emergency_metrics(rec, config: EmergencyConfig, f_z_lim: float, accel_limit: float) -> dict:
    """Fig 11 metrics from one run (see the module docstring).

    ``config``: anything with ``stumble_time`` and ``release_time`` (s); ``f_z_lim`` (N): the
    emergency threshold on ``-f_z``; ``accel_limit`` (m/s^2): the base's acceleration limit
    (for ``min_stop_time_s``). Columns: ``t``, ``base_x``, ``base_vx``, ``base_vy``,
    ``ctrl_fz_base``, ``ctrl_dmp_delta2``, ``ctrl_cmd_vx``, ``cmd_joint_1..7`` and optionally
    ``ctrl_dmp_g``, ``ctrl_dmp_m``. Sensor NaNs never trigger. When the threshold is never
    crossed (from ``stumble_time - 0.5`` s on) the trigger metrics are NaN; when the base never
    stands still after it, ``reaction_time_s`` and ``distance_after_trigger_m`` are NaN; a
    ``release_time`` after the end is measured at the last row.

    Raises
    ------
    RecordingError
        The recording has no rows.
    """
    t = np.asarray(rec["t"], dtype=float)
    if t.size == 0:
        raise RecordingError("emergency_metrics: the recording has no rows")
    x = np.asarray(rec["base_x"], dtype=float)
    fz = np.asarray(rec["ctrl_fz_base"], dtype=float)
    speed = np.hypot(rec["base_vx"], rec["base_vy"])
    crossed = np.nan_to_num(fz, nan=0.0) < -f_z_lim
    t_trig = first_time(t, crossed, config.stumble_time - 0.5)
    m: dict[str, float] = {"trigger_time_s": t_trig}
    if math.isfinite(t_trig):
        i = int(np.searchsorted(t, t_trig))
        t_stop = first_time(t, speed < STILL_SPEED, t_trig)
        m["speed_at_trigger_mps"] = float(speed[i])
        m["min_stop_time_s"] = float(speed[i]) / accel_limit
        latched = np.nan_to_num(rec["ctrl_dmp_delta2"]) > 0.5
        m["dmp_latch_delay_s"] = first_time(t, latched, t_trig) - t_trig
        cmd_still = np.abs(rec["ctrl_cmd_vx"]) < STILL_SPEED
        m["command_reaction_time_s"] = first_time(t, cmd_still, t_trig) - t_trig
        m["stopped_time_s"] = t_stop
        m["reaction_time_s"] = t_stop - t_trig
        if math.isfinite(t_stop):
            j = int(np.searchsorted(t, t_stop))
            m["distance_after_trigger_m"] = float(x[j] - x[i])
        else:
            m["distance_after_trigger_m"] = math.nan
    else:
        for k in ("reaction_time_s", "distance_after_trigger_m", "speed_at_trigger_mps"):
            m[k] = math.nan
    k = int(np.searchsorted(t, config.release_time))
    m["release_time_s"] = float(t[min(k, t.size - 1)])
    kk = min(k, t.size - 1)
    # the distance moved after the user let go, either way (backwards counts too)
    m["drift_after_release_m"] = float(abs(x[-1] - x[kk]))
    m["speed_at_release_mps"] = float(speed[kk])
    gm = rec["ctrl_dmp_g"][kk] - rec["ctrl_dmp_m"][kk] if "ctrl_dmp_g" in rec else math.nan
    m["tracking_error_at_release_m"] = float(gm)
    m["speed_at_end_mps"] = float(speed[-1])
    m["standstill_after_release_s"] = first_time(t, speed < STILL_SPEED, config.release_time)
    m["distance_m"] = float(x[-1] - x[0])
    m["arm_rate_max_radps"] = arm_rates_max(rec)
    return m


def brake_stop_bound(speed_at_trigger: float, decel: float, tick: float, latency: float) -> float:
    """Upper bound of the braked reaction time (s): the brake ramp from ``speed_at_trigger``
    (m/s) at ``decel`` (m/s^2), one control ``tick`` (s) and the sensor ``latency`` (s).

    Raises
    ------
    ParameterError
        ``decel`` is not > 0.
    """
    if not decel > 0.0:
        raise ParameterError("decel", decel, "a deceleration > 0 m/s^2")
    return speed_at_trigger / decel + tick + latency


def variant_metrics(variants: Mapping[str, Mapping[str, float]]) -> dict[str, float]:
    """Headline-level metrics of the informational variants, from their
    :func:`emergency_metrics`: ``"barrier_only"`` (brake off) -> ``*_barrier_only*``,
    ``"paper_release"`` (literal release) -> ``drift_after_release_paper_m``,
    ``reaction_time_paper_release_s``. Absent variants add nothing."""
    m: dict[str, float] = {}
    if "barrier_only" in variants:
        b = variants["barrier_only"]
        m["reaction_time_barrier_only_s"] = b["reaction_time_s"]
        m["distance_after_trigger_barrier_only_m"] = b["distance_after_trigger_m"]
        m["drift_after_release_barrier_only_m"] = b["drift_after_release_m"]
    if "paper_release" in variants:
        a = variants["paper_release"]
        m["drift_after_release_paper_m"] = a["drift_after_release_m"]
        m["reaction_time_paper_release_s"] = a["reaction_time_s"]
    return m


def drift_sweep_summary(drifts: Mapping[str, Sequence[float]]) -> dict[str, float]:
    """Release-time sweep: ``drift_sweep_{min,mean,max}_m`` of the ``"default"`` drifts and
    ``drift_sweep_paper_{min,mean,max}_m`` of the ``"paper"`` ones (m), and
    ``drift_sweep_count`` (runs per variant).

    Raises
    ------
    ParameterError
        The two lists are missing, empty or of different lengths.
    """
    n = {k: len(drifts.get(k, ())) for k in ("default", "paper")}
    if n["default"] == 0 or n["default"] != n["paper"]:
        raise ParameterError("drifts", n, "equally many (>= 1) 'default' and 'paper' drifts")
    out: dict[str, float] = {"drift_sweep_count": float(n["default"])}
    for name in ("default", "paper"):
        a = np.asarray(drifts[name], dtype=float)
        key = "drift_sweep" if name == "default" else "drift_sweep_paper"
        out[f"{key}_min_m"] = float(a.min())
        out[f"{key}_mean_m"] = float(a.mean())
        out[f"{key}_max_m"] = float(a.max())
    return out


#: ``ctrl_safety_state`` codes (:class:`wmm_assist.safety.stop.StopState`).
_BRAKING, _LATCHED, _RESUMING = 1.0, 2.0, 3.0


def resume_metrics(rec, config) -> dict[str, float]:
    """The latched stop and the resume after the reset, from one run (pure).

    ``config``: anything with ``stumble_time``, ``stumble_duration`` and ``release_time`` (s).
    Columns: ``t``, ``base_vx``, ``base_vy``, ``ctrl_fx_base``, ``ctrl_cmd_vx``,
    ``ctrl_cmd_vy``, ``ctrl_cmd_wz``, ``ctrl_safety_state``.

    - ``trip_time_s``: the first tick at or after ``stumble_time - 0.5`` s with the safety layer
      stopped (braking or latched);
    - ``reset_time_s``: the first tick after the trip in the soft start (the reset);
    - ``stop_latched``: 1.0 if the layer stayed stopped from the trip to the reset (or the end),
      the command was exactly zero from 0.1 s after the trip until then, and the stop outlasted
      the stumble by at least 0.5 s (it did not release itself once the load looked normal);
      else 0.0;
    - ``resume_speed_overshoot_rel``: ``max(0, v_max_after - v_peak_before) / v_walk`` with
      ``v_walk`` and ``v_peak_before`` the mean and the peak base speed over the 3 s of normal
      walking before the stumble (the gait's own speed swing is not overshoot) and
      ``v_max_after`` the peak base speed from the reset to ``release_time``;
    - ``resume_min_force_N``: the most negative ``f_x`` (the walker pulling the user) from the
      reset to ``release_time``.

    NaN where an instant does not exist (no trip: everything NaN; no reset: the resume metrics).

    Raises
    ------
    RecordingError
        No rows or a missing column.
    """
    need = ("t", "base_vx", "base_vy", "ctrl_fx_base", "ctrl_cmd_vx", "ctrl_cmd_vy",
            "ctrl_cmd_wz", "ctrl_safety_state")  # fmt: skip
    for name in need:
        if name not in rec:
            raise RecordingError(f"resume_metrics: the recording has no column {name!r}")
    t = np.asarray(rec["t"], dtype=float)
    if t.size == 0:
        raise RecordingError("resume_metrics: the recording has no rows")
    state = np.nan_to_num(np.asarray(rec["ctrl_safety_state"], dtype=float), nan=-1.0)
    speed = np.hypot(rec["base_vx"], rec["base_vy"])
    fx = np.asarray(rec["ctrl_fx_base"], dtype=float)
    cmd = np.abs(np.column_stack([rec["ctrl_cmd_vx"], rec["ctrl_cmd_vy"], rec["ctrl_cmd_wz"]]))
    stopped = (state == _BRAKING) | (state == _LATCHED)
    nan = math.nan
    out = {"trip_time_s": nan, "reset_time_s": nan, "stop_latched": nan,
           "resume_speed_overshoot_rel": nan, "resume_min_force_N": nan}  # fmt: skip
    t_trip = first_time(t, stopped, config.stumble_time - 0.5)
    if not math.isfinite(t_trip):
        return out
    out["trip_time_s"] = t_trip
    i = int(np.searchsorted(t, t_trip))
    t_reset = first_time(t, state == _RESUMING, t_trip)
    out["reset_time_s"] = t_reset
    j = int(np.searchsorted(t, t_reset)) if math.isfinite(t_reset) else t.size
    held = bool(np.all(stopped[i:j]))
    zero = bool(np.all(cmd[i:j][t[i:j] >= t_trip + 0.1 - 1e-9] == 0.0))
    t_end = t[j] if j < t.size else t[-1]
    lasted = t_end >= config.stumble_time + config.stumble_duration + 0.5
    out["stop_latched"] = 1.0 if (held and zero and lasted) else 0.0
    if j >= t.size:
        return out
    before = (t >= config.stumble_time - 3.0) & (t < config.stumble_time)
    after = (t >= t_reset) & (t < config.release_time)
    if not before.any() or not after.any():
        return out
    v_walk = float(np.mean(speed[before]))
    v_peak = float(np.max(speed[before]))
    if v_walk > 0.0:
        out["resume_speed_overshoot_rel"] = max(0.0, float(np.max(speed[after])) - v_peak) / v_walk
    out["resume_min_force_N"] = float(np.nanmin(fx[after]))
    return out
