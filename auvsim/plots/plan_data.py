"""What plan_view.png draws, as pure functions (no matplotlib): the run seen from above, in
(north, east) of the NED world frame [m].

- the true track (AUV_STATE) split by mission phase (AUV_MISSION_STATUS of the same tick), and
  the navigation track (AUV_NAV, where its position bit is set);
- the survey area and its lanes (mission.json: the lawnmower of mission_planner.core.survey, the
  same segments whichever corner the planner started from);
- each POI's rectangle (the final AUV_MISSION_PLAN) rasterised into the cells of the coverage
  grid, each seen or not by the camera along the TRUE trajectory while mapping (as the metrics
  count coverage: auvsim.mission_metrics);
- the legs flown per POI: the plan's segments the planner was on while mapping that POI;
- the hidden targets (mission.json), found or missed as the planner's outcome
  (mission_done.json) links them to POIs; the detections (AUV_POI_DETECTION) with their
  distance from the target they came from;
- for a run without a mission: the autopilot's horizontal reference;
- start and end.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from auvbus.contract import VALID_POSITION, Mode, Phase
from auvsim.plots.series import phase_runs, status_reference_ned
from mission_planner.core import CoverageGrid, Rectangle, survey_lanes

HORIZONTAL_MOTION_FLOOR_M = 0.05  # a run whose true track stays within 5 cm of its start has no plan view
SCALE_BAR_FRACTION = 0.25  # the scale bar is the largest 1-2-5 length up to this part of the view's width


@dataclass
class TargetMark:
    target_id: int
    north_east_m: tuple[float, float]
    found: Optional[bool]  # None: the mission did not end, which target a POI came from is not known
    poi_id: Optional[int]  # the POI it became


@dataclass
class DetectionMark:
    poi_id: int
    time_s: float
    north_east_m: tuple[float, float]  # as reported
    target_id: Optional[int]
    error_m: Optional[float]  # horizontal distance from its target's true position


@dataclass
class PoiMark:
    poi_id: int
    rectangle: Rectangle
    grid: Optional[CoverageGrid]  # the true coverage; None without the mission's camera (no mission.json)
    legs: list[np.ndarray] = field(default_factory=list)  # (2, 2) (north, east) segments flown mapping it
    coverage: Optional[float] = None
    failed: bool = False
    visit: Optional[int] = None  # 1 for the first POI visited


@dataclass
class PlanView:
    truth_ne_m: np.ndarray  # (T, 2); (0, 2) without AUV_STATE
    truth_phase: np.ndarray  # (T,) the mission phase at each true sample (-1: no mission)
    nav_ne_m: np.ndarray  # (M, 2) with NaN where the position was not valid
    survey_area: Optional[Rectangle] = None
    survey_lanes: list[np.ndarray] = field(default_factory=list)  # (2, 2) (north, east)
    swath_width_m: Optional[float] = None
    planned_ne_m: Optional[np.ndarray] = None  # the final plan's polyline (N, 2)
    pois: list[PoiMark] = field(default_factory=list)
    targets: list[TargetMark] = field(default_factory=list)
    detections: list[DetectionMark] = field(default_factory=list)
    reference_ne_m: Optional[np.ndarray] = None  # (R, 2) the autopilot's horizontal reference (no mission)
    hold_points_ne_m: Optional[np.ndarray] = None  # (H, 2) the hold poses asked for on AUV_REFERENCE (no mission)
    reference_lines: list[np.ndarray] = field(default_factory=list)  # (2, 2) its track-line references
    mission: bool = False

    @property
    def track_ne_m(self) -> np.ndarray:
        """The track the view follows: the truth, else the navigation."""
        return self.truth_ne_m if len(self.truth_ne_m) else self.nav_ne_m

    @property
    def start_ne_m(self) -> Optional[np.ndarray]:
        ok = self.track_ne_m[np.isfinite(self.track_ne_m).all(axis=1)]
        return ok[0] if len(ok) else None

    @property
    def end_ne_m(self) -> Optional[np.ndarray]:
        ok = self.track_ne_m[np.isfinite(self.track_ne_m).all(axis=1)]
        return ok[-1] if len(ok) else None


def horizontal_motion_m(track_ne_m: np.ndarray) -> float:
    """Largest horizontal distance of the track from its first point [m] (0 for no track)."""
    ok = track_ne_m[np.isfinite(track_ne_m).all(axis=1)] if len(track_ne_m) else track_ne_m
    if len(ok) == 0:
        return 0.0
    return float(np.max(np.hypot(*(ok - ok[0]).T)))


def worth_drawing(view: PlanView) -> bool:
    """A plan view is drawn for a mission, and for a run that moved HORIZONTAL_MOTION_FLOOR_M or more."""
    return view.mission or horizontal_motion_m(view.track_ne_m) >= HORIZONTAL_MOTION_FLOOR_M


def phase_at(t_s: np.ndarray, status_t_s: np.ndarray, status_phase: np.ndarray) -> np.ndarray:
    """The mission phase at each time: the last status at or before it (-1 before the first)."""
    if len(status_t_s) == 0:
        return np.full(len(t_s), -1)
    k = np.searchsorted(status_t_s, t_s, side="right") - 1
    return np.where(k >= 0, np.asarray(status_phase)[np.clip(k, 0, None)], -1)


def phase_pieces(track_ne_m: np.ndarray, phase: np.ndarray) -> list[tuple[int, np.ndarray]]:
    """(phase, (n, 2) points) of each stretch of the track in one phase; each piece ends on the
    next one's first point, so the coloured track has no gaps."""
    out = []
    index = np.arange(len(phase), dtype=float)
    for a, b, p in phase_runs(index, phase):
        out.append((p, track_ne_m[int(a):int(b) + 1]))
    return out


