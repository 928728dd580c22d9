"""MissionPlanner: thesis case study 1 (sec. 6.1) as a state machine over measured navigation.

Phases (mission_status_t numbers): IDLE until the first usable navigation, DIVE (hold the start
position, go to the transit depth), SURVEY (to the survey area, lawnmower over it, hidden
targets detected become POIs), then the visit order is planned (exact / 2-opt tour from where
the vehicle is), and per POI TRANSIT (line at transit depth and speed to the rectangle's first
lane) and MAPPING (align, lanes at the mapping speed and depth, camera on), END_ACTION
(surface where the vehicle is, or return to the origin at transit depth and surface there),
DONE. FAILED only when the mission cannot go on (dive or end action timed out).

A leg is reached when the vehicle is within the position, depth and heading tolerances of its
end for the settle time. A leg that takes longer than leg_timeout_s + leg_timeout_scale *
(its nominal duration) times out: a POI's transit or mapping leg marks that POI failed (with
the reason) and the mission goes on with the next POI; a survey leg is skipped; the dive or the
end action fails the mission. Transit legs, the dive and "surface here" start from the vehicle's
position when they begin; all other legs are flown as planned.

The camera is on in MAPPING only: each usable navigation pose marks every rectangle it sees,
with the footprint at the measured altitude (else seabed depth - depth), ignored above
camera_max_altitude_m. Survey detections use the measured track. Energy per rectangle is the
rise of energy_total_j while that rectangle is being mapped (0 when it is not given).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import Enum

from auvbus.angles import wrap_angle
from auvbus.contract import VALID_ALTITUDE, VALID_ATTITUDE, VALID_DEPTH, VALID_POSITION, HeadingPolicy, Mode, Phase
from auvbus.values import Nav, Reference

from .coverage import CoverageGrid
from .detection import DetectionModel, Detector, Target
from .geometry import (Camera, Footprint, LanePolicy, Leg, LegKind, Rectangle, Vector3, as_vector3,
                       course_rad, lawnmower_legs)
from .survey import survey_legs
from .tour import EXACT_MAX_N, visit_order


class EndAction(str, Enum):
    SURFACE = "surface"  # ascend where the mapping ended
    RETURN = "return"  # transit to the origin at transit depth, then ascend


class PoiState(str, Enum):
    PENDING = "pending"
    TRANSIT = "transit"
    MAPPING = "mapping"
    DONE = "done"
    FAILED = "failed"


_NEEDED = VALID_POSITION | VALID_DEPTH | VALID_ATTITUDE  # what a usable navigation has


@dataclass(frozen=True)
class Poi:
    """A point of interest known before the mission."""

    poi_id: int  # >= 0
    position_ned_m: Vector3  # depth: e.g. the seabed's


@dataclass(frozen=True)
class Tolerances:
    position_m: float = 0.5  # horizontal distance to a leg's end
    depth_m: float = 0.3
    heading_rad: float = math.radians(5.0)
    settle_time_s: float = 2.0  # how long all three must hold


@dataclass(frozen=True)
class SurveyConfig:
    area: Rectangle
    swath_width_m: float  # sensor swath; lanes spaced swath * (1 - overlap) or less
    overlap: float = 0.1  # [0, 1)
    depth_m: float | None = None  # default: the transit depth
    speed_m_s: float | None = None  # default: the transit speed


@dataclass(frozen=True)
class MappingConfig:
    """Camera mapping of a rectangle centred on each POI. Give altitude_m or depth_m."""

    camera: Camera
    seabed_depth_m: float  # altitude = seabed depth - depth
    altitude_m: float | None = None  # camera altitude while mapping
    depth_m: float | None = None  # or the mapping depth
    rectangle_length_m: float = 20.0  # side along rectangle_heading_rad
    rectangle_width_m: float = 8.0  # side across it
    rectangle_heading_rad: float = 0.0  # from north clockwise
    overlap: float = 0.2  # of adjacent lanes' footprints, [0, 1)
    speed_m_s: float = 0.3  # along lanes and transfers
    lane_policy: LanePolicy = LanePolicy.TURN_ON_SPOT
    cell_size_m: float | None = None  # coverage raster; default footprint's smaller side / 10
    camera_max_altitude_m: float | None = None  # seabed seen only below it; default 1.25 x mapping

    def __post_init__(self) -> None:
        object.__setattr__(self, "lane_policy", LanePolicy(self.lane_policy))
        if (self.altitude_m is None) == (self.depth_m is None):
            raise ValueError("MappingConfig: give exactly one of altitude_m and depth_m")
        if not self.mapping_altitude_m > 0.0:
            raise ValueError(f"MappingConfig: mapping altitude must be > 0, got "
                             f"{self.mapping_altitude_m} m")
        if not self.mapping_depth_m >= 0.0:
            raise ValueError(f"MappingConfig: mapping depth must be >= 0, got "
                             f"{self.mapping_depth_m} m")
        if self.rectangle_length_m <= 0.0 or self.rectangle_width_m <= 0.0:
            raise ValueError("MappingConfig: rectangle sides must be > 0")
        if not 0.0 <= self.overlap < 1.0:
            raise ValueError(f"MappingConfig: overlap must be in [0, 1), got {self.overlap}")
        if not self.speed_m_s > 0.0:
            raise ValueError("MappingConfig: speed_m_s must be > 0")
        if not self.max_altitude_m >= self.mapping_altitude_m:
            raise ValueError("MappingConfig: camera_max_altitude_m must be >= the mapping altitude")

    @property
    def mapping_depth_m(self) -> float:
        if self.depth_m is not None:
            return float(self.depth_m)
        return float(self.seabed_depth_m - self.altitude_m)

    @property
    def mapping_altitude_m(self) -> float:
        if self.altitude_m is not None:
            return float(self.altitude_m)
        return float(self.seabed_depth_m - self.depth_m)

    @property
    def max_altitude_m(self) -> float:
        """Highest altitude at which camera images count towards coverage [m]."""
        if self.camera_max_altitude_m is not None:
            return float(self.camera_max_altitude_m)
        return 1.25 * self.mapping_altitude_m

    @property
    def footprint(self) -> Footprint:
        """Planned footprint, at the mapping altitude."""
        return self.camera.footprint(self.mapping_altitude_m)

    def rectangle_at(self, position_ned_m: Vector3) -> Rectangle:
        return Rectangle(position_ned_m, self.rectangle_length_m, self.rectangle_width_m,
                         self.rectangle_heading_rad)


@dataclass(frozen=True)
class MissionConfig:
    mapping: MappingConfig
    origin_ned_m: Vector3 = (0.0, 0.0, 0.0)  # home (N, E) for end action "return"
    transit_depth_m: float = 2.0
    transit_speed_m_s: float = 0.5
    survey: SurveyConfig | None = None  # None: no survey, map the known POIs
    known_pois: tuple[Poi, ...] = ()
    hidden_targets: tuple[Target, ...] = ()  # found (or not) by the survey
    detection: DetectionModel | None = None  # default: p = 1, the survey's swath, no noise
    tolerances: Tolerances = field(default_factory=Tolerances)
    leg_timeout_s: float = 60.0  # fixed part of every leg's timeout
    leg_timeout_scale: float = 2.0  # times the leg's nominal duration (length / speed)
    end_action: EndAction = EndAction.SURFACE
    surface_depth_m: float = 0.0  # depth the end action ascends to
    exact_tour_max_n: int = EXACT_MAX_N  # exact visit order up to this many POIs

    def __post_init__(self) -> None:
        object.__setattr__(self, "end_action", EndAction(self.end_action))
        object.__setattr__(self, "origin_ned_m", as_vector3(self.origin_ned_m))
        object.__setattr__(self, "known_pois", tuple(self.known_pois))
        object.__setattr__(self, "hidden_targets", tuple(self.hidden_targets))
        if not self.transit_speed_m_s > 0.0:
            raise ValueError("MissionConfig: transit_speed_m_s must be > 0")
        if not self.transit_depth_m >= 0.0:
            raise ValueError("MissionConfig: transit_depth_m must be >= 0")
        if self.leg_timeout_s <= 0.0 or self.leg_timeout_scale < 0.0:
            raise ValueError("MissionConfig: leg_timeout_s must be > 0, leg_timeout_scale >= 0")
        t = self.tolerances
        if min(t.position_m, t.depth_m, t.heading_rad) <= 0.0 or t.settle_time_s < 0.0:
            raise ValueError("MissionConfig: tolerances must be > 0, settle time >= 0")
        ids = [p.poi_id for p in self.known_pois]
        if len(set(ids)) != len(ids) or any(i < 0 for i in ids):
            raise ValueError("MissionConfig: known POI ids must be unique and >= 0")
        if self.hidden_targets and self.survey is None:
            raise ValueError("MissionConfig: hidden targets need a survey to find them")
        if self.survey is not None:
            s = self.survey
            if not s.swath_width_m > 0.0 or not 0.0 <= s.overlap < 1.0:
                raise ValueError("MissionConfig: survey swath must be > 0, overlap in [0, 1)")
            if s.speed_m_s is not None and not s.speed_m_s > 0.0:
                raise ValueError("MissionConfig: survey speed must be > 0")

    @property
    def survey_depth_m(self) -> float:
        s = self.survey
        return self.transit_depth_m if s is None or s.depth_m is None else float(s.depth_m)

    @property
    def survey_speed_m_s(self) -> float:
        s = self.survey
        return self.transit_speed_m_s if s is None or s.speed_m_s is None else s.speed_m_s

    @property
    def detection_model(self) -> DetectionModel | None:
        if self.detection is not None:
            return self.detection
        return DetectionModel(self.survey.swath_width_m) if self.survey is not None else None


@dataclass(frozen=True)
class PoiStatus:
    poi_id: int
    position_ned_m: Vector3  # known, or as detected
    rectangle: Rectangle
    state: PoiState
    coverage: float  # fraction of the rectangle seen by the camera [0..1]
    energy_j: float  # thruster energy spent mapping it (0 without energy_total_j) [J]
    mapping_time_s: float  # time spent mapping it [s]
    failed: bool
    reason: str  # why it failed
    detected: bool  # found by the survey (False: known beforehand)
    target_id: int  # the hidden target it came from, -1 for a known POI


@dataclass(frozen=True)
class PoiDetection:
    """A POI found during the survey (poi_detection_t)."""

    poi_id: int
    time_s: float
    position_ned_m: Vector3
    target_id: int  # ground truth, for evaluation only


@dataclass(frozen=True)
class Plan:
    """The planned mission (mission_plan_t): waypoint 0 is the start, leg k ends at
    waypoint k; hold legs (turns, dive, surface) repeat a position."""

    waypoints_ned_m: tuple[Vector3, ...]
    leg_poi: tuple[int, ...]  # POI id mapped by the leg ending at each waypoint, else -1
    leg_kinds: tuple[LegKind | None, ...]  # kind of the leg ending at each waypoint
    poi_ids: tuple[int, ...]
    poi_rectangles: tuple[Rectangle, ...]
    visit_order: tuple[int, ...]  # POI ids in visiting order (empty until planned)


@dataclass(frozen=True)
class Output:
    time_s: float
    reference: Reference
    phase: Phase
    current_poi: int  # POI id being visited or mapped, -1 if none
    current_leg: int  # plan waypoint index where the current leg ends, -1 if none
    leg_kind: LegKind | None
    pois: tuple[PoiStatus, ...]
    new_detections: tuple[PoiDetection, ...]
    plan: Plan
    plan_changed: bool  # publish the plan
    done: bool
    failed: bool
    reason: str  # why it failed, or a summary when done


@dataclass
class _PlannedLeg:
    leg: Leg
    phase: Phase
    poi_id: int | None = None
    from_here: bool = False  # starts (line) or holds (hold leg) where the vehicle is


@dataclass
class _ActiveLeg:
    index: int
    leg: Leg  # as flown (from_here legs adjusted)
    reference: Reference
    start_time_s: float
    timeout_s: float
    settle_since_s: float | None = None


@dataclass
class _PoiRecord:
    poi: Poi
    rectangle: Rectangle
    grid: CoverageGrid
    detected: bool
    target_id: int = -1
    state: PoiState = PoiState.PENDING
    energy_start_j: float | None = None
    energy_j: float = 0.0
    mapping_start_s: float | None = None
    mapping_time_s: float = 0.0
    reason: str = ""

    def status(self) -> PoiStatus:
        return PoiStatus(self.poi.poi_id, self.poi.position_ned_m, self.rectangle, self.state,
                         self.grid.fraction, self.energy_j, self.mapping_time_s,
                         self.state == PoiState.FAILED, self.reason, self.detected,
                         self.target_id)


def _usable(nav: Nav) -> bool:
    values = (*nav.position_ned_m, nav.depth_m, nav.heading_rad)
    return (nav.valid & _NEEDED) == _NEEDED and all(math.isfinite(v) for v in values)


class MissionPlanner:
    """Call `step` once per navigation message; publish what the Output says."""

    def __init__(self, config: MissionConfig) -> None:
        self.config = config
        mapping = config.mapping
        self._footprint = mapping.footprint
        self._pois: dict[int, _PoiRecord] = {}
        for poi in config.known_pois:
            self._add_poi(Poi(poi.poi_id, as_vector3(poi.position_ned_m)), False, -1)
        self._next_id = max(self._pois, default=-1) + 1
        model = config.detection_model
        self._detector = (Detector(config.hidden_targets, model)
                          if config.hidden_targets and model is not None else None)
        self._phase = Phase.IDLE
        self._legs: list[_PlannedLeg] = []
        self._active: _ActiveLeg | None = None
        self._pois_planned = False
        self._start_ned: Vector3 = (0.0, 0.0, 0.0)
        self._visit_order: tuple[int, ...] = ()
        self._survey_skipped: list[str] = []
        self._reason = ""
        self._new: list[PoiDetection] = []
        self._plan_changed = False
        self._plan = self._make_plan()

    # -- public views -------------------------------------------------------------------
    @property
    def phase(self) -> Phase:
        return self._phase

    @property
    def plan(self) -> Plan:
        return self._plan

    @property
    def legs(self) -> tuple[Leg, ...]:
        """Planned legs; leg k ends at plan waypoint k + 1."""
        return tuple(p.leg for p in self._legs)

    @property
    def poi_statuses(self) -> tuple[PoiStatus, ...]:
        return tuple(r.status() for r in self._pois.values())

    @property
    def survey_legs_skipped(self) -> tuple[str, ...]:
        return tuple(self._survey_skipped)

    # -- the step -------------------------------------------------------------------------
    def step(self, time_s: float, nav: Nav, energy_total_j: float | None = None) -> Output:
        """One navigation message at time_s [s]; energy_total_j: thruster energy so far [J]."""
        self._new = []
        self._plan_changed = False
        usable = _usable(nav)
        if energy_total_j is not None and not math.isfinite(energy_total_j):
            energy_total_j = None
        if self._phase == Phase.IDLE:
            if usable:
                self._begin(time_s, nav, energy_total_j)
        elif self._phase not in (Phase.DONE, Phase.FAILED):
            if usable:
                self._sense(time_s, nav)
            self._account(time_s, energy_total_j)
            self._progress(time_s, nav, usable, energy_total_j)
        return self._output(time_s, nav)

    # -- planning -------------------------------------------------------------------------
    def _add_poi(self, poi: Poi, detected: bool, target_id: int) -> None:
        rect = self.config.mapping.rectangle_at(poi.position_ned_m)
        grid = CoverageGrid(rect, self.config.mapping.cell_size_m, self._footprint)
        self._pois[poi.poi_id] = _PoiRecord(poi, rect, grid, detected, target_id)

    def _begin(self, time_s: float, nav: Nav, energy: float | None) -> None:
        cfg = self.config
        n, e, _ = nav.position_ned_m
        self._start_ned = (n, e, nav.depth_m)
        dive_point = (n, e, cfg.transit_depth_m)
        self._legs = [_PlannedLeg(Leg(dive_point, dive_point, nav.heading_rad,
                                      HeadingPolicy.HOLD, LegKind.DIVE), Phase.DIVE,
                                  from_here=True)]
        if cfg.survey is not None:
            lanes = survey_legs(cfg.survey.area, cfg.survey.swath_width_m, cfg.survey.overlap,
                                cfg.survey_depth_m, cfg.survey_speed_m_s, dive_point)
            self._legs.append(_PlannedLeg(self._line(dive_point, lanes[0].start_ned_m,
                                                     cfg.transit_speed_m_s),
                                          Phase.SURVEY, from_here=True))
            self._legs += [_PlannedLeg(leg, Phase.SURVEY) for leg in lanes]
        else:
            self._plan_pois(dive_point)
        self._plan = self._make_plan()
        self._plan_changed = True
        self._activate(0, time_s, nav, energy)

    @staticmethod
    def _line(start: Vector3, end: Vector3, speed_m_s: float) -> Leg:
        heading = course_rad(start, end)
        return Leg(start, end, 0.0 if heading is None else heading, HeadingPolicy.ALONG_LINE,
                   LegKind.TRANSIT, speed_m_s)

    def _plan_pois(self, cursor: Vector3) -> None:
        """Visit order and legs for every pending POI, then the end action."""
        cfg, mapping = self.config, self.config.mapping
        self._pois_planned = True
        pending = [r for r in self._pois.values() if r.state == PoiState.PENDING]
        end = cfg.origin_ned_m if cfg.end_action == EndAction.RETURN else None
        order = visit_order(cursor, [r.poi.position_ned_m for r in pending], end,
                            cfg.exact_tour_max_n)
        self._visit_order = tuple(pending[k].poi.poi_id for k in order)
        for k in order:
            record = pending[k]
            legs = lawnmower_legs(record.rectangle, self._footprint, mapping.overlap,
                                  mapping.lane_policy, mapping.mapping_depth_m,
                                  mapping.speed_m_s, cursor)
            first = legs[0].start_ned_m
            above = (first[0], first[1], cfg.transit_depth_m)
            self._legs.append(_PlannedLeg(self._line(cursor, above, cfg.transit_speed_m_s),
                                          Phase.TRANSIT, record.poi.poi_id, from_here=True))
            self._legs += [_PlannedLeg(leg, Phase.MAPPING, record.poi.poi_id) for leg in legs]
            cursor = legs[-1].end_ned_m
        if cfg.end_action == EndAction.RETURN:
            home = (cfg.origin_ned_m[0], cfg.origin_ned_m[1], cfg.transit_depth_m)
            line = self._line(cursor, home, cfg.transit_speed_m_s)
            self._legs.append(_PlannedLeg(line, Phase.END_ACTION, from_here=True))
            up = (home[0], home[1], cfg.surface_depth_m)
            self._legs.append(_PlannedLeg(Leg(up, up, line.heading_rad, HeadingPolicy.HOLD,
                                              LegKind.SURFACE), Phase.END_ACTION))
        else:
            up = (cursor[0], cursor[1], cfg.surface_depth_m)
            self._legs.append(_PlannedLeg(Leg(up, up, 0.0, HeadingPolicy.HOLD,
                                              LegKind.SURFACE), Phase.END_ACTION,
                                          from_here=True))

    def _make_plan(self) -> Plan:
        waypoints = [self._start_ned] + [p.leg.end_ned_m for p in self._legs]
        leg_poi = [-1] + [p.poi_id if p.phase == Phase.MAPPING and p.poi_id is not None
                          else -1 for p in self._legs]
        kinds = [None] + [p.leg.kind for p in self._legs]
        ids = tuple(self._pois)
        return Plan(tuple(waypoints), tuple(leg_poi), tuple(kinds), ids,
                    tuple(self._pois[i].rectangle for i in ids), self._visit_order)

    # -- running ------------------------------------------------------------------------------
    def _sense(self, time_s: float, nav: Nav) -> None:
        if self._phase == Phase.SURVEY and self._detector is not None:
            for d in self._detector.update(time_s, nav.position_ned_m):
                poi = Poi(self._next_id, d.position_ned_m)
                self._next_id += 1
                self._add_poi(poi, True, d.target_id)
                self._new.append(PoiDetection(poi.poi_id, time_s, poi.position_ned_m,
                                              d.target_id))
            if self._new:
                self._plan = self._make_plan()
                self._plan_changed = True
        elif self._phase == Phase.MAPPING:
            footprint = self._live_footprint(nav)
            if footprint is None:
                return
            for record in self._pois.values():
                if record.grid.overlaps(nav.position_ned_m, footprint):
                    record.grid.add_pose(nav.position_ned_m, nav.heading_rad, footprint)

    def _live_footprint(self, nav: Nav) -> Footprint | None:
        mapping = self.config.mapping
        altitude = nav.altitude_m
        if not (nav.valid & VALID_ALTITUDE and math.isfinite(altitude) and altitude > 0.0):
            altitude = mapping.seabed_depth_m - nav.depth_m
        if not 0.0 < altitude <= mapping.max_altitude_m:
            return None  # on the seabed, or too high for the camera to see it
        return mapping.camera.footprint(altitude)

    def _account(self, time_s: float, energy: float | None) -> None:
        for record in self._pois.values():
            if record.state == PoiState.MAPPING:
                self._update_mapping_totals(record, time_s, energy)

    @staticmethod
    def _update_mapping_totals(record: _PoiRecord, time_s: float, energy: float | None) -> None:
        if record.mapping_start_s is not None:
            record.mapping_time_s = time_s - record.mapping_start_s
        if energy is not None:
            if record.energy_start_j is None:
                record.energy_start_j = energy
            record.energy_j = energy - record.energy_start_j

    def _progress(self, time_s: float, nav: Nav, usable: bool, energy: float | None) -> None:
        active = self._active
        assert active is not None
        if usable and self._arrived(nav, active):
            if active.settle_since_s is None:
                active.settle_since_s = time_s
            if time_s - active.settle_since_s >= self.config.tolerances.settle_time_s - 1e-9:
                self._go_to(active.index + 1, time_s, nav, energy)
            return
        active.settle_since_s = None
        if time_s - active.start_time_s > active.timeout_s:
            self._timeout(time_s, nav, energy)

    def _arrived(self, nav: Nav, active: _ActiveLeg) -> bool:
        tol = self.config.tolerances
        end = active.leg.end_ned_m
        if math.hypot(nav.position_ned_m[0] - end[0], nav.position_ned_m[1] - end[1]) \
                > tol.position_m:
            return False
        if abs(nav.depth_m - end[2]) > tol.depth_m:
            return False
        reference = active.reference
        return not (reference.enable_yaw and abs(wrap_angle(nav.heading_rad
                                                            - reference.heading_rad))
                    > tol.heading_rad)

    def _timeout(self, time_s: float, nav: Nav, energy: float | None) -> None:
        active = self._active
        assert active is not None
        planned = self._legs[active.index]
        end = active.leg.end_ned_m
        distance = math.dist((*nav.position_ned_m[:2], nav.depth_m), end)
        reason = (f"{active.leg.kind.value} leg {active.index + 1} to "
                  f"({end[0]:.1f}, {end[1]:.1f}, {end[2]:.1f}) m timed out after "
                  f"{time_s - active.start_time_s:.1f} s (limit {active.timeout_s:.1f} s), "
                  f"{distance:.2f} m from its end")
        if planned.poi_id is not None:
            record = self._pois[planned.poi_id]
            if record.state == PoiState.MAPPING:
                self._update_mapping_totals(record, time_s, energy)
            record.state = PoiState.FAILED
            record.reason = f"POI {planned.poi_id}: {reason}"
            index = active.index + 1
            while index < len(self._legs) and self._legs[index].poi_id == planned.poi_id:
                index += 1
            self._go_to(index, time_s, nav, energy)
        elif planned.phase == Phase.SURVEY:
            self._survey_skipped.append(f"survey: {reason}")
            self._go_to(active.index + 1, time_s, nav, energy)
        else:
            self._end(failed=True, reason=f"{planned.phase.name.lower()}: {reason}")

    def _go_to(self, index: int, time_s: float, nav: Nav, energy: float | None) -> None:
        previous = self._legs[self._active.index] if self._active is not None else None
        if index >= len(self._legs) and not self._pois_planned:
            n, e, _ = nav.position_ned_m
            self._plan_pois((n, e, nav.depth_m))
            self._plan = self._make_plan()
            self._plan_changed = True
        following = self._legs[index] if index < len(self._legs) else None
        if previous is not None and previous.poi_id is not None:
            record = self._pois[previous.poi_id]
            if record.state == PoiState.MAPPING and (following is None
                                                     or following.poi_id != previous.poi_id):
                self._update_mapping_totals(record, time_s, energy)
                record.state = PoiState.DONE
        if following is None:
            self._end(failed=False, reason=self._summary())
            return
        self._activate(index, time_s, nav, energy)

    def _activate(self, index: int, time_s: float, nav: Nav, energy: float | None) -> None:
        cfg = self.config
        planned = self._legs[index]
        leg = planned.leg
        n, e, _ = nav.position_ned_m
        if planned.from_here:
            if leg.is_hold:
                spot = (n, e, leg.end_ned_m[2])
                leg = replace(leg, start_ned_m=spot, end_ned_m=spot, heading_rad=nav.heading_rad)
            else:
                start = (n, e, nav.depth_m)
                heading = course_rad(start, leg.end_ned_m)
                leg = replace(leg, start_ned_m=start,
                              heading_rad=leg.heading_rad if heading is None else heading)
        reference = self._reference(leg)
        here = (n, e, nav.depth_m)
        if leg.is_hold:
            nominal_s = math.dist(here, leg.end_ned_m) / cfg.transit_speed_m_s
        else:
            nominal_s = math.dist(leg.start_ned_m, leg.end_ned_m) / max(leg.speed_m_s, 1e-6)
        timeout_s = cfg.leg_timeout_s + cfg.leg_timeout_scale * nominal_s
        self._active = _ActiveLeg(index, leg, reference, time_s, timeout_s)
        self._phase = planned.phase
        if planned.poi_id is not None:
            record = self._pois[planned.poi_id]
            if planned.phase == Phase.TRANSIT and record.state == PoiState.PENDING:
                record.state = PoiState.TRANSIT
            elif planned.phase == Phase.MAPPING and record.state in (PoiState.PENDING,
                                                                      PoiState.TRANSIT):
                record.state = PoiState.MAPPING
                record.mapping_start_s = time_s
                record.energy_start_j = energy

    @staticmethod
    def _reference(leg: Leg) -> Reference:
        if leg.is_hold:
            return Reference(Mode.HOLD_POSE, leg.end_ned_m, leg.heading_rad, leg.end_ned_m,
                             leg.end_ned_m, 0.0, HeadingPolicy.HOLD)
        return Reference(Mode.TRACK_LINE, leg.end_ned_m, leg.heading_rad, leg.start_ned_m,
                         leg.end_ned_m, leg.speed_m_s, leg.heading_policy)

    def _summary(self) -> str:
        records = list(self._pois.values())
        done = [r for r in records if r.state == PoiState.DONE]
        failed = [r.poi.poi_id for r in records if r.state == PoiState.FAILED]
        text = f"{len(done)} of {len(records)} POIs mapped"
        if done:
            text += f", min coverage (by navigation) {min(r.grid.fraction for r in done):.3f}"
        if failed:
            text += f"; failed POIs {failed}"
        if self._survey_skipped:
            text += f"; {len(self._survey_skipped)} survey legs skipped"
        return text

    def _end(self, failed: bool, reason: str) -> None:
        self._phase = Phase.FAILED if failed else Phase.DONE
        self._reason = reason
        self._active = None

    def _output(self, time_s: float, nav: Nav) -> Output:
        active = self._active
        running = active is not None and self._phase not in (Phase.IDLE, Phase.DONE,
                                                             Phase.FAILED)
        if running:
            reference = active.reference
            planned = self._legs[active.index]
            poi = -1 if planned.poi_id is None else planned.poi_id
            leg_index, kind = active.index + 1, active.leg.kind
        else:
            pose = tuple(float(v) for v in nav.position_ned_m)
            if not all(math.isfinite(v) for v in (*pose, nav.heading_rad)):
                pose, heading = (0.0, 0.0, 0.0), 0.0
            else:
                heading = wrap_angle(nav.heading_rad)
            reference = Reference(Mode.IDLE, pose, heading)  # type: ignore[arg-type]
            poi, leg_index, kind = -1, -1, None
        finished = self._phase in (Phase.DONE, Phase.FAILED)
        return Output(time_s, reference, self._phase, poi, leg_index, kind, self.poi_statuses,
                      tuple(self._new), self._plan, self._plan_changed, finished,
                      self._phase == Phase.FAILED, self._reason if finished else "")
