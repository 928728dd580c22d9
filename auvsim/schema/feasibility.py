"""Physical feasibility checks of a scenario with its vehicle: a controlled DOF has a sensor and a
thruster that acts in it, the hull starts in the water and no reference puts it into the seabed,
no speed asked is beyond the vehicle's top speed. The only part of the schema that imports the
autopilot's core (its allocation and what each loop measures with), lazily, inside the checks."""
from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from auvsim.hull import hull_bottom_depth_m
from auvsim.schema.base import FieldError, ScenarioError

if TYPE_CHECKING:
    from auvsim.schema.commanders import Autopilot
    from auvsim.schema.scenario import Scenario
    from auvsim.schema.vehicle import Thruster, Vehicle


# The autopilot loops each reference mode runs, and the scenario sensor behind each nav_t bit a
# loop measures with (autopilot.core.guidance.MEASURED_WITH; the heading alone makes
# VALID_ATTITUDE, roll and pitch being 0 without an attitude sensor).
MODE_LOOPS = {"hold_pose": ("surge", "sway", "heave", "yaw"), "track_line": ("surge", "sway", "heave", "yaw"),
              "surge_speed": ("surge_speed", "heave", "yaw")}
SENSOR_OF_BIT = {1: "position", 2: "depth", 8: "heading", 16: "velocity"}  # nav_t VALID_* -> sensors.<name>


def check_measured(scenario: Scenario) -> None:
    """A scripted reference must not ask the autopilot to control a DOF (one with gains) whose
    sensor the vehicle does not have: it would never be controlled (FAULT_NAV_INVALID)."""
    from autopilot.core.guidance import MEASURED_WITH  # no numpy, no cycle with this module
    for i, step in enumerate(scenario.references or []):
        for loop in MODE_LOOPS.get(step.mode, ()):
            dof = "surge" if loop == "surge_speed" else loop
            g = getattr(scenario.autopilot.dofs, loop)
            if not getattr(step.enable, dof) or g.kp == g.ki == g.kd == 0.0:
                continue
            for sensor in (name for bit, name in SENSOR_OF_BIT.items() if MEASURED_WITH[loop] & bit):
                if not getattr(scenario.sensors, sensor).enabled:
                    raise FieldError(f"references.{i}.enable.{dof}",
                                     f"{dof} is to be controlled ({step.mode}, autopilot.dofs.{loop} has "
                                     f"gains), but sensors.{sensor}.enabled is false: the autopilot would "
                                     f"never measure it (FAULT_NAV_INVALID); enable the sensor, or set "
                                     f"references.{i}.enable.{dof}: false")


# What each autopilot DOF needs from at least one thruster: its row of the allocation's
# configuration matrix [X Y Z K M N] (autopilot.core.allocation.configuration_matrix) not zero.
_ACTUATION = {"surge": ("a force along body x (forward)", 0), "surge_speed": ("a force along body x (forward)", 0),
              "sway": ("a force along body y (starboard)", 1), "heave": ("a force along body z (down)", 2),
              "yaw": ("a moment about body z", 5)}


def _check_actuated(path: Path, vehicle_path: Path, autopilot: Autopilot, thrusters: list[Thruster]) -> None:
    """An autopilot DOF with non-zero gains needs a thruster that acts in that direction; the
    allocation weights name thrusters of the vehicle."""
    names = [t.name for t in thrusters]
    for name in autopilot.thruster_weights:
        if name not in names:
            raise ScenarioError(f"{path}: field 'autopilot.thruster_weights.{name}': the vehicle has no thruster "
                                f"'{name}'; expected one of: {', '.join(names)} ({vehicle_path})")
    from autopilot.core.allocation import configuration_matrix  # numpy only: no cycle with this module
    matrix = configuration_matrix(thrusters) if thrusters else np.zeros((6, 1))
    for dof, (what, axis) in _ACTUATION.items():
        g = getattr(autopilot.dofs, dof)
        if g.kp == 0.0 and g.ki == 0.0 and g.kd == 0.0:
            continue
        if not abs(matrix[axis]).max() > 1e-6:
            raise ScenarioError(f"{path}: field 'autopilot.dofs.{dof}': non-zero gains, but no thruster acts in "
                                f"that direction: {dof} needs {what}, and none of the vehicle's thrusters gives it "
                                f"({', '.join(t.name for t in thrusters)}; {vehicle_path}); set the {dof} gains to "
                                f"0 or add such a thruster to the vehicle")


