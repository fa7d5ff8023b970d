"""Sec. 7.3 metrics (pure): payload holds and the optimisation's outcome, numbers in, numbers
out (the static-model torques and the capability terms are computed by :mod:`.run`)."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ...core.errors import ParameterError, RecordingError
from ...robot.capability import weighted_joint_torque
from .config import CapabilityConfig

SATURATION_TOL = 1e-6  # Nm: |tau_i| >= limit - tol counts as saturated


def analyse_hold(rec, config: CapabilityConfig, limits, w_tau) -> dict:
    """Per payload window of ``config`` (:meth:`CapabilityConfig.payload_windows`): peak joint
    torques (Nm), saturation (``|tau_i| >= limits_i - SATURATION_TOL``) with the first time per
    joint, the tool's sag (m, largest displacement from its mean over the second before the
    payload) and whether the payload was held (no saturation, sag < ``held_sag``, window
    completed); with a completed window, the weighted joint torque of the steady torque
    increment (``weighted_torque_sim_Nm``).

    ``rec``: columns ``t``, ``tau_1..7`` (Nm), ``tool_x/y/z`` (m). ``stopped_at_s`` is the end
    time when the run stopped early (sag abort), else None. A window with no samples (the run
    stopped before it) gives ``{"reached": False}``.

    Raises
    ------
    RecordingError
        The recording has no rows.
    """
    t = np.asarray(rec["t"], dtype=float)
    if t.size == 0:
        raise RecordingError("analyse_hold: the recording has no rows")
    limits = np.asarray(limits, dtype=float)
    tau = np.column_stack([np.asarray(rec[f"tau_{i}"], dtype=float) for i in range(1, 8)])
    tool = np.column_stack([np.asarray(rec[f"tool_{a}"], dtype=float) for a in "xyz"])
    stopped_at = float(t[-1]) if t[-1] < config.hold_duration() - 1.5 / config.control_hz else None
    out: dict = {"stopped_at_s": stopped_at, "per_mass": {}}
    for mass, on, off in config.payload_windows():
        key = f"{mass:g}kg"
        sel = (t >= on) & (t < off)
        before = (t >= on - 1.0) & (t < on)
        if not sel.any():
            out["per_mass"][key] = {"reached": False}
            continue
        ref = tool[before].mean(axis=0) if before.any() else tool[sel][0]
        sag = float(np.max(np.linalg.norm(tool[sel] - ref, axis=1)))
        a = np.abs(tau[sel])
        peak = a.max(axis=0)
        sat = a >= limits - SATURATION_TOL
        events = []
        for j in range(7):
            if sat[:, j].any():
                events.append({"joint": j + 1, "t_s": float(t[sel][np.argmax(sat[:, j])])})
        completed = stopped_at is None or stopped_at >= off
        row = {
            "reached": True,
            "max_torque_Nm": float(peak.max()),
            "max_torque_joint": int(np.argmax(peak)) + 1,
            "peak_torques_Nm": peak.tolist(),
            "sag_m": sag,
            "saturated": bool(sat.any()),
            "saturation_events": events,
            "held": bool(not sat.any() and sag < config.held_sag and completed),
        }
        steady = sel & (t >= on + 0.6 * (off - on))
        if completed and before.any() and steady.any():
            tau_e = np.median(tau[steady], axis=0) - np.median(tau[before], axis=0)
            row["weighted_torque_sim_Nm"] = weighted_joint_torque(tau_e, w_tau)
        out["per_mass"][key] = row
    return out


def capability_metrics(
    metric_mass: float,
    weighted_initial: float,
    weighted_final: float,
    terms_initial,
    terms_final,
    analyses: Mapping[str, dict],
    opt,
    q_init,
    q_final,
) -> dict:
    """The experiment's metrics.

    Parameters
    ----------
    metric_mass : float
        Payload of the weighted-torque metric, kg.
    weighted_initial, weighted_final : float
        Static-model weighted joint torque at ``metric_mass`` in the two configurations, Nm.
    terms_initial, terms_final
        Capability terms (``sigma``, ``sigma1``, ``sigma2``) of the two configurations.
    analyses : mapping
        :func:`analyse_hold` of the ``"initial"`` and ``"final"`` holds.
    opt
        The optimisation outcome: ``converged``, ``t`` (s), ``pos_drift`` (m), ``rot_drift``
        (rad), arrays over the run.
    q_init, q_final : array (10,)
        Configurations (base x, y, yaw, 7 arm joints).

    Raises
    ------
    ParameterError
        ``weighted_initial`` is 0 (no reduction defined).
    """
    if weighted_initial == 0.0:
        raise ParameterError("weighted_initial", weighted_initial, "a weighted torque != 0 Nm")
    mm = metric_mass
    metrics: dict = {
        f"weighted_torque_{mm:g}kg_initial_Nm": weighted_initial,
        f"weighted_torque_{mm:g}kg_final_Nm": weighted_final,
        "weighted_torque_reduction": 1.0 - weighted_final / weighted_initial,
    }
    for label in ("initial", "final"):
        for key, row in analyses[label]["per_mass"].items():
            if not row.get("reached"):
                metrics[f"max_torque_{key}_{label}_Nm"] = math.nan
                metrics[f"saturated_{key}_{label}"] = False
                metrics[f"held_{key}_{label}"] = False
                continue
            metrics[f"max_torque_{key}_{label}_Nm"] = row["max_torque_Nm"]
            metrics[f"max_torque_joint_{key}_{label}"] = row["max_torque_joint"]
            metrics[f"saturated_{key}_{label}"] = row["saturated"]
            metrics[f"held_{key}_{label}"] = row["held"]
            metrics[f"sag_{key}_{label}_m"] = row["sag_m"]
            if "weighted_torque_sim_Nm" in row:
                metrics[f"weighted_torque_{key}_{label}_sim_Nm"] = row["weighted_torque_sim_Nm"]
        metrics[f"hold_stopped_{label}_s"] = analyses[label]["stopped_at_s"]
    q_init = np.asarray(q_init, dtype=float)
    q_final = np.asarray(q_final, dtype=float)
    disp = q_final[:2] - q_init[:2]
    t0, tf = terms_initial, terms_final
    metrics.update(
        sigma_initial=t0.sigma, sigma_final=tf.sigma, sigma1_initial=t0.sigma1,
        sigma1_final=tf.sigma1, sigma2_initial=t0.sigma2, sigma2_final=tf.sigma2,
        opt_converged=opt.converged, opt_time_s=float(opt.t[-1]),
        tool_drift_max_m=float(np.max(opt.pos_drift)),
        tool_rot_drift_max_rad=float(np.max(opt.rot_drift)),
        base_displacement_m=float(np.linalg.norm(disp)), base_dx_m=float(disp[0]),
        base_dy_m=float(disp[1]), base_dyaw_rad=float(q_final[2] - q_init[2]),
        q_final=[float(x) for x in q_final],
        saturation_events={
            label: [dict(ev, payload_kg=float(key[:-2]))
                    for key, row in analyses[label]["per_mass"].items()
                    for ev in row.get("saturation_events", ())]
            for label in ("initial", "final")
        },
    )  # fmt: skip
    return metrics