def phases_on_map(view: PlanView) -> list[int]:
    """The phases whose stretches of the true track add up to HORIZONTAL_MOTION_FLOOR_M or more of
    horizontal path, in the order first flown: those the map shows (a dive or a surfacing in
    place, a phase of one tick, shows nothing and gets no legend entry)."""
    length: dict[int, float] = {}
    for phase, piece in phase_pieces(view.truth_ne_m, view.truth_phase):
        steps = np.diff(piece, axis=0)
        length[phase] = length.get(phase, 0.0) + float(np.sum(np.hypot(steps[:, 0], steps[:, 1])))
    return [p for p, m in length.items() if m >= HORIZONTAL_MOTION_FLOOR_M]


def scale_bar_m(view_width_m: float) -> float:
    """The largest of 1, 2, 5 x 10^k metres up to SCALE_BAR_FRACTION of the view's width."""
    limit = max(view_width_m * SCALE_BAR_FRACTION, 1e-6)
    k = math.floor(math.log10(limit))
    for m in (5.0, 2.0, 1.0):
        if m * 10.0 ** k <= limit * (1 + 1e-12):
            return m * 10.0 ** k
    return 10.0 ** k


def survey_geometry(mission) -> tuple[Optional[Rectangle], list[np.ndarray], Optional[float]]:
    """(area, lanes as (2, 2) (north, east) segments, swath width) of the mission's survey
    (mission_planner.core MissionConfig); (None, [], None) without one."""
    if mission is None or mission.survey is None:
        return None, [], None
    s = mission.survey
    lanes = survey_lanes(s.area, s.swath_width_m, s.overlap, 0.0)
    return s.area, [np.array([a[:2], b[:2]], dtype=float) for a, b in lanes.lines], s.swath_width_m


def _rectangles(plan) -> dict[int, Rectangle]:
    return {int(i): Rectangle(tuple(c), length, width, heading)
            for i, c, length, width, heading in zip(plan.poi_id, plan.poi_center_ned, plan.poi_length,
                                                   plan.poi_width, plan.poi_heading)}


def true_coverage(rectangles: dict[int, Rectangle], states: list, statuses: list, mission) -> dict[int, CoverageGrid]:
    """Each rectangle's coverage grid marked by the camera footprint at every true pose of a tick
    the planner was MAPPING, at the true altitude (seabed depth - depth; none above the camera's
    max altitude), oriented by the true heading: what metrics.json `pois[].coverage` counts."""
    if mission is None or not states or not statuses:
        return {}
    mapping = mission.mapping
    x_ut = np.array([m.utime for m in states], dtype=np.int64)
    s_ut = np.array([m.utime for m in statuses], dtype=np.int64)
    on_ut = s_ut[np.array([m.phase for m in statuses]) == Phase.MAPPING]
    sel = np.isin(x_ut, on_ut)
    pos = np.array([m.position_ned for m in states], dtype=float).reshape(-1, 3)[sel]
    yaw = np.array([m.rpy[2] for m in states], dtype=float)[sel]
    altitude = mapping.seabed_depth_m - pos[:, 2]
    seen = (altitude > 0.0) & (altitude <= mapping.max_altitude_m + 1e-9)
    pos, yaw, altitude = pos[seen], yaw[seen], altitude[seen]
    cam = mapping.camera
    along = 2.0 * altitude * math.tan(math.radians(cam.fov_along_deg) / 2.0)
    across = 2.0 * altitude * math.tan(math.radians(cam.fov_across_deg) / 2.0)
    grids = {}
    for i, rect in rectangles.items():
        grid = CoverageGrid(rect, mapping.cell_size_m, mapping.footprint)
        if len(pos):
            grid.add_poses(pos, yaw, along, across)
        grids[i] = grid
    return grids


