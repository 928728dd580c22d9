"""Survey lawnmower: lanes along the area's long side, spaced swath * (1 - overlap) or less, outer
lanes half a swath inside, every point of the area within half a swath of a lane."""

import math

import numpy as np
import pytest

from auvbus.contract import HeadingPolicy
from mission_planner.core.geometry import LegKind, Rectangle
from mission_planner.core.survey import survey_lane_spacing_m, survey_lanes, survey_legs


@pytest.mark.parametrize("area", [Rectangle((100.0, 50.0, 30.0), 200.0, 90.0, math.radians(20.0)),
                                  Rectangle((0.0, 0.0, 30.0), 40.0, 120.0, math.radians(-45.0))])
@pytest.mark.parametrize("swath, overlap", [(20.0, 0.0), (20.0, 0.1), (15.0, 0.3)])
def test_survey_lanes(area, swath, overlap):
    lanes = survey_lanes(area, swath, overlap, 5.0)
    spacing = survey_lane_spacing_m(swath, overlap)
    assert spacing == pytest.approx(swath * (1 - overlap))
    offsets = np.sort(lanes.offsets_m)
    short = min(area.length_m, area.width_m)
    assert offsets[0] == pytest.approx(-(short - swath) / 2)
    assert offsets[-1] == pytest.approx((short - swath) / 2)
    assert np.all(np.diff(offsets) <= spacing + 1e-9)
    points = np.concatenate([np.linspace(s, e, 41) for s, e in lanes.lines])
    assert area.contains(points).all()
    full_length = max(area.length_m, area.width_m)
    assert all(math.dist(s[:2], e[:2]) == pytest.approx(full_length) for s, e in lanes.lines)
    # every point of the area lies within half a swath of some lane
    rng = np.random.default_rng(0)
    local = rng.uniform(-0.5, 0.5, (2000, 2)) * [area.length_m, area.width_m]
    samples = area.to_ned(local)[:, :2]
    best = np.full(len(samples), np.inf)
    for s, e in lanes.lines:
        a, b = np.asarray(s[:2]), np.asarray(e[:2])
        t = np.clip((samples - a) @ (b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(samples - (a + t[:, None] * (b - a)), axis=1))
    assert best.max() <= swath / 2 + 1e-9


def test_survey_legs_fly_like_a_torpedo():
    area = Rectangle((0.0, 0.0, 30.0), 100.0, 50.0, 0.0)
    legs = survey_legs(area, 12.0, 0.1, 5.0, 1.2, start_near_ned_m=(-80.0, 30.0, 0.0))
    assert legs[0].kind == LegKind.LANE
    assert [leg.kind for leg in legs[1::2]] == [LegKind.TRANSFER] * (len(legs) // 2)
    assert all(leg.heading_policy == HeadingPolicy.ALONG_LINE for leg in legs)
    assert all(leg.speed_m_s == 1.2 for leg in legs)
    assert all(leg.start_ned_m[2] == leg.end_ned_m[2] == 5.0 for leg in legs)
    for a, b in zip(legs[:-1], legs[1:]):
        assert a.end_ned_m == b.start_ned_m  # continuous
    # starts at the end of an outer lane nearest the start point
    assert math.dist(legs[0].start_ned_m[:2], (-50.0, 19.0)) < 1e-9
