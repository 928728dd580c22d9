"""Scenario `mission` section (auvsim.schema.Mission) -> the core's MissionConfig.

Degrees (typed by people) become radians, (north, east) points go onto the seabed
(environment.seabed_depth_m), the detection model is seeded with the scenario's seed unless the
section gives its own. `auvsim run` writes what this needs as mission.json:
{"mission": <the section>, "seabed_depth_m": ..., "seed": ...}.
"""
from __future__ import annotations

import math

from auvsim.schema import Mission, MissionArea
from mission_planner.core import (Camera, DetectionModel, EndAction, LanePolicy, MappingConfig,
                                  MissionConfig, Poi, Rectangle, SurveyConfig, Target, Tolerances)


def _rectangle(area: MissionArea, depth_m: float) -> Rectangle:
    return Rectangle((area.center_ne_m[0], area.center_ne_m[1], depth_m), area.length_m, area.width_m,
                     math.radians(area.heading_deg))


def mapping_config(m: Mission, seabed_depth_m: float) -> MappingConfig:
    c = m.camera
    return MappingConfig(
        camera=Camera(c.fov_along_deg, c.fov_across_deg), seabed_depth_m=seabed_depth_m,
        altitude_m=c.altitude_m, depth_m=c.depth_m,
        rectangle_length_m=m.rectangle.length_m, rectangle_width_m=m.rectangle.width_m,
        rectangle_heading_rad=math.radians(m.rectangle.heading_deg), overlap=c.overlap,
        speed_m_s=m.lanes.speed_m_s, lane_policy=LanePolicy(m.lanes.policy),
        cell_size_m=c.cell_size_m, camera_max_altitude_m=c.max_altitude_m)


def mission_config(m: Mission, seabed_depth_m: float, seed: int = 0) -> MissionConfig:
    survey = detection = None
    if m.survey is not None:
        s = m.survey
        survey = SurveyConfig(_rectangle(s.area, seabed_depth_m), s.swath_width_m, s.overlap, s.depth_m,
                              s.speed_m_s)
        d = m.detection
        detection = DetectionModel(d.swath_width_m if d.swath_width_m is not None else s.swath_width_m,
                                   d.probability, d.position_noise_std_m, seed if d.seed is None else d.seed)
    t = m.tolerances
    return MissionConfig(
        mapping=mapping_config(m, seabed_depth_m),
        origin_ned_m=(0.0, 0.0, 0.0),
        transit_depth_m=m.transit.depth_m, transit_speed_m_s=m.transit.speed_m_s,
        survey=survey,
        known_pois=tuple(Poi(p.id, (p.position_ne_m[0], p.position_ne_m[1], seabed_depth_m)) for p in m.pois),
        hidden_targets=tuple(Target(p.id, (p.position_ne_m[0], p.position_ne_m[1], seabed_depth_m))
                             for p in m.hidden_targets),
        detection=detection,
        tolerances=Tolerances(t.position_m, t.depth_m, math.radians(t.heading_deg), t.settle_time_s),
        leg_timeout_s=m.leg_timeout.fixed_s, leg_timeout_scale=m.leg_timeout.scale,
        end_action=EndAction(m.end_action), surface_depth_m=m.surface_depth_m)


def from_json(cfg: dict) -> MissionConfig:
    """mission.json (as `auvsim run` writes it) -> MissionConfig."""
    return mission_config(Mission.model_validate(cfg["mission"]), float(cfg["seabed_depth_m"]),
                          int(cfg.get("seed", 0)))
