"""The translators: a resolved scenario -> each process's own config file (JSON).

One function per process; each returns the JSON object that process's config module reads
(autopilot/config.py, mission_planner/config.py, open_loop/config.py,
scripted_references/config.py, viz/config.py: their docstrings list the keys and units). The
processes never read the scenario schema: every default is filled in and every unit converted
here (degrees -> radians with math.radians, as the processes did before; a float survives JSON
exactly, so the cores get the same numbers). The process table (auvsim/launcher/processes.py) names which translator writes
which file.
"""
from __future__ import annotations

import math
from typing import Optional

from auvsim.schema import Mission, ReferenceStep, ResolvedScenario
from auvsim.schema.commanders import Autopilot, DofGains

AUTOPILOT_DOFS = ("surge", "sway", "heave", "yaw", "surge_speed")


def _dof_gains(g: DofGains) -> dict:
    r = g.reference
    return {"kp": g.kp, "ki": g.ki, "kd": g.kd, "derivative_filter_time_constant_s": g.derivative_filter_s,
            "max_demand": g.max_demand,
            "reference": {"kind": r.kind, "omega_n_rad_s": r.omega_n_rad_s, "zeta": r.zeta, "max_rate": r.max_rate,
                          "max_acceleration": r.max_acceleration, "time_constant_s": r.time_constant_s}}


def autopilot_section_json(a: Autopilot, thrusters: list[dict]) -> dict:
    """The scenario's `autopilot` section and the resolved thrusters -> autopilot.json."""
    delay = a.computational_delay
    return {"thrusters": thrusters, "output": a.output, "nav_timeout_s": a.nav_timeout_s,
            "command_period_s": a.command_period_s, "track_line_feedforward": a.track_line_feedforward,
            "thruster_weights": dict(a.thruster_weights),
            "nav_delay_s": {"horizontal_s": delay.horizontal_s, "vertical_s": delay.vertical_s,
                            "heading_s": delay.heading_s},
            "dofs": {name: _dof_gains(getattr(a.dofs, name)) for name in AUTOPILOT_DOFS}}


def autopilot_json(r: ResolvedScenario) -> dict:
    """autopilot.json of a run (processes.commander: autopilot)."""
    return autopilot_section_json(r.scenario.autopilot, [t.model_dump(mode="json") for t in r.thrusters])


def open_loop_json(r: ResolvedScenario) -> dict:
    """open_loop.json of a run (processes.commander: open_loop)."""
    ol = r.scenario.open_loop
    return {"thrusters": [t.name for t in r.thrusters],
            "schedule": [{"t_s": st.t_s, "commands": dict(st.commands)} for st in ol.schedule],
            "stop_commands_after_s": ol.stop_commands_after_s,
            "prbs": [{"start_s": p.start_s, "end_s": p.end_s, "bit_period_s": p.bit_period_s, "seed": p.seed,
                      "levels": list(p.levels), "gains": dict(p.gains)} for p in ol.prbs]}


def reference_step_json(step: ReferenceStep) -> dict:
    """One step of the scenario's `references` schedule -> its entry in references.json."""
    e = step.enable
    return {"t_s": step.t_s, "mode": step.mode, "pose_ned_m": list(step.pose_ned_m),
            "heading_rad": math.radians(step.heading_deg), "line_start_ned_m": list(step.line_start_ned_m),
            "line_end_ned_m": list(step.line_end_ned_m), "speed_m_s": step.speed_m_s,
            "heading_policy": step.heading_policy,
            "enable": {"surge": e.surge, "sway": e.sway, "heave": e.heave, "yaw": e.yaw}}


def references_json(r: ResolvedScenario) -> dict:
    """references.json of a run (processes.references: scripted_references)."""
    return {"steps": [reference_step_json(s) for s in r.scenario.references]}


def _rectangle(center_ne_m, length_m: float, width_m: float, heading_deg: float, depth_m: float) -> dict:
    return {"center_ned_m": [center_ne_m[0], center_ne_m[1], depth_m], "length_m": length_m, "width_m": width_m,
            "heading_rad": math.radians(heading_deg)}