def cell_corners_ne(grid: CoverageGrid) -> tuple[np.ndarray, np.ndarray]:
    """(north, east) of the corners of the grid's cells, each (n_along + 1, n_across + 1): cell
    (i, j) lies between corners (i, j) and (i + 1, j + 1), as covered[i, j] is indexed."""
    r = grid.rectangle
    a = np.arange(grid.n_along + 1) * grid.cell_along_m - 0.5 * r.length_m
    c = np.arange(grid.n_across + 1) * grid.cell_across_m - 0.5 * r.width_m
    local = np.stack(np.meshgrid(a, c, indexing="ij"), axis=-1)
    ned = r.to_ned(local)
    return ned[..., 0], ned[..., 1]


def legs_flown(plans: list, statuses: list) -> dict[int, list[np.ndarray]]:
    """{POI id: (2, 2) (north, east) segments} of the plan legs the planner flew while MAPPING
    that POI (the leg ending at waypoint current_leg of the plan in force at that tick), in the
    order flown; legs of no horizontal length (turns on the spot) left out."""
    if not plans or not statuses:
        return {}
    plan_ut = np.array([m.utime for m in plans], dtype=np.int64)
    out: dict[int, list[np.ndarray]] = {}
    seen: set[tuple[int, int]] = set()
    for m in statuses:
        if m.phase != Phase.MAPPING or m.current_leg < 1 or m.current_poi < 0:
            continue
        k = int(np.searchsorted(plan_ut, m.utime, side="right")) - 1
        if k < 0 or (k, m.current_leg) in seen:
            continue
        seen.add((k, m.current_leg))
        plan = plans[k]
        if m.current_leg >= plan.num_waypoints:
            continue
        seg = np.array([plan.waypoints_ned[m.current_leg - 1][:2], plan.waypoints_ned[m.current_leg][:2]])
        if math.hypot(*(seg[1] - seg[0])) > 1e-6:
            out.setdefault(int(m.current_poi), []).append(seg)
    return out


def target_marks(mission, outcome: Optional[dict]) -> list[TargetMark]:
    """The hidden targets, found (a POI of the planner's outcome came from it) or missed; found
    None when there is no outcome (the mission did not end)."""
    if mission is None:
        return []
    poi_of = {}
    if outcome is not None:
        for p in outcome.get("pois", []):
            t = p.get("target_id")
            if t is not None and int(t) >= 0:
                poi_of[int(t)] = int(p["id"])
    return [TargetMark(t.target_id, (float(t.position_ned_m[0]), float(t.position_ned_m[1])),
                       None if outcome is None else t.target_id in poi_of, poi_of.get(t.target_id))
            for t in mission.hidden_targets]


def detection_marks(detections: list, targets: list[TargetMark]) -> list[DetectionMark]:
    """Each AUV_POI_DETECTION with the target it came from and its distance from it [m]."""
    by_poi = {t.poi_id: t for t in targets if t.poi_id is not None}
    out = []
    for d in detections:
        t = by_poi.get(int(d.poi_id))
        ne = (float(d.position_ned[0]), float(d.position_ned[1]))
        err = None if t is None else math.hypot(ne[0] - t.north_east_m[0], ne[1] - t.north_east_m[1])
        out.append(DetectionMark(int(d.poi_id), d.utime * 1e-6, ne, None if t is None else t.target_id, err))
    return out


def reference_targets(references: list) -> tuple[np.ndarray, list[np.ndarray]]:
    """((H, 2) hold poses, (2, 2) lines) asked for on AUV_REFERENCE, each once, in the order asked:
    where the vehicle was sent, beside the autopilot's smoothed reference."""
    holds: list[tuple[float, float]] = []
    lines: list[tuple[tuple[float, float], tuple[float, float]]] = []
    for r in references:
        if r.mode == Mode.HOLD_POSE:
            p = (float(r.pose_ned[0]), float(r.pose_ned[1]))
            if p not in holds:
                holds.append(p)
        elif r.mode == Mode.TRACK_LINE:
            seg = ((float(r.line_start_ned[0]), float(r.line_start_ned[1])),
                   (float(r.line_end_ned[0]), float(r.line_end_ned[1])))
            if seg not in lines:
                lines.append(seg)
    return np.array(holds, dtype=float).reshape(-1, 2), [np.array(seg) for seg in lines]


