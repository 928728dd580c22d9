"""The scenario's `mission` (what the mission planner flies) and `success` (pass/fail criteria of
the run's metrics) sections."""
from __future__ import annotations

import math
from typing import Annotated, Literal, Optional

from pydantic import Field, NonNegativeFloat, NonNegativeInt, PositiveFloat, model_validator

from auvsim.schema.base import FieldError, Strict, Vec2


# ---------------------------------------------------------------------------------- mission
# The `mission` section (processes.references: mission_planner): thesis case study 1 (sec. 6.1) as data.
# mission_planner/config.py maps it onto the planner core's MissionConfig. NED world frame with
# its origin at the simulation's origin; positions are (north, east) [m], POIs lie on the seabed
# (environment.seabed_depth_m); headings in degrees from north clockwise.

Fraction = Annotated[float, Field(ge=0.0, le=1.0)]
Overlap = Annotated[float, Field(ge=0.0, lt=1.0)]
FieldOfView = Annotated[float, Field(gt=0.0, lt=180.0)]


class MissionOrigin(Strict):
    """Where the local NED origin (0, 0) is on the globe: for display only."""
    latitude_deg: Optional[Annotated[float, Field(ge=-90.0, le=90.0)]] = Field(
        None, description="latitude of the NED origin [deg], -90 to 90 (WGS 84; display only)")
    longitude_deg: Optional[Annotated[float, Field(ge=-180.0, le=180.0)]] = Field(
        None, description="longitude of the NED origin [deg], -180 to 180 (display only)")

    @model_validator(mode="after")
    def _both(self) -> "MissionOrigin":
        if (self.latitude_deg is None) != (self.longitude_deg is None):
            raise ValueError("give both latitude_deg and longitude_deg, or neither")
        return self


class MissionTransit(Strict):
    depth_m: NonNegativeFloat = Field(description="depth of dive, transits and (by default) the survey [m]")
    speed_m_s: PositiveFloat = Field(description="along-track speed of transits (and by default the survey) [m/s]")


class MissionArea(Strict):
    """An oriented rectangle on the seabed."""
    center_ne_m: Vec2 = Field(description="centre (north, east) [m]")
    length_m: PositiveFloat = Field(description="side along heading_deg [m]")
    width_m: PositiveFloat = Field(description="side across heading_deg [m]")
    heading_deg: float = Field(0.0, description="direction of the length side, from north clockwise [deg]")


class MissionSurvey(Strict):
    """Lawnmower over the area with a swath sensor that finds the hidden targets."""
    area: MissionArea = Field(description="the rectangle the lawnmower covers")
    swath_width_m: PositiveFloat = Field(description="full swath of the search sensor [m]; lanes spaced "
                                                     "swath * (1 - overlap) or less")
    overlap: Overlap = Field(0.1, description="overlap of adjacent lanes' swaths [0, 1)")
    depth_m: Optional[NonNegativeFloat] = Field(None, description="default: transit.depth_m")
    speed_m_s: Optional[PositiveFloat] = Field(None, description="default: transit.speed_m_s")


class MissionDetection(Strict):
    """Seeded detection model of the survey: each pass abeam within half the swath detects a
    not-yet-found target with this probability (mission_planner/core/detection.py)."""
    probability: Fraction = Field(
        1.0, description="probability that a pass abeam within half the swath detects a target [0, 1]")
    swath_width_m: Optional[PositiveFloat] = Field(None, description="default: survey.swath_width_m")
    position_noise_std_m: NonNegativeFloat = Field(0.0, description="std of the reported north and east [m]")
    seed: Optional[NonNegativeInt] = Field(None, description="default: the scenario's seed")


class MissionPoint(Strict):
    id: NonNegativeInt = Field(
        description="identifier of the point, unique within its list (pois or hidden_targets)")
    position_ne_m: Vec2 = Field(description="(north, east) on the seabed [m]")


class MissionRectangle(Strict):
    """The rectangle mapped around each POI (centred on it)."""
    length_m: PositiveFloat = Field(20.0, description="side along heading_deg [m]")
    width_m: PositiveFloat = Field(4.0, description="side across heading_deg [m]")
    heading_deg: float = Field(0.0, description="direction of the length side, from north clockwise [deg]")


class MissionCamera(Strict):
    """Downward camera; mapping at altitude_m above the seabed or at depth_m (give one)."""
    fov_along_deg: FieldOfView = Field(description="full field of view along the vehicle [deg]")
    fov_across_deg: FieldOfView = Field(description="full field of view across the vehicle [deg]")
    altitude_m: Optional[PositiveFloat] = Field(None, description="mapping altitude above the seabed [m]")
    depth_m: Optional[NonNegativeFloat] = Field(None, description="or the mapping depth [m]")
    overlap: Overlap = Field(0.2, description="of adjacent lanes' footprints [0, 1)")
    max_altitude_m: Optional[PositiveFloat] = Field(
        None, description="images above this altitude do not count; default 1.25 x the mapping altitude [m]")
    cell_size_m: Optional[PositiveFloat] = Field(
        None, description="coverage raster cell; default a tenth of the footprint's smaller side [m]")

    @model_validator(mode="after")
    def _one_height(self) -> "MissionCamera":
        if (self.altitude_m is None) == (self.depth_m is None):
            raise ValueError("give exactly one of altitude_m and depth_m")
        if self.max_altitude_m is not None and self.altitude_m is not None \
                and self.max_altitude_m < self.altitude_m:
            raise FieldError("max_altitude_m", f"must be >= altitude_m ({self.altitude_m:g} m)")
        return self


