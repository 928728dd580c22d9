"""Mission metrics of a run (metrics.json `pois`, `coverage_min`, `mapping_cross_track`, `mission`),
from the run's log; `auvsim.metrics.compute_metrics` adds them when the mission channels are there.

- Coverage per rectangle is recomputed from the TRUE trajectory (AUV_STATE), not the planner's
  measured one: every AUV_STATE pose of a tick in which the planner's status says MAPPING marks
  the cells of every rectangle of the final plan (AUV_MISSION_PLAN) that the camera footprint
  sees (mission_planner.core.CoverageGrid), the footprint at the true altitude (seabed depth
  minus true depth; none above the camera's max altitude), oriented by the true heading. Without
  the mission section (an external planner) only the planner's own coverage is reported.
- Time spent on a POI: from its first MAPPING tick to the first tick after its last one
  (`mapping_time_s`), and the same for its TRANSIT and MAPPING ticks (`time_spent_s`); energy:
  the rise of AUV_THRUSTER_STATE.energy_total over the mapping interval (`energy_J`), beside the
  planner's own figure from AUV_MISSION_STATUS (`energy_J_planner`).
- Cross-track error on mapping lanes: distance of the true position from the lane being flown
  (plan waypoints current_leg - 1 -> current_leg; a lane is a mapping leg parallel to its
  rectangle's long side, within 15 deg), over the ticks flying it.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from mission_planner.core import CoverageGrid, Rectangle

PHASE_TRANSIT, PHASE_MAPPING, PHASE_DONE = 3, 4, 6
PHASE_NAMES = ("IDLE", "DIVE", "SURVEY", "TRANSIT", "MAPPING", "END_ACTION", "DONE", "FAILED")
LANE_ANGLE_RAD = math.radians(15.0)
MIN_LANE_LENGTH_M = 0.5


def camera_model(mission: dict) -> dict:
    """Camera, cell size and max altitude from mission.json (the planner's config: mission_planner/config.py)."""
    from auvbus.configfile import ConfigFile
    from mission_planner.config import mapping_config
    mapping = mapping_config(ConfigFile(mission["mapping"], "mission.json", "mapping"), float(mission["seabed_depth_m"]))
    return {"camera": mapping.camera, "cell_size_m": mapping.cell_size_m, "footprint": mapping.footprint,
            "max_altitude_m": mapping.max_altitude_m, "seabed_depth_m": mapping.seabed_depth_m}


def poi_reason(reason: str, poi_id: int) -> str:
    """The part of a mission status reason about one POI ("POI <id>: ..."), else ""."""
    for part in reason.split("; "):
        if part.startswith(f"POI {poi_id}: "):
            return part
    return ""


def _rectangles(plan) -> dict[int, Rectangle]:
    return {int(i): Rectangle(tuple(c), length, width, heading)
            for i, c, length, width, heading in zip(plan.poi_id, plan.poi_center_ned, plan.poi_length,
                                                   plan.poi_width, plan.poi_heading)}


def _interval(utimes: np.ndarray, mask: np.ndarray) -> Optional[tuple[int, int]]:
    """(first utime in mask, first utime after the last one in mask, or the last one)."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return None
    end = idx[-1] + 1 if idx[-1] + 1 < len(utimes) else idx[-1]
    return int(utimes[idx[0]]), int(utimes[end])


def _poi_state(poi_id: int, failed: bool, mapped: bool, last, end_s: float) -> tuple[str, str]:
    """(state, reason) of one POI at the end of the log: "failed" (its legs timed out), "done"
    (it had MAPPING ticks and the planner left it: a POI is left only mapped or failed),
    "mapping" / "transit" (the run ended while the planner was at it), "pending" (not visited)."""
    if failed:
        return "failed", poi_reason(last.reason, poi_id)
    at_it = last.current_poi == poi_id and last.phase in (PHASE_TRANSIT, PHASE_MAPPING)
    if mapped and not at_it:
        return "done", ""
    why = f"the mission failed ({last.reason})" if last.failed else f"the run ended at {end_s:.2f} s"
    if at_it:
        return ("mapping", f"mapping interrupted: {why}") if last.phase == PHASE_MAPPING else \
            ("transit", f"interrupted in transit: {why}")
    return "pending", f"not visited: {why}"


def _targets(mission: Optional[dict]) -> dict[int, tuple[float, float]]:
    """The hidden targets' true (north, east) by id, from mission.json."""
    if mission is None:
        return {}
    return {int(t["id"]): (float(t["position_ned_m"][0]), float(t["position_ned_m"][1]))
            for t in mission.get("hidden_targets", [])}


def mission_metrics(msgs: dict, mission: Optional[dict] = None, outcome: Optional[dict] = None) -> dict:
    """`outcome` is the planner's mission_done.json (written when the mission ended): it links each
    detected POI to the hidden target it came from, which the bus does not carry."""
    statuses = msgs.get("AUV_MISSION_STATUS", [])
    plans = msgs.get("AUV_MISSION_PLAN", [])
    if not statuses or not plans:
        return {}
    states = msgs.get("AUV_STATE", [])
    thr = msgs.get("AUV_THRUSTER_STATE", [])
    s_ut = np.array([m.utime for m in statuses], dtype=np.int64)
    phase = np.array([m.phase for m in statuses])
    poi = np.array([m.current_poi for m in statuses])
    leg = np.array([m.current_leg for m in statuses])
    last = statuses[-1]
    final_plan = plans[-1]
    rects = _rectangles(final_plan)

    # the truth at each status tick (the plant publishes AUV_STATE on every tick)
    x_ut = np.array([m.utime for m in states], dtype=np.int64)
    pos = np.array([m.position_ned for m in states], dtype=float).reshape(-1, 3)
    yaw = np.array([m.rpy[2] for m in states], dtype=float)
    k = np.clip(np.searchsorted(x_ut, s_ut), 0, max(len(x_ut) - 1, 0))
    have = (len(x_ut) > 0) & (x_ut[k] == s_ut) if len(x_ut) else np.zeros(len(s_ut), bool)
    e_ut = np.array([m.utime for m in thr], dtype=np.int64)
    energy = np.array([m.energy_total for m in thr], dtype=float)

    def energy_at(utime: int) -> Optional[float]:
        if not len(e_ut):
            return None
        j = int(np.searchsorted(e_ut, utime, side="right")) - 1
        return float(energy[j]) if j >= 0 else 0.0

    # camera coverage along the true trajectory while MAPPING
    cam = camera_model(mission) if mission is not None else None
    truth_cov: dict[int, float] = {}
    if cam is not None and len(x_ut):
        on = (phase == PHASE_MAPPING) & have
        p, h = pos[k[on]], yaw[k[on]]
        altitude = cam["seabed_depth_m"] - p[:, 2]
        seen = (altitude > 0.0) & (altitude <= cam["max_altitude_m"] + 1e-9)
        p, h, altitude = p[seen], h[seen], altitude[seen]
        c = cam["camera"]
        along = 2.0 * altitude * math.tan(math.radians(c.fov_along_deg) / 2.0)
        across = 2.0 * altitude * math.tan(math.radians(c.fov_across_deg) / 2.0)
        for i, rect in rects.items():
            grid = CoverageGrid(rect, cam["cell_size_m"], cam["footprint"])
            truth_cov[i] = grid.add_poses(p, h, along, across) if len(p) else 0.0

    # cross-track on mapping lanes
    plan_ut = np.array([m.utime for m in plans], dtype=np.int64)
    plan_of = np.searchsorted(plan_ut, s_ut, side="right") - 1
    lane_err: dict[int, list[np.ndarray]] = {}
    mapping_idx = np.flatnonzero((phase == PHASE_MAPPING) & have & (leg >= 1) & (plan_of >= 0))
    if mapping_idx.size:
        keys = np.stack([plan_of[mapping_idx], leg[mapping_idx]], axis=1)
        for (pi, li) in np.unique(keys, axis=0):
            plan = plans[int(pi)]
            if li >= plan.num_waypoints or plan.leg_poi[li] < 0:
                continue
            a, b = np.asarray(plan.waypoints_ned[li - 1][:2]), np.asarray(plan.waypoints_ned[li][:2])
            length = float(np.hypot(*(b - a)))
            pid = int(plan.leg_poi[li])
            if length < MIN_LANE_LENGTH_M or pid not in rects:
                continue
            direction = math.atan2(b[1] - a[1], b[0] - a[0])
            long_side = rects[pid].long_side_heading_rad
            off = abs(math.remainder(direction - long_side, math.pi))
            if off > LANE_ANGLE_RAD:
                continue  # a transfer between lanes
            sel = mapping_idx[(keys[:, 0] == pi) & (keys[:, 1] == li)]
            u = (b - a) / length
            rel = pos[k[sel], :2] - a
            lane_err.setdefault(pid, []).append(rel[:, 0] * -u[1] + rel[:, 1] * u[0])

    end_s = float(s_ut[-1]) * 1e-6
    targets = _targets(mission)
    outcome_pois = {int(p["id"]): p for p in outcome.get("pois", [])} if outcome else {}
    detections_msgs = msgs.get("AUV_POI_DETECTION", [])
    detected_ids = {int(d.poi_id): tuple(d.position_ned[:2]) for d in detections_msgs}

    def _error(target_id: Optional[int], reported_ne) -> Optional[float]:
        """Horizontal distance of a detected POI's reported position from its hidden target [m]."""
        if target_id is None or reported_ne is None or target_id not in targets:
            return None
        return float(math.hypot(reported_ne[0] - targets[target_id][0], reported_ne[1] - targets[target_id][1]))

    pois = []
    for j, i in enumerate(int(v) for v in last.poi_id):
        rect = rects.get(i)
        entry: dict = {"id": i}
        if rect is not None:
            entry["rectangle"] = {"center_ned_m": list(rect.center_ned_m), "length_m": rect.length_m,
                                  "width_m": rect.width_m, "heading_deg": math.degrees(rect.heading_rad)}
        entry["coverage"] = truth_cov.get(i, float(last.poi_coverage[j]))
        entry["coverage_source"] = "truth" if i in truth_cov else "planner"
        entry["coverage_planner"] = float(last.poi_coverage[j])
        mapping = _interval(s_ut, (phase == PHASE_MAPPING) & (poi == i))
        visit = _interval(s_ut, np.isin(phase, (PHASE_TRANSIT, PHASE_MAPPING)) & (poi == i))
        entry["mapping_time_s"] = (mapping[1] - mapping[0]) * 1e-6 if mapping else 0.0
        entry["time_spent_s"] = (visit[1] - visit[0]) * 1e-6 if visit else 0.0
        e0 = energy_at(mapping[0]) if mapping else None
        e1 = energy_at(mapping[1]) if mapping else None
        entry["energy_J"] = (e1 - e0) if e0 is not None and e1 is not None else 0.0
        entry["energy_J_planner"] = float(last.poi_energy[j])
        errors = np.concatenate(lane_err[i]) if i in lane_err else np.zeros(0)
        entry["cross_track_rms_m"] = float(np.sqrt(np.mean(errors ** 2))) if errors.size else None
        entry["cross_track_max_m"] = float(np.max(np.abs(errors))) if errors.size else None
        entry["failed"] = bool(last.poi_failed[j])
        entry["state"], entry["reason"] = _poi_state(i, entry["failed"], mapping is not None, last, end_s)
        entry["detected"] = i in detected_ids
        target = outcome_pois.get(i, {}).get("target_id") if outcome_pois else None
        entry["target_id"] = int(target) if target is not None and target >= 0 else None
        entry["position_error_m"] = _error(entry["target_id"], detected_ids.get(i))
        pois.append(entry)

    all_err = np.concatenate([np.concatenate(v) for v in lane_err.values()]) if lane_err else np.zeros(0)
    done_idx = np.flatnonzero(np.array([m.done for m in statuses]))
    target_of = {p["id"]: p["target_id"] for p in pois}
    detections = [{"id": int(d.poi_id), "time_s": d.utime * 1e-6, "position_ned_m": list(d.position_ned),
                   "target_id": target_of.get(int(d.poi_id)),
                   "position_error_m": _error(target_of.get(int(d.poi_id)), tuple(d.position_ned[:2]))}
                  for d in detections_msgs]
    # the hidden targets no detection came from; unknown (None) without the planner's outcome
    undetected = (sorted(set(targets) - {t for t in target_of.values() if t is not None})
                  if outcome is not None else None)
    mapped = [p["coverage"] for p in pois if not p["failed"]]
    return {
        "pois": pois,
        "coverage_min": min((p["coverage"] for p in pois), default=None),
        "coverage_min_mapped": min(mapped, default=None),
        "mapping_cross_track": {
            "rms_m": float(np.sqrt(np.mean(all_err ** 2))) if all_err.size else None,
            "max_m": float(np.max(np.abs(all_err))) if all_err.size else None,
            "samples": int(all_err.size), "source": "truth"},
        "mission": {
            "phase": PHASE_NAMES[last.phase] if 0 <= last.phase < len(PHASE_NAMES) else str(last.phase),
            "done": bool(last.done), "failed": bool(last.failed), "reason": last.reason,
            "end_time_s": float(s_ut[done_idx[0]] * 1e-6) if done_idx.size else None,
            "visit_order_poi_ids": [int(v) for v in dict.fromkeys(int(x) for x in poi if x >= 0)],
            "detections": detections,
            "undetected_targets": undetected,
        },
    }


def unmet_criteria(metrics: dict, success) -> list[str]:
    """The scenario's `success` criteria (auvsim.schema.Success) the metrics do not meet."""
    unmet = []
    if success.coverage_min is not None:
        for p in metrics.get("pois", []):
            if p["coverage"] < success.coverage_min:
                unmet.append(f"POI {p['id']} coverage {p['coverage']:.3f} < {success.coverage_min}")
        if not metrics.get("pois"):
            unmet.append("coverage_min: no POI was mapped")
    if success.mapping_cross_track_rms_max_m is not None:
        rms = metrics.get("mapping_cross_track", {}).get("rms_m")
        if rms is None:
            unmet.append(f"mapping cross-track RMS <= {success.mapping_cross_track_rms_max_m} m: no mapping lane "
                         f"was flown")
        elif rms > success.mapping_cross_track_rms_max_m:
            unmet.append(f"mapping cross-track RMS {rms:.3f} m > {success.mapping_cross_track_rms_max_m} m")
    if success.tracking_rms_max is not None:
        tracking = metrics.get("tracking", {})
        for field, limit in success.tracking_rms_max.model_dump().items():
            if limit is None:
                continue
            dof, unit = field.rsplit("_", 1)
            rms = tracking.get(dof, {}).get("rms")
            value = None if rms is None else (math.degrees(rms) if unit == "deg" else rms)
            if value is None:
                unmet.append(f"{dof} tracking RMS <= {limit} {unit}: the {dof} DOF was never controlled")
            elif value > limit:
                unmet.append(f"{dof} tracking RMS {value:.3f} {unit} > {limit} {unit}")
    return unmet
