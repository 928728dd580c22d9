"""The scenario file's top level: the model that holds every section and the checks across
sections, and a scenario resolved with its vehicle (what `load_scenario` returns)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Optional

from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, field_validator, model_validator

from auvsim.schema.base import FieldError, Strict
from auvsim.schema.clock import Clock, Processes
from auvsim.schema.commanders import Autopilot, OpenLoop
from auvsim.schema.environment import Environment, InitialState, Sensors
from auvsim.schema.feasibility import check_measured
from auvsim.schema.mission import MAX_COVERAGE_CELLS, Mission, Success, coverage_cells
from auvsim.schema.plant_config import plant_config_json
from auvsim.schema.references import ReferenceStep
from auvsim.schema.vehicle import Thruster, Vehicle


class VehicleRef(Strict):
    file: str = Field(description="vehicle file (*.yaml or *.yml), relative to the scenario file; or a bare name "
                                  "(gavia_tested), looked for next to the scenario, then in the shipped vehicles/")
    overrides: dict = Field({}, description="values merged over the vehicle file (same structure)")




# The plant reads the seed as a signed 64-bit integer (plant_mujoco's vehicle_config.cpp) and counts
# time in int64 microseconds (utime): a duration beyond 2^63 - 1 us overflowed its tick count.
INT64_MAX = 2**63 - 1
MAX_DURATION_S = INT64_MAX // 10**6  # 9.22e12 s: duration_s in us fits an int64


class Scenario(Strict):
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$")] = Field(
        description="the run's name: letters, digits, '_', '.', '-' (it names the run folder, runs/<name>-<time>)")
    description: str = Field(
        "", description="free text on what the run shows (shown by auvsim validate and in the recording)")
    seed: int = Field(0, description="0 ... 2^63 - 1 (the plant's seed is a signed 64-bit integer)")
    duration_s: PositiveFloat = Field(
        description="simulated time the run lasts [s]: a whole multiple of clock.control_period_s; the plant's "
                    "final tick is at t = duration_s")
    vehicle: VehicleRef = Field(description="the vehicle file to fly and the values the scenario changes in it")
    environment: Environment = Field(Environment(), description="the water, gravity, current and seabed")
    initial_state: InitialState = Field(InitialState(), description="the vehicle's pose and velocity at t = 0")
    sensors: Sensors = Field(Sensors(), description="the navigation sensors the plant models (ideal by default)")
    clock: Clock = Field(
        Clock(), description="how the run keeps time: lockstep or real time, control and physics periods")
    watchdog_timeout_s: PositiveFloat = Field(0.5, description="stale commands -> thrusters zero [s]")
    processes: Processes = Field(
        Processes(), description="which process plays each role (plant, commander, references)")
    open_loop: Optional[OpenLoop] = Field(
        None, description="the open-loop commander's schedule of thruster commands (processes.commander: "
                          "open_loop)")
    autopilot: Optional[Autopilot] = Field(
        None, description="the autopilot's gains, reference models and allocation (processes.commander: autopilot)")
    references: Optional[list[ReferenceStep]] = Field(None, min_length=1,
        description="the scripted references schedule (processes.references: scripted_references): at least one "
                    "entry, times increasing")
    mission: Optional[Mission] = Field(
        None, description="the mission the planner flies (processes.references: mission_planner)")
    success: Optional[Success] = Field(None, description="pass/fail criteria of the run's metrics")

    @field_validator("seed")
    @classmethod
    def _seed_range(cls, seed: int) -> int:
        if not 0 <= seed <= INT64_MAX:
            raise ValueError(f"{seed} is outside the plant's range: expected an integer from 0 to {INT64_MAX} "
                             f"(2^63 - 1, the plant's seed being a signed 64-bit integer)")
        return seed

    @field_validator("duration_s")
    @classmethod
    def _duration_fits(cls, duration_s: float) -> float:
        if duration_s > MAX_DURATION_S:
            raise ValueError(f"{duration_s:g} s is more than the plant's clock can count: it keeps time in "
                             f"microseconds in a signed 64-bit integer, up to 2^63 - 1 us; expected at most "
                             f"{MAX_DURATION_S:g} s (and far less in practice: a run over a day needs --long-run)")
        return duration_s

    @model_validator(mode="after")
    def _consistent(self) -> "Scenario":
        if self.duration_s / self.clock.control_period_s > INT64_MAX:  # only with a period below 1 us
            raise FieldError("duration_s", f"{self.duration_s:g} s at clock.control_period_s "
                                           f"{self.clock.control_period_s:g} s is more control ticks than a signed "
                                           f"64-bit integer counts: expected at most {INT64_MAX} ticks")
        if self.processes.commander == "open_loop" and self.open_loop is None:
            raise FieldError("processes.commander", "is 'open_loop' but there is no 'open_loop' section")
        if self.processes.commander == "autopilot" and self.autopilot is None:
            raise FieldError("processes.commander", "is 'autopilot' but there is no 'autopilot' section")
        if self.processes.references == "scripted_references" and self.references is None:
            raise FieldError("processes.references", "is 'scripted_references' but there is no 'references' schedule")
        if self.references is not None and self.processes.references != "scripted_references":
            raise FieldError("references", f"this schedule is unused: processes.references is "
                                           f"'{self.processes.references}', and only 'scripted_references' plays "
                                           f"it (set processes.references: scripted_references, or remove the "
                                           f"section)")
        if self.open_loop is not None and self.processes.commander != "open_loop":
            raise FieldError("open_loop", f"this section is unused: processes.commander is "
                                          f"'{self.processes.commander}', and only 'open_loop' plays its schedule "
                                          f"(set processes.commander: open_loop, or remove the section)")
        if (self.processes.references == "scripted_references"
                and self.processes.commander not in ("autopilot", "external")):
            raise FieldError("processes.commander", f"processes.references 'scripted_references' needs "
                                                    f"processes.commander 'autopilot' or 'external', not "
                                                    f"'{self.processes.commander}' "
                                                    f"(something must follow its references)")
        ticks = self.duration_s / self.clock.control_period_s
        if abs(ticks - round(ticks)) > 1e-6:  # the division's own error is ~1e-16 x ticks
            period, below = self.clock.control_period_s, math.floor(ticks)
            nearest = " or ".join(f"{k * period:.10g} s" for k in (below, below + 1) if k > 0)
            raise FieldError("duration_s", f"{self.duration_s:g} s is not a whole multiple of "
                                           f"clock.control_period_s ({period:g} s): the run ends on a control "
                                           f"tick, so it would be cut to {below * period:.10g} s; expected a "
                                           f"multiple, the nearest being {nearest}")
        if self.references is not None and self.autopilot is not None and self.processes.commander == "autopilot":
            speed = self.autopilot.dofs.surge_speed
            for i, step in enumerate(self.references):
                if step.mode == "surge_speed" and step.enable.surge and speed.kp == speed.ki == speed.kd == 0.0:
                    raise FieldError(f"references.{i}.mode", "surge_speed needs the surge speed loop's gains, "
                                                             "autopilot.dofs.surge_speed (kp [N/(m/s)], ki, kd): "
                                                             "without them it gives no thrust and the vehicle "
                                                             "never moves")
        if self.references is not None and self.autopilot is not None and self.processes.commander == "autopilot":
            check_measured(self)
        for name in Sensors.model_fields:
            sensor = getattr(self.sensors, name)
            if sensor.enabled and sensor.delay_s >= self.duration_s:
                raise FieldError(f"sensors.{name}.delay_s", f"{sensor.delay_s:g} s is not shorter than duration_s "
                                                            f"({self.duration_s:g} s): the sensor would never report "
                                                            f"in the run; expected a delay in seconds (table 6.3: "
                                                            f"0.25 s), or sensors.{name}.enabled: false for a "
                                                            f"vehicle without it")
        if self.processes.tick_on == "nav" and self.clock.mode != "realtime":
            raise FieldError("processes.tick_on", "'nav' needs clock.mode 'realtime' (lockstep ticks are the "
                                                  "plant's SIM_CLOCK, which the participants must answer)")
        if self.references is not None:
            ts = [r.t_s for r in self.references]
            for i, (a, b) in enumerate(zip(ts, ts[1:]), 1):
                if b <= a:
                    raise FieldError(f"references.{i}.t_s",
                                     f"times t_s must increase strictly ({b:g} s follows {a:g} s)")
        schedules = (("references", self.references or []),
                     ("open_loop.schedule", self.open_loop.schedule if self.open_loop is not None else []))
        for where, steps in schedules:
            for i, step in enumerate(steps):
                if step.t_s >= self.duration_s:
                    raise FieldError(f"{where}.{i}.t_s", f"{step.t_s:g} s is not before the end of the run "
                                                         f"(duration_s = {self.duration_s:g} s), so this entry "
                                                         f"would never take effect: remove it or lengthen duration_s")
        return self

    @model_validator(mode="after")
    def _mission_consistent(self) -> "Scenario":
        m, refs = self.mission, self.processes.references
        if refs == "mission_planner" and m is None:
            raise FieldError("processes.references", "is 'mission_planner' but there is no 'mission' section")
        if m is not None and refs not in ("mission_planner", "external"):
            raise FieldError("mission", f"a 'mission' section needs processes.references 'mission_planner' (or "
                                        f"'external'), not '{refs}'")
        if refs == "mission_planner" and self.processes.commander not in ("autopilot", "external"):
            raise FieldError("processes.commander", "processes.references 'mission_planner' needs processes.commander "
                                                    "'autopilot' or 'external' (something must follow its references)")
        # after the check that something follows the references, the more telling error
        if self.autopilot is not None and self.processes.commander in ("open_loop", "none"):
            raise FieldError("autopilot", f"this section is unused: processes.commander is "
                                          f"'{self.processes.commander}', and only 'autopilot' (or an 'external' "
                                          f"commander) reads it (set processes.commander: autopilot, or remove "
                                          f"the section)")
        if self.success is not None and self.success.mapping_cross_track_rms_max_m is not None and m is None:
            raise FieldError("success.mapping_cross_track_rms_max_m", "needs a 'mission' section")
        if self.success is not None and self.success.coverage_min is not None and m is None:
            raise FieldError("success.coverage_min", "needs a 'mission' section")
        if m is None:
            return self
        seabed = self.environment.seabed_depth_m
        depths = {"mission.transit.depth_m": m.transit.depth_m, "mission.surface_depth_m": m.surface_depth_m}
        if m.survey is not None and m.survey.depth_m is not None:
            depths["mission.survey.depth_m"] = m.survey.depth_m
        if m.camera.depth_m is not None:
            depths["mission.camera.depth_m"] = m.camera.depth_m
        for name, depth in depths.items():
            if depth >= seabed:
                raise FieldError(name, f"{depth:g} m must be above the seabed (environment.seabed_depth_m = "
                                       f"{seabed:g} m)")
        if m.camera.altitude_m is not None and m.camera.altitude_m > seabed:
            raise FieldError("mission.camera.altitude_m", f"{m.camera.altitude_m:g} m is above the surface: the "
                                                          f"seabed is at {seabed:g} m")
        start_n, start_e = self.initial_state.position_ned_m[:2]
        for i, poi in enumerate(m.pois):  # a known point the run cannot even reach
            distance_m = math.hypot(poi.position_ne_m[0] - start_n, poi.position_ne_m[1] - start_e)
            transit_s = distance_m / m.transit.speed_m_s
            if transit_s >= self.duration_s:
                raise FieldError(f"mission.pois.{i}.position_ne_m",
                                 f"({poi.position_ne_m[0]:g}, {poi.position_ne_m[1]:g}) m is "
                                 f"{distance_m:.4g} m from the start: the transit alone, at "
                                 f"mission.transit.speed_m_s = {m.transit.speed_m_s:g} m/s, takes {transit_s:.4g} s, "
                                 f"not less than duration_s = {self.duration_s:g} s; expected a point the run can "
                                 f"reach (or a longer duration_s)")
        # The sensors round to the nearest step, so the reading nearest a leg's end can be half a
        # step from it on each axis: res / 2 in depth and heading, res / sqrt(2) in the horizontal.
        tol = m.tolerances
        for name, tolerance, sensor, resolution, unit, axes in (
                ("position_m", tol.position_m, "position.resolution_m", self.sensors.position.resolution_m, "m", 2),
                ("depth_m", tol.depth_m, "depth.resolution_m", self.sensors.depth.resolution_m, "m", 1),
                ("heading_deg", tol.heading_deg, "heading.resolution_deg", self.sensors.heading.resolution_deg,
                 "deg", 1)):
            nearest = 0.5 * resolution * math.sqrt(axes)
            if tolerance < nearest:
                raise FieldError(f"mission.tolerances.{name}",
                                 f"{tolerance:g} {unit} is finer than the sensor can tell (sensors.{sensor} = "
                                 f"{resolution:g} {unit}): the measurement moves in {resolution:g} {unit} steps, so "
                                 f"the reading nearest the leg's end can be {nearest:.3g} {unit} from it and the end "
                                 f"may never read as reached; expected at least {nearest:.3g} {unit}")
        c = m.camera
        altitude = c.altitude_m if c.altitude_m is not None else seabed - c.depth_m
        if c.max_altitude_m is not None and c.max_altitude_m < altitude:
            raise FieldError("mission.camera.max_altitude_m", f"must be >= the mapping altitude ({altitude:g} m)")
        self._check_coverage_grid(altitude)
        return self

    def _check_coverage_grid(self, altitude_m: float) -> None:
        """The coverage raster of each POI's rectangle (mission_planner.core.CoverageGrid, which the
        planner fills live and the metrics from the true trajectory) must have at most
        MAX_COVERAGE_CELLS cells."""
        m = self.mission
        c, rect = m.camera, m.rectangle
        if c.cell_size_m is not None:
            size, field = c.cell_size_m, "mission.camera.cell_size_m"
            what = f"{size:g} m cells make"
        else:  # the default: a tenth of the footprint's smaller side at the mapping altitude
            along = 2.0 * altitude_m * math.tan(math.radians(c.fov_along_deg) / 2.0)
            across = 2.0 * altitude_m * math.tan(math.radians(c.fov_across_deg) / 2.0)
            size, field = min(along, across) / 10.0, "mission.rectangle"
            what = f"the default cell (a tenth of the camera footprint's smaller side, {size:.3g} m) makes"
        cells = coverage_cells(rect.length_m, rect.width_m, size)
        if cells <= MAX_COVERAGE_CELLS:
            return
        smallest = math.sqrt(rect.length_m * rect.width_m / MAX_COVERAGE_CELLS)
        while True:  # up to 3 digits, and up again while the cells, whole in each direction, are too many
            shown = float(f"{smallest:.3g}")
            shown = shown if shown >= smallest else float(f"{smallest * 1.001:.3g}")
            if coverage_cells(rect.length_m, rect.width_m, shown) <= MAX_COVERAGE_CELLS:
                break
            smallest = shown * 1.001
        raise FieldError(field, f"{what} {cells} cells of the {rect.length_m:g} x {rect.width_m:g} m rectangle "
                                f"(mission.rectangle), too many to count the coverage in time (the metrics take "
                                f"about 8 us a cell for a pass of the rectangle, the planner's step grows with "
                                f"it); expected at most {MAX_COVERAGE_CELLS} cells: a cell_size_m of at least "
                                f"{shown:g} m for this rectangle")



class ResolvedScenario(BaseModel):
    model_config = ConfigDict(arbitrary_types_allowed=True, frozen=True)
    path: Path
    scenario: Scenario
    vehicle_path: Path
    vehicle: Vehicle
    thrusters: list[Thruster]

    def plant_config(self) -> dict:
        """The resolved plant config (JSON) the plant reads: SI units, thruster models merged
        (auvsim.schema.plant_config)."""
        return plant_config_json(self)