def _check_hull_placement(path: Path, scenario: Scenario, vehicle: Vehicle) -> None:
    """The hull (auvsim.hull, at the initial attitude; level for references) must start in the
    water (its lowest point below the surface) and not inside the seabed (touching it is fine: it
    rests on it), and a reference must not ask for a depth the hull cannot reach, its lowest point
    in the seabed (the autopilot would push against the seabed for ever)."""
    seabed, hull = scenario.environment.seabed_depth_m, vehicle.hull
    s0 = scenario.initial_state
    # (field, position, attitude, the reference step it belongs to or None)
    places = [("initial_state.position_ned_m", s0.position_ned_m, [math.radians(a) for a in s0.rpy_deg], None)]
    for i, step in enumerate(scenario.references or []):
        if step.mode in ("hold_pose", "surge_speed"):
            places.append((f"references.{i}.pose_ned_m", step.pose_ned_m, (0.0, 0.0, 0.0), step))
        elif step.mode == "track_line":
            places += [(f"references.{i}.line_start_ned_m", step.line_start_ned_m, (0.0, 0.0, 0.0), step),
                       (f"references.{i}.line_end_ned_m", step.line_end_ned_m, (0.0, 0.0, 0.0), step)]
    if hull_bottom_depth_m(s0.position_ned_m, places[0][2], hull.length_m, hull.diameter_m) <= 0.0:
        raise ScenarioError(f"{path}: field 'initial_state.position_ned_m': at depth {s0.position_ned_m[2]:g} m "
                            f"the whole hull is above the surface (depth 0, positive down); expected a start in the "
                            f"water: for a level hull a depth greater than -{0.5 * hull.diameter_m:g} m")
    for field, position, rpy, step in places:
        if step is not None and step.enable.heave and position[2] < 0.0:
            raise ScenarioError(f"{path}: field '{field}': depth {position[2]:g} m is above the surface (depth 0, "
                                f"positive down): expected a depth of at least 0 m (the autopilot's heave control "
                                f"would push the hull out of the water for ever)")
        bottom = hull_bottom_depth_m(position, rpy, hull.length_m, hull.diameter_m)
        if bottom > seabed + 1e-9:
            raise ScenarioError(f"{path}: field '{field}': at depth {position[2]:g} m the hull reaches down to "
                                f"{bottom:g} m, into the seabed (environment.seabed_depth_m = {seabed:g} m; "
                                f"hull {hull.length_m:g} x {hull.diameter_m:g} m): expected a depth of at most "
                                f"{position[2] - (bottom - seabed):g} m, where the hull rests on the seabed")


def quadratic_drag(vehicle: Vehicle, dof: str, rho_kg_m3: float) -> float:
    """The quadratic damping coefficient of surge or sway the plant uses, tuner included [kg/m]:
    `quadratic`, or 0.5 rho A C_D from `drag_coefficient` with A the frontal area pi D^2 / 4
    (surge) or the lateral area L D (sway), as plant_mujoco's quadraticDragFromCd (eq. 2.29;
    a test holds the two to the plant's coefficients.json)."""
    d = getattr(vehicle.damping, dof)
    if d.drag_coefficient is not None:
        L, D = vehicle.hull.length_m, vehicle.hull.diameter_m
        area_m2 = math.pi * D * D / 4.0 if dof == "surge" else L * D
        return d.tuner * 0.5 * rho_kg_m3 * area_m2 * d.drag_coefficient
    return d.tuner * (d.quadratic or 0.0)


def top_speed_m_s(vehicle: Vehicle, thrusters: list[Thruster], dof: str, sign: float,
                  rho_kg_m3: float) -> tuple[float, float]:
    """(force [N], speed [m/s]): the most thrust every thruster together gives along body x
    (surge) or y (sway) in the direction of `sign` (+1 forward or to starboard, -1 back or to
    port), and the still-water speed at which the damping, linear u + quadratic u^2, takes all
    of it (inf without damping). An upper bound: each thruster is taken at its most in that
    direction, whatever else it has to do."""
    from autopilot.core.allocation import Thruster as AllocatorThruster  # numpy only: no cycle
    axis = 0 if dof == "surge" else 1
    force_n = 0.0
    for t in thrusters:
        low_n, high_n = AllocatorThruster.from_dict(t.as_plant_dict()).thrust_limits_n
        along = sign * t.direction_body[axis]
        force_n += max(high_n * along, low_n * along)
    linear, quadratic = getattr(vehicle.damping, dof).linear, quadratic_drag(vehicle, dof, rho_kg_m3)
    if force_n <= 0.0:
        return force_n, 0.0  # no thrust that way: it does not move so, drag or none
    if linear == 0.0 and quadratic == 0.0:
        return force_n, math.inf
    return force_n, 2.0 * force_n / (linear + math.sqrt(linear * linear + 4.0 * quadratic * force_n))


