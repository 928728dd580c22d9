"""Run metrics (metrics.json, SPEC sec. 3) computed from the run's LCM event log."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from auv import autopilot_reference_t

from auvsim.hull import hull_bottom_depth_m
from auvbus.eventlog import read_log
from auvsim.mission_metrics import mission_metrics
from auvsim.step_response import step_metrics

DOFS = ("surge", "sway", "heave", "yaw")


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _tick_count(clocks: list, timed: list) -> int:
    """The plant's ticks: the distinct SIM_CLOCK seqs (a re-sent tick counts once) of the instants the
    plant published its state or navigation for, so a clock forged with a seq and utime of its own
    (docs/bus.md, *Seq policy*) is not a tick; without clocks, the published instants."""
    if not clocks:
        return len(timed)
    instants = {m.utime for m in timed}
    return len({c.seq for c in clocks if not instants or c.utime in instants})


def compute_metrics(log_path: Path, channel_prefix: str = "", mission: dict | None = None,
                    seabed: dict | None = None, mission_outcome: dict | None = None) -> dict:
    """Energy, tracking and bus counters from a run's log; empty sections when a channel is absent.
    Messages that cannot be the run's (another run id, a NaN, the wrong shape: auvbus.eventlog.read_log)
    are left out and counted in `log_messages_skipped`.
    With the mission channels in the log: `pois`, `coverage_min` ... (auvsim.mission_metrics; `mission`
    is mission.json, for the camera model of the true-trajectory coverage and the hidden targets;
    `mission_outcome` the planner's mission_done.json, for the target each detected POI came from). A plant that publishes
    no AUV_STATE (a real vehicle, a nav-only plant of your own) is timed by its AUV_NAV. `seabed`
    ({"depth_m", "hull_length_m", "hull_diameter_m"}) adds `seabed_contact` (see `seabed_contact`)."""
    skipped: dict = {}
    msgs = read_log(log_path, ["AUV_STATE", "AUV_NAV", "AUV_THRUSTER_STATE", "AUV_AUTOPILOT_STATUS", "SIM_CLOCK",
                               "AUV_REFERENCE", "AUV_MISSION_PLAN", "AUV_MISSION_STATUS", "AUV_POI_DETECTION"],
                    channel_prefix, skipped=skipped)
    states = msgs.get("AUV_STATE", [])
    nav = msgs.get("AUV_NAV", [])
    thr = msgs.get("AUV_THRUSTER_STATE", [])
    status = msgs.get("AUV_AUTOPILOT_STATUS", [])
    clocks = msgs.get("SIM_CLOCK", [])
    timed = states or nav
    out: dict = {
        "sim_time_s": max(m.utime for m in timed) * 1e-6 if timed else 0.0,
        "ticks": _tick_count(clocks, timed),
        "time_source": "AUV_STATE" if states else "AUV_NAV" if nav else "none",
        # messages left out as not the run's own (auvbus.eventlog.read_log): {channel: {reason: count}}
        "log_messages_skipped": skipped,
    }
    if thr:
        last = thr[-1]
        out["energy_J"] = {"total": last.energy_total, "per_thruster": dict(zip(last.names, last.energy))}
        # The energy spent over the time it took (the plant integrates the power over every physics
        # step; a mean of the per-tick samples would count the t = 0 one, 0 W, as a whole period).
        first = thr[0]
        span_s = (last.utime - first.utime) * 1e-6
        per = {n: (e - e0) / span_s if span_s > 0.0 else 0.0 for n, e, e0 in zip(last.names, last.energy, first.energy)}
        out["average_power_W"] = {
            "total": (last.energy_total - first.energy_total) / span_s if span_s > 0.0 else 0.0, "per_thruster": per}
        out["peak_thrust_N"] = dict(zip(last.names, np.abs(np.array([m.thrust for m in thr])).max(axis=0).tolist()))
        out["watchdog_tripped_ticks"] = int(sum(1 for m in thr if m.watchdog_tripped))
        out["commands"] = {"accepted": last.commands_accepted, "invalid": last.commands_invalid,
                           "foreign": last.commands_foreign,
                           "clamped": last.commands_clamped}
    else:
        out["energy_J"] = {"total": 0.0, "per_thruster": {}}
    out["tracking"] = _tracking(status, msgs.get("AUV_REFERENCE", []))
    if seabed is not None:
        out["seabed_contact"] = seabed_contact(states, seabed["depth_m"], seabed["hull_length_m"],
                                               seabed["hull_diameter_m"])
    reference = _final_reference(msgs.get("AUV_REFERENCE", []))
    out["step_response"] = _true_step_responses(states, reference)
    out["step_response_measured"] = _measured_step_responses(status, reference)
    out.update(mission_metrics(msgs, mission, mission_outcome))
    return out


def _tracking(status: list, references: list) -> dict:
    """RMS and max of the autopilot's error per DOF over the ticks it controlled the DOF. The surge
    error is a distance, but a speed [m/s] under a surge-speed reference: those ticks count apart,
    as `surge_speed` (the reference a tick answers is the newest one stamped before it)."""
    if not status:
        return {}
    names = list(status[-1].dof_names)
    err = np.array([m.error for m in status])
    enabled = np.array([m.enabled for m in status], dtype=bool)
    speed = np.zeros(len(status), dtype=bool)
    if references:
        ref_ut = np.array([r.utime for r in references], dtype=np.int64)
        ref_mode = np.array([r.mode for r in references])
        k = np.searchsorted(ref_ut, np.array([m.utime for m in status], dtype=np.int64), side="left") - 1
        speed = (k >= 0) & (ref_mode[np.clip(k, 0, None)] == autopilot_reference_t.MODE_SURGE_SPEED)
    groups = []
    for i, name in enumerate(names):
        if name == "surge":
            groups += [("surge", i, enabled[:, i] & ~speed, "m"), ("surge_speed", i, enabled[:, i] & speed, "m/s")]
        else:
            groups.append((name, i, enabled[:, i], "rad" if name == "yaw" else "m"))
    tracking = {}
    for name, i, rows, unit in groups:
        e = err[rows, i]
        if name == "yaw":
            e = _wrap(e)
        if e.size:
            tracking[name] = {"rms": float(np.sqrt(np.mean(e ** 2))), "max": float(np.max(np.abs(e))), "unit": unit}
    return tracking


def seabed_contact(states: list, seabed_depth_m: float, length_m: float, diameter_m: float) -> dict:
    """When the true hull (AUV_STATE) touched the seabed (MuJoCo's soft contact lets it sink in a
    little while it presses on it): ticks in contact, the first time and the deepest penetration [m]."""
    below = [(s.utime * 1e-6, hull_bottom_depth_m(s.position_ned, s.rpy, length_m, diameter_m) - seabed_depth_m)
             for s in states]
    below = [(t, d) for t, d in below if d > 0.0]
    return {"ticks": len(below), "first_time_s": below[0][0] if below else None,
            "max_penetration_m": max(d for _, d in below) if below else 0.0, "seabed_depth_m": seabed_depth_m}


# A DOF whose final target is closer than this to where it started took no step (it was held).
MIN_STEP = 0.01  # the smallest step a DOF's final reference must make [m, rad for yaw, m/s for surge speed]
_STEP_MODES = (autopilot_reference_t.MODE_HOLD_POSE, autopilot_reference_t.MODE_SURGE_SPEED)  # a target to step to


def _same_reference(a, b) -> bool:
    """Equal in every field but utime."""
    return all(getattr(a, f) == getattr(b, f) for f in a.__slots__ if f != "utime")


def _final_reference(refs: list):
    """(the last distinct AUV_REFERENCE, the utime it was first published) or None; the scripted
    references repeat theirs once a second."""
    if not refs:
        return None
    first = len(refs) - 1
    while first > 0 and _same_reference(refs[first - 1], refs[-1]):
        first -= 1
    return refs[-1], refs[first].utime


def _true_step_responses(states: list, reference) -> dict:
    """Per DOF the final reference steps: the true motion (AUV_STATE) from the moment that
    reference was published, against its target. Hold pose: surge and sway are the CG's NED
    position on the level axes of the target heading, heave its depth, yaw its heading (rad,
    unwrapped, target within pi of the start); surge speed: surge is the true surge speed u
    [m/s]. Track line and idle have no target to step to (see `tracking`)."""
    if reference is None or not states or reference[0].mode not in _STEP_MODES:
        return {}
    ref, since_utime = reference
    chosen = [s for s in states if s.utime >= since_utime]
    if len(chosen) < 2:
        return {}
    t = np.array([s.utime * 1e-6 for s in chosen])
    pos = np.array([s.position_ned for s in chosen])
    c, s_ = math.cos(ref.heading), math.sin(ref.heading)
    heading = np.unwrap(np.array([s.rpy[2] for s in chosen]))
    yaw_target = heading[0] + float(_wrap(np.array(ref.heading - heading[0])))
    signals = {"heave": (ref.enable_heave, pos[:, 2], ref.pose_ned[2], "m"),
               "yaw": (ref.enable_yaw, heading, yaw_target, "rad")}
    if ref.mode == autopilot_reference_t.MODE_HOLD_POSE:
        signals["surge"] = (ref.enable_surge, c * pos[:, 0] + s_ * pos[:, 1],
                            c * ref.pose_ned[0] + s_ * ref.pose_ned[1], "m")
        signals["sway"] = (ref.enable_sway, -s_ * pos[:, 0] + c * pos[:, 1],
                           -s_ * ref.pose_ned[0] + c * ref.pose_ned[1], "m")
    else:
        signals["surge"] = (ref.enable_surge, np.array([s.velocity_body[0] for s in chosen]), ref.speed, "m/s")
    out = {}
    for name in DOFS:
        if name not in signals:
            continue
        enabled, y, target, unit = signals[name]
        if enabled and abs(target - y[0]) >= MIN_STEP:
            out[name] = {**step_metrics(t, y, float(target)), "unit": unit}
    return out


def _measured_step_responses(status: list, reference) -> dict:
    """The same from the autopilot's own view (AUV_AUTOPILOT_STATUS): its measured value (the
    navigation it used: delayed, quantized) against its final reference-model output, per
    enabled DOF; yaw unwrapped along the reference, in rad."""
    out = {}
    if reference is None or not status or reference[0].mode not in _STEP_MODES:
        return out
    ref, since_utime = reference
    # The autopilot uses a reference from the tick after its publication on (auvbus.participant.Latched):
    # its status at the publication tick still answers the previous one.
    status = [m for m in status if m.utime > since_utime]
    if len(status) < 2:
        return out
    t = np.array([m.utime * 1e-6 for m in status])
    enabled = np.array([m.enabled for m in status], dtype=bool)
    reference_values, meas = np.array([m.reference for m in status]), np.array([m.measured for m in status])
    for i, name in enumerate(status[-1].dof_names):
        on = enabled[:, i]
        if on.sum() < 2:
            continue
        r, y = reference_values[on, i], meas[on, i]
        if name == "yaw":  # continuous heading: the reference unwrapped, measured within pi of it
            r = np.unwrap(r)
            y = r - _wrap(r - y)
        if abs(r[-1] - y[0]) < MIN_STEP:
            continue  # no step to speak of
        speed = name == "surge" and ref.mode == autopilot_reference_t.MODE_SURGE_SPEED
        unit = "rad" if name == "yaw" else "m/s" if speed else "m"
        out[name] = {**step_metrics(t[on], y, float(r[-1])), "unit": unit}
    return out