def plan_view(msgs: dict, mission=None, outcome: Optional[dict] = None) -> PlanView:
    """Everything the plan view draws, from the decoded log (auvbus.eventlog.read_log), the
    mission (mission_planner.core MissionConfig, from mission.json) and the planner's outcome
    (mission_done.json)."""
    states = msgs.get("AUV_STATE", [])
    nav = msgs.get("AUV_NAV", [])
    statuses = msgs.get("AUV_MISSION_STATUS", [])
    plans = msgs.get("AUV_MISSION_PLAN", [])
    truth = np.array([m.position_ned[:2] for m in states], dtype=float).reshape(-1, 2)
    nav_ne = np.array([n.position_ned[:2] if n.valid & VALID_POSITION else (np.nan, np.nan) for n in nav],
                      dtype=float).reshape(-1, 2)
    s_t = np.array([m.utime for m in statuses]) * 1e-6
    phase = phase_at(np.array([m.utime for m in states]) * 1e-6, s_t, np.array([m.phase for m in statuses]))
    view = PlanView(truth, phase, nav_ne, mission=bool(statuses or plans))
    view.survey_area, view.survey_lanes, view.swath_width_m = survey_geometry(mission)
    if plans:
        final = plans[-1]
        view.planned_ne_m = np.array([w[:2] for w in final.waypoints_ned], dtype=float).reshape(-1, 2)
        rects = _rectangles(final)
        grids = true_coverage(rects, states, statuses, mission)
        flown = legs_flown(plans, statuses)
        last = statuses[-1] if statuses else None
        order = list(dict.fromkeys(int(m.current_poi) for m in statuses if m.current_poi >= 0))
        for i, rect in rects.items():
            mark = PoiMark(i, rect, grids.get(i), flown.get(i, []))
            if mark.grid is not None:
                mark.coverage = mark.grid.fraction
            elif last is not None and i in list(last.poi_id):
                mark.coverage = float(last.poi_coverage[list(last.poi_id).index(i)])  # the planner's own
            if last is not None and i in list(last.poi_id):
                mark.failed = bool(last.poi_failed[list(last.poi_id).index(i)])
            mark.visit = order.index(i) + 1 if i in order else None
            view.pois.append(mark)
    view.targets = target_marks(mission, outcome)
    view.detections = detection_marks(msgs.get("AUV_POI_DETECTION", []), view.targets)
    if not view.mission:
        ref = status_reference_ned(msgs.get("AUV_AUTOPILOT_STATUS", []))
        if ref is not None:
            view.reference_ne_m = np.stack([ref[1], ref[2]], axis=1)
        view.hold_points_ne_m, view.reference_lines = reference_targets(msgs.get("AUV_REFERENCE", []))
    return view


# ----------------------------------------------------------------------------- labels

def target_label(target: TargetMark, detection: Optional[DetectionMark]) -> str:
    """A hidden target's label, by the POI it became when it was found (the POI ids of the
    rectangles and of metrics.json), its own id after it (`POI 1 (target T2)`); a target not
    found is named by its id alone."""
    if target.found is False:
        return f"target T{target.target_id}: MISSED"
    poi = detection.poi_id if detection is not None else target.poi_id
    text = f"POI {poi} (target T{target.target_id})" if poi is not None else f"target T{target.target_id}"
    if detection is not None:
        text += f"\nfound at {detection.time_s:.0f} s"
        if detection.error_m is not None:
            text += f"\nreported {detection.error_m:.2f} m off"
    return text


def label_side(point_ne_m, track_ne_m: np.ndarray, box_width_m: float, box_height_m: float,
               gap_m: float, east_limits_m: Optional[tuple[float, float]] = None) -> str:
    """'left' or 'right' of the point: the side where a label box of that size (`gap_m` from the
    point, centred on it north-south) stays inside `east_limits_m` (the map's) and covers fewer
    points of the track; 'left' on a tie."""
    track = np.asarray(track_ne_m, dtype=float).reshape(-1, 2)
    track = track[np.isfinite(track).all(axis=1)]
    n0, e0 = float(point_ne_m[0]), float(point_ne_m[1])
    rows = track[np.abs(track[:, 0] - n0) <= 0.5 * box_height_m]
    de = rows[:, 1] - e0
    left = int(np.count_nonzero((de <= -gap_m) & (de >= -gap_m - box_width_m)))
    right = int(np.count_nonzero((de >= gap_m) & (de <= gap_m + box_width_m)))
    if east_limits_m is not None:
        fits_left = e0 - gap_m - box_width_m >= east_limits_m[0]
        fits_right = e0 + gap_m + box_width_m <= east_limits_m[1]
        if fits_left != fits_right:
            return "left" if fits_left else "right"
    return "right" if right < left else "left"


_FRACTION_AFTER_COVERAGE = re.compile(r"(coverage\D{0,40}?)\b((?:0|1)(?:\.\d+)?)\b(?!\s*%)")


def coverage_in_percent(text: str) -> str:
    """The planner's reason with a coverage written as a fraction (`min coverage (by navigation)
    0.998`) written in percent as the plan view writes it (`99.8 %`)."""
    return _FRACTION_AFTER_COVERAGE.sub(lambda m: f"{m.group(1)}{100.0 * float(m.group(2)):.1f} %", text)