def _check_speeds(path: Path, scenario: Scenario, vehicle: Vehicle, thrusters: list[Thruster]) -> None:
    """A speed asked of the vehicle must not be beyond its top speed, plus the current (which at
    best carries it along): a surge-speed reference's and a tracked line's (its body-frame parts,
    the line against the held heading; a DOF the reference disables is not asked), a mission's
    transit and survey (flown by surge) and its lane speed (lanes and the steps between them are
    flown by surge and by sway, whichever the lane policy)."""
    rho = scenario.environment.water_density_kg_m3
    current_m_s = math.hypot(*scenario.environment.current_ned_m_s[:2])
    # (field, what, speed along body x, speed along body y); signed: + forward / starboard
    asked: list[tuple[str, str, float, float]] = []
    for i, step in enumerate(scenario.references or []):
        field = f"references.{i}.speed_m_s"
        surge, sway = float(step.enable.surge), float(step.enable.sway)
        if step.mode == "surge_speed":
            asked.append((field, "", surge * step.speed_m_s, 0.0))
        elif step.mode == "track_line" and step.heading_policy == "along_line":
            asked.append((field, "", surge * step.speed_m_s, 0.0))
        elif step.mode == "track_line":  # heading held: the line's direction in the body frame
            d_north = step.line_end_ned_m[0] - step.line_start_ned_m[0]
            d_east = step.line_end_ned_m[1] - step.line_start_ned_m[1]
            across = math.atan2(d_east, d_north) - math.radians(step.heading_deg)
            asked.append((field, f" (the line at {math.degrees(across) % 360.0:.4g} deg to the held heading)",
                          surge * step.speed_m_s * math.cos(across), sway * step.speed_m_s * math.sin(across)))
    m = scenario.mission
    if m is not None:
        asked.append(("mission.transit.speed_m_s", "", m.transit.speed_m_s, 0.0))
        if m.survey is not None and m.survey.speed_m_s is not None:
            asked.append(("mission.survey.speed_m_s", "", m.survey.speed_m_s, 0.0))
        asked += [("mission.lanes.speed_m_s", " (lanes or the steps between them flown by surge)",
                   m.lanes.speed_m_s, 0.0)]
        asked += [("mission.lanes.speed_m_s", " (lanes or the steps between them flown by sway)", 0.0,
                   side * m.lanes.speed_m_s) for side in (1.0, -1.0)]
    for field, what, along_x, along_y in asked:
        for dof, speed_m_s in (("surge", along_x), ("sway", along_y)):
            if abs(speed_m_s) <= current_m_s + 1e-9:
                continue
            sign = 1.0 if speed_m_s > 0.0 else -1.0
            force_n, top_m_s = top_speed_m_s(vehicle, thrusters, dof, sign, rho)
            if abs(speed_m_s) > top_m_s + current_m_s + 1e-9:
                direction = {("surge", 1.0): "forward", ("surge", -1.0): "astern", ("sway", 1.0): "to starboard",
                             ("sway", -1.0): "to port"}[(dof, sign)]
                current = (f" and the current (environment.current_ned_m_s) adds at most {current_m_s:g} m/s"
                           if current_m_s > 0.0 else "")
                raise ScenarioError(
                    f"{path}: field '{field}': {abs(speed_m_s):.4g} m/s {direction}{what} is beyond the vehicle's top "
                    f"speed in {dof}: its thrusters give at most {force_n:.4g} N {direction}, which the {dof} "
                    f"damping (linear {getattr(vehicle.damping, dof).linear:g} kg/s, quadratic "
                    f"{quadratic_drag(vehicle, dof, rho):.4g} kg/m) balances at {top_m_s:.3g} m/s in still "
                    f"water{current}; expected at most {top_m_s + current_m_s:.3g} m/s")
