"""The survey: a lawnmower over the survey area for a swath sensor, lanes parallel to the
area's long side, spaced swath * (1 - overlap) or less, the outer lanes half a swath inside the
edges. Lanes run the area's full length (a swath sensor sees abeam only). Flown like a torpedo:
bow along every lane and transfer line."""

from __future__ import annotations

from auvbus.contract import HeadingPolicy

from .geometry import (Lanes, Leg, LegKind, Rectangle, Vector3, course_rad,
                       lane_spacing_m, lawnmower_lanes)


def survey_lane_spacing_m(swath_width_m: float, overlap: float) -> float:
    """Largest lane spacing for the overlap: swath * (1 - overlap) [m]."""
    return lane_spacing_m(swath_width_m, overlap)


def survey_lanes(area: Rectangle, swath_width_m: float, overlap: float, depth_m: float,
                 start_near_ned_m: Vector3 | None = None) -> Lanes:
    return lawnmower_lanes(area, swath_width_m, overlap, 0.0, depth_m, start_near_ned_m)


def survey_legs(area: Rectangle, swath_width_m: float, overlap: float, depth_m: float,
                speed_m_s: float, start_near_ned_m: Vector3 | None = None) -> list[Leg]:
    """Lanes and transfers (ALONG_LINE) in flight order, starting nearest start_near_ned_m."""
    lanes = survey_lanes(area, swath_width_m, overlap, depth_m, start_near_ned_m)
    legs: list[Leg] = []
    for k, (start, end) in enumerate(lanes.lines):
        legs.append(Leg(start, end, lanes.headings_rad[k], HeadingPolicy.ALONG_LINE,
                        LegKind.LANE, speed_m_s))
        if k + 1 < len(lanes.lines):
            nxt = lanes.lines[k + 1][0]
            heading = course_rad(end, nxt)
            legs.append(Leg(end, nxt, lanes.step_heading_rad if heading is None else heading,
                            HeadingPolicy.ALONG_LINE, LegKind.TRANSFER, speed_m_s))
    return legs