def mission_section_json(m: Mission, seabed_depth_m: float, seed: int = 0) -> dict:
    """The scenario's `mission` section -> mission.json: degrees -> radians, (north, east) points
    onto the seabed, the detection model seeded with the scenario's seed unless it has its own."""
    c = m.camera
    survey: Optional[dict] = None
    detection: Optional[dict] = None
    if m.survey is not None:
        s = m.survey
        survey = {"area": _rectangle(s.area.center_ne_m, s.area.length_m, s.area.width_m, s.area.heading_deg,
                                     seabed_depth_m),
                  "swath_width_m": s.swath_width_m, "overlap": s.overlap, "depth_m": s.depth_m,
                  "speed_m_s": s.speed_m_s}
        d = m.detection
        detection = {"swath_width_m": d.swath_width_m if d.swath_width_m is not None else s.swath_width_m,
                     "probability": d.probability, "position_noise_std_m": d.position_noise_std_m,
                     "seed": seed if d.seed is None else d.seed}
    t = m.tolerances
    return {
        "seabed_depth_m": seabed_depth_m,
        "mapping": {"camera_fov_along_deg": c.fov_along_deg, "camera_fov_across_deg": c.fov_across_deg,
                    "altitude_m": c.altitude_m, "depth_m": c.depth_m,
                    "rectangle_length_m": m.rectangle.length_m, "rectangle_width_m": m.rectangle.width_m,
                    "rectangle_heading_rad": math.radians(m.rectangle.heading_deg), "overlap": c.overlap,
                    "speed_m_s": m.lanes.speed_m_s, "lane_policy": m.lanes.policy,
                    "cell_size_m": c.cell_size_m, "camera_max_altitude_m": c.max_altitude_m},
        "origin_ned_m": [0.0, 0.0, 0.0],
        "transit_depth_m": m.transit.depth_m, "transit_speed_m_s": m.transit.speed_m_s,
        "survey": survey,
        "known_pois": [{"id": p.id, "position_ned_m": [p.position_ne_m[0], p.position_ne_m[1], seabed_depth_m]}
                       for p in m.pois],
        "hidden_targets": [{"id": p.id, "position_ned_m": [p.position_ne_m[0], p.position_ne_m[1], seabed_depth_m]}
                           for p in m.hidden_targets],
        "detection": detection,
        "tolerances": {"position_m": t.position_m, "depth_m": t.depth_m, "heading_rad": math.radians(t.heading_deg),
                       "settle_time_s": t.settle_time_s},
        "leg_timeout_s": m.leg_timeout.fixed_s, "leg_timeout_scale": m.leg_timeout.scale,
        "end_action": m.end_action, "surface_depth_m": m.surface_depth_m,
    }


def mission_json(r: ResolvedScenario) -> dict:
    """mission.json of a run (processes.references: mission_planner); the metrics read it too."""
    s = r.scenario
    return mission_section_json(s.mission, s.environment.seabed_depth_m, s.seed)


def recorder_json(r: ResolvedScenario) -> dict:
    """recorder.json of a run (the live recorder, viz/config.py): what it draws besides the
    messages. Each thruster's arrow scale is the larger of its forward and backward limits; the
    camera's altitude limit follows the schema's rule (max_altitude_m, else 1.25 times the mapping
    altitude, from altitude_m or from the seabed and depth_m; null: none); the mission's hidden
    targets, survey area (heading in radians), survey swath (the detection's, else the survey's)
    and origin on the globe, as the replay reads them from scenario.resolved.yaml; whether the
    environment sets a water current that may not be zero (horizontal constant part, a current
    against depth with a speed, a Gauss-Markov current)."""
    s = r.scenario
    m = s.mission
    env = s.environment
    seabed = s.environment.seabed_depth_m
    fov, max_altitude = None, None
    camera = s.mission.camera if s.mission is not None else None
    if camera is not None:
        fov = [camera.fov_along_deg, camera.fov_across_deg]
        if camera.max_altitude_m is not None:
            max_altitude = camera.max_altitude_m
        elif camera.altitude_m is not None:
            max_altitude = 1.25 * camera.altitude_m
        elif camera.depth_m is not None and seabed is not None:
            max_altitude = 1.25 * (seabed - camera.depth_m)
    return {"vehicle_name": r.vehicle.name, "hull_length_m": r.vehicle.hull.length_m,
            "hull_diameter_m": r.vehicle.hull.diameter_m,
            "thrusters": [{"name": t.name, "position_body_m": list(t.position_body_m),
                           "direction_body": list(t.direction_body),
                           "max_thrust_n": max(t.forward_max_n or 0.0, t.backward_max_n or 0.0)} for t in r.thrusters],
            "seabed_depth_m": seabed, "initial_position_ned_m": list(s.initial_state.position_ned_m),
            "camera_fov_deg": fov, "camera_max_altitude_m": max_altitude,
            "hidden_targets": [{"id": t.id, "position_ne_m": list(t.position_ne_m)} for t in m.hidden_targets]
            if m is not None else [],
            "survey_area": {"center_ne_m": list(m.survey.area.center_ne_m), "length_m": m.survey.area.length_m,
                            "width_m": m.survey.area.width_m, "heading_rad": math.radians(m.survey.area.heading_deg)}
            if m is not None and m.survey is not None else None,
            "swath_width_m": (m.detection.swath_width_m if m.detection.swath_width_m is not None else
                              m.survey.swath_width_m if m.survey is not None else None) if m is not None else None,
            "origin": {"latitude_deg": m.origin.latitude_deg, "longitude_deg": m.origin.longitude_deg}
            if m is not None and m.origin.latitude_deg is not None else None,
            "current": bool(env.current_ned_m_s[0] or env.current_ned_m_s[1]
                            or any(row.speed_m_s for row in env.current_profile or [])
                            or env.current_gauss_markov is not None)}
