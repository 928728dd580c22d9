"""Run metrics (metrics.json, SPEC sec. 3) computed from the run's LCM event log."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from auvsim.logs import read_log
from auvsim.mission_metrics import mission_metrics
from auvsim.step_response import step_metrics

DOFS = ("surge", "sway", "heave", "yaw")


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2 * math.pi) - math.pi


def compute_metrics(log_path: Path, channel_prefix: str = "", mission: dict | None = None) -> dict:
    """Energy, tracking and bus counters from a run's log; empty sections when a channel is absent.
    With the mission channels in the log: `pois`, `coverage_min` ... (auvsim.mission_metrics; `mission`
    is mission.json, for the camera model of the true-trajectory coverage)."""
    msgs = read_log(log_path, ["AUV_STATE", "AUV_THRUSTER_STATE", "AUV_AUTOPILOT_STATUS", "SIM_CLOCK",
                               "AUV_MISSION_PLAN", "AUV_MISSION_STATUS", "AUV_POI_DETECTION"],
                    channel_prefix)
    states = msgs.get("AUV_STATE", [])
    thr = msgs.get("AUV_THRUSTER_STATE", [])
    status = msgs.get("AUV_AUTOPILOT_STATUS", [])
    out: dict = {
        "sim_time_s": states[-1].utime * 1e-6 if states else 0.0,
        "ticks": len(states),
    }
    if thr:
        last = thr[-1]
        out["energy_J"] = {"total": last.energy_total, "per_thruster": dict(zip(last.names, last.energy))}
        power = np.array([m.power for m in thr])
        out["average_power_W"] = {"total": float(power.sum(axis=1).mean()),
                                  "per_thruster": dict(zip(last.names, power.mean(axis=0).tolist()))}
        out["peak_thrust_N"] = dict(zip(last.names, np.abs(np.array([m.thrust for m in thr])).max(axis=0).tolist()))
        out["watchdog_tripped_ticks"] = int(sum(1 for m in thr if m.watchdog_tripped))
        out["commands"] = {"accepted": last.commands_accepted, "invalid": last.commands_invalid,
                           "clamped": last.commands_clamped}
    else:
        out["energy_J"] = {"total": 0.0, "per_thruster": {}}
    tracking = {}
    if status:
        names = list(status[-1].dof_names)
        err = np.array([m.error for m in status])
        enabled = np.array([m.enabled for m in status], dtype=bool)
        for i, name in enumerate(names):
            e = err[enabled[:, i], i]
            if name == "yaw":
                e = _wrap(e)
            if e.size:
                tracking[name] = {"rms": float(np.sqrt(np.mean(e ** 2))), "max": float(np.max(np.abs(e))),
                                  "unit": "rad" if name == "yaw" else "m"}
    out["tracking"] = tracking
    out["step_response"] = _step_responses(status)
    out.update(mission_metrics(msgs, mission))
    return out


def _step_responses(status: list) -> dict:
    """Per enabled DOF: the measured value's step response against the last reference
    (auvsim.step_response); yaw unwrapped along the reference, in rad."""
    out = {}
    if not status:
        return out
    t = np.array([m.utime * 1e-6 for m in status])
    enabled = np.array([m.enabled for m in status], dtype=bool)
    ref, meas = np.array([m.reference for m in status]), np.array([m.measured for m in status])
    for i, name in enumerate(status[-1].dof_names):
        on = enabled[:, i]
        if on.sum() < 2:
            continue
        r, y = ref[on, i], meas[on, i]
        if name == "yaw":  # continuous heading: the reference unwrapped, measured within pi of it
            r = np.unwrap(r)
            y = r - _wrap(r - y)
        if abs(r[-1] - y[0]) < 1e-9:
            continue  # no step to speak of
        out[name] = {**step_metrics(t[on], y, float(r[-1])), "unit": "rad" if name == "yaw" else "m"}
    return out
