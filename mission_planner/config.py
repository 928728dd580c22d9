"""The mission planner's config file (mission.json, written by `auvsim run`) -> the core's MissionConfig.

The launcher has already done the scenario's conversions: angles are in radians (except the
camera's fields of view, which the core takes in degrees), points are (north, east, depth) on the
seabed, the detection model's seed is the scenario's unless the mission gave its own. Keys (SI):

    seabed_depth_m, transit_depth_m [m], transit_speed_m_s [m/s]
    origin_ned_m            home for end action "return" [m]
    mapping                 camera_fov_along_deg, camera_fov_across_deg [deg]; altitude_m, depth_m
                            (one of them, the other null) [m]; rectangle_length_m, rectangle_width_m [m];
                            rectangle_heading_rad [rad, from north clockwise]; overlap [-];
                            speed_m_s [m/s]; lane_policy (turn_on_spot | sway_between_lanes);
                            cell_size_m, camera_max_altitude_m (null: the core's default) [m]
    survey                  null, or area {center_ned_m, length_m, width_m, heading_rad},
                            swath_width_m [m], overlap [-], depth_m, speed_m_s (null: the transit's)
    detection               null, or swath_width_m [m], probability [-], position_noise_std_m [m], seed
    known_pois, hidden_targets   lists of {id, position_ned_m [m]}
    tolerances              position_m, depth_m [m], heading_rad [rad], settle_time_s [s]
    leg_timeout_s [s], leg_timeout_scale [-], end_action (surface | return), surface_depth_m [m]

Reads nothing but this file: no scenario schema, no launcher.
"""
from __future__ import annotations

from auvbus.configfile import ConfigFile
from mission_planner.core import (Camera, DetectionModel, EndAction, LanePolicy, MappingConfig,
                                  MissionConfig, Poi, Rectangle, SurveyConfig, Target, Tolerances)


def mapping_config(c: ConfigFile, seabed_depth_m: float) -> MappingConfig:
    """The `mapping` object (the camera lanes around each POI)."""
    m = MappingConfig(
        camera=Camera(c.float("camera_fov_along_deg"), c.float("camera_fov_across_deg")),
        seabed_depth_m=seabed_depth_m, altitude_m=c.optional_float("altitude_m"),
        depth_m=c.optional_float("depth_m"), rectangle_length_m=c.float("rectangle_length_m"),
        rectangle_width_m=c.float("rectangle_width_m"), rectangle_heading_rad=c.float("rectangle_heading_rad"),
        overlap=c.float("overlap"), speed_m_s=c.float("speed_m_s"),
        lane_policy=LanePolicy(c.str("lane_policy", [p.value for p in LanePolicy])),
        cell_size_m=c.optional_float("cell_size_m"), camera_max_altitude_m=c.optional_float("camera_max_altitude_m"))
    c.done()
    return m


def _rectangle(c: ConfigFile) -> Rectangle:
    r = Rectangle(c.floats("center_ned_m", 3), c.float("length_m"), c.float("width_m"), c.float("heading_rad"))
    c.done()
    return r


def _points(items: list[ConfigFile], kind):
    out = []
    for c in items:
        out.append(kind(c.int("id"), c.floats("position_ned_m", 3)))
        c.done()
    return tuple(out)


def mission_config(c: ConfigFile) -> MissionConfig:
    """mission.json (read as a ConfigFile) -> MissionConfig; ConfigError names a bad key."""
    seabed_depth_m = c.float("seabed_depth_m")
    survey = detection = None
    s = c.optional_section("survey")
    if s is not None:
        survey = SurveyConfig(_rectangle(s.section("area")), s.float("swath_width_m"), s.float("overlap"),
                              s.optional_float("depth_m"), s.optional_float("speed_m_s"))
        s.done()
    d = c.optional_section("detection")
    if d is not None:
        detection = DetectionModel(d.float("swath_width_m"), d.float("probability"), d.float("position_noise_std_m"),
                                   d.int("seed"))
        d.done()
    t = c.section("tolerances")
    tolerances = Tolerances(t.float("position_m"), t.float("depth_m"), t.float("heading_rad"), t.float("settle_time_s"))
    t.done()
    config = MissionConfig(
        mapping=mapping_config(c.section("mapping"), seabed_depth_m),
        origin_ned_m=c.floats("origin_ned_m", 3),
        transit_depth_m=c.float("transit_depth_m"), transit_speed_m_s=c.float("transit_speed_m_s"),
        survey=survey,
        known_pois=_points(c.sections("known_pois"), Poi),
        hidden_targets=_points(c.sections("hidden_targets"), Target),
        detection=detection,
        tolerances=tolerances,
        leg_timeout_s=c.float("leg_timeout_s"), leg_timeout_scale=c.float("leg_timeout_scale"),
        end_action=EndAction(c.str("end_action", [a.value for a in EndAction])),
        surface_depth_m=c.float("surface_depth_m"))
    c.done()
    return config


def from_json(data: dict, path: str = "mission.json") -> MissionConfig:
    """mission.json's content (as `auvsim run` writes it) -> MissionConfig."""
    return mission_config(ConfigFile(data, path))


def read(path: str) -> MissionConfig:
    """The planner's config file at `path`."""
    return mission_config(ConfigFile.read(path))