class MissionLanes(Strict):
    policy: Literal["turn_on_spot", "sway_between_lanes"] = Field(
        "turn_on_spot", description="turn_on_spot: surge along lanes, rotate 180 deg, sway to the next lane; "
                                    "sway_between_lanes: one heading, lanes flown by sway")
    speed_m_s: PositiveFloat = Field(0.3, description="mapping speed along lanes and transfers [m/s]")


class MissionTolerances(Strict):
    """A leg is reached when all three hold for settle_time_s."""
    position_m: PositiveFloat = Field(0.5, description="horizontal distance to the leg's end [m]")
    depth_m: PositiveFloat = Field(0.3, description="depth error below which a leg's end counts as reached [m]")
    heading_deg: PositiveFloat = Field(
        5.0, description="heading error below which a leg's end counts as reached [deg]")
    settle_time_s: NonNegativeFloat = Field(2.0, description="time the three tolerances must hold together [s]")


class MissionLegTimeout(Strict):
    """A leg times out after fixed_s + scale * (its nominal duration, length / speed)."""
    fixed_s: PositiveFloat = Field(60.0, description="fixed part of a leg's timeout [s]")
    scale: NonNegativeFloat = Field(
        2.0, description="multiple of the leg's nominal duration (length / speed) added to fixed_s [-]")


class Mission(Strict):
    origin: MissionOrigin = Field(
        MissionOrigin(), description="where the NED origin is on the globe (display only)")
    transit: MissionTransit = Field(
        description="depth and speed of the dive, the transits and (by default) the survey")
    survey: Optional[MissionSurvey] = Field(None, description="none: map the known pois only")
    detection: MissionDetection = Field(
        MissionDetection(), description="the seeded model of how the survey finds hidden targets")
    hidden_targets: list[MissionPoint] = Field([], description="seabed targets the survey may find")
    pois: list[MissionPoint] = Field([], description="points of interest known before the mission")
    rectangle: MissionRectangle = Field(
        MissionRectangle(), description="the rectangle mapped around each POI, centred on it")
    camera: MissionCamera = Field(
        description="the downward camera that maps the POI rectangles, and its coverage raster")
    lanes: MissionLanes = Field(MissionLanes(), description="how the mapping lanes are flown")
    tolerances: MissionTolerances = Field(MissionTolerances(), description="when a leg's end counts as reached")
    leg_timeout: MissionLegTimeout = Field(
        MissionLegTimeout(), description="how long a leg may take before the planner gives it up")
    end_action: Literal["surface", "return"] = Field(
        "surface", description="surface where mapping ended, or transit home to (0, 0) and surface there")
    surface_depth_m: NonNegativeFloat = Field(0.0, description="depth the end action ascends to [m]")

    @model_validator(mode="after")
    def _consistent(self) -> "Mission":
        for what, points in (("pois", self.pois), ("hidden_targets", self.hidden_targets)):
            ids = [p.id for p in points]
            if len(set(ids)) != len(ids):
                raise FieldError(what, "ids must be unique")
        if self.hidden_targets and self.survey is None:
            raise FieldError("hidden_targets", "hidden_targets need a survey section to be found")
        return self


class TrackingLimits(Strict):
    surge_m: Optional[PositiveFloat] = Field(None, description="largest RMS surge tracking error [m]")
    sway_m: Optional[PositiveFloat] = Field(None, description="largest RMS sway tracking error [m]")
    heave_m: Optional[PositiveFloat] = Field(None, description="largest RMS heave (depth) tracking error [m]")
    yaw_deg: Optional[PositiveFloat] = Field(None, description="largest RMS heading tracking error [deg]")


class Success(Strict):
    """Pass/fail of a run beyond finishing: any criterion not met fails it (metrics.json says which)."""
    coverage_min: Optional[Fraction] = Field(None, description="every POI's camera coverage (true trajectory)")
    mapping_cross_track_rms_max_m: Optional[PositiveFloat] = Field(
        None, description="RMS cross-track error (true trajectory) on mapping lanes [m]")
    tracking_rms_max: Optional[TrackingLimits] = Field(None, description="autopilot error RMS per DOF")




# Cells of one POI rectangle's coverage raster. Measured (mission_planner.core.CoverageGrid, the
# demo's 20 x 4 m rectangle mapped in two lanes at 0.3 m/s and 20 Hz, 2666 poses, footprint 2.33
# x 3.19 m): the metrics' one-shot coverage takes 0.75 s at 89 000 cells, 1.6 s at 200 000 and
# 7.8 s at 800 000 (about 8 us a cell: each cell is tested by the ~150 poses that overfly it), and
# the planner's live step 0.37 ms at 89 000 cells against 0.18 ms at the default 1548. A budget of
# 100 000 keeps the metrics of such a rectangle near a second; the default cell gives 1548.
MAX_COVERAGE_CELLS = 100_000


def coverage_cells(length_m: float, width_m: float, cell_size_m: float) -> int:
    """Cells of a rectangle's coverage raster, as mission_planner.core.CoverageGrid makes it."""
    return max(1, math.ceil(length_m / cell_size_m - 1e-9)) * max(1, math.ceil(width_m / cell_size_m - 1e-9))
