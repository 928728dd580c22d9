"""Pure core of the mission planner (no LCM, no I/O): geometry and lawnmower lanes, camera
coverage, visit order, survey detections and the MissionPlanner state machine. Navigation,
references, modes, phases and angle wrapping come from the bus library's pure part (auvbus)."""

from .coverage import (CoverageGrid, coverage_fraction, default_cell_size_m,
                       poses_along_legs)
from .detection import Detection, DetectionModel, Detector, Target, detect_along_track, pass_count
from .geometry import (Camera, Footprint, LanePolicy, Lanes, Leg, LegKind,
                       Rectangle, camera_footprint, footprint_on_lanes, footprint_size_m,
                       lane_offsets_m, lane_spacing_m, lawnmower_lanes, lawnmower_legs,
                       mapping_lanes)
from .state_machine import (EndAction, MappingConfig, MissionConfig, MissionPlanner,
                            Output, Plan, Poi, PoiDetection, PoiState, PoiStatus,
                            SurveyConfig, Tolerances)
from .survey import survey_lane_spacing_m, survey_lanes, survey_legs
from .tour import tour_length_m, visit_order

__all__ = [
    "Camera", "CoverageGrid", "Detection", "DetectionModel", "Detector", "EndAction",
    "Footprint", "LanePolicy", "Lanes", "Leg", "LegKind", "MappingConfig",
    "MissionConfig", "MissionPlanner", "Output", "Plan", "Poi",
    "PoiDetection", "PoiState", "PoiStatus", "Rectangle", "SurveyConfig", "Target",
    "Tolerances", "camera_footprint", "coverage_fraction", "default_cell_size_m",
    "detect_along_track", "footprint_on_lanes", "footprint_size_m", "lane_offsets_m",
    "lane_spacing_m", "lawnmower_lanes", "lawnmower_legs", "mapping_lanes", "pass_count",
    "poses_along_legs", "survey_lane_spacing_m", "survey_lanes", "survey_legs",
    "tour_length_m", "visit_order",
]
