"""Planner geometry: rectangles, camera footprint, lawnmower lanes and the legs of both lane
policies (lanes inside the rectangle, spacing <= footprint * (1 - overlap), full width covered)."""

import math

import numpy as np
import pytest

from auvbus.angles import wrap_angle
from auvbus.contract import HeadingPolicy
from mission_planner.core.geometry import (
    Camera, Footprint, LanePolicy, LegKind, Rectangle, camera_footprint,
    footprint_on_lanes, footprint_size_m, lane_offsets_m, lane_spacing_m, lawnmower_legs,
    mapping_lanes,
)

TOL = 1e-9
RECTANGLES = [
    Rectangle((0.0, 0.0, 20.0), 20.0, 8.0, 0.0),
    Rectangle((12.0, -7.0, 15.0), 20.0, 8.0, math.radians(30.0)),
    Rectangle((-3.0, 4.0, 15.0), 6.0, 25.0, math.radians(-110.0)),  # long side across heading
    Rectangle((5.0, 5.0, 15.0), 10.0, 10.0, math.radians(200.0)),
    Rectangle((0.0, 0.0, 15.0), 2.0, 1.5, 0.3),  # smaller than the footprint: one lane
    Rectangle((0.0, 0.0, 15.0), 3.0, 6.0, 0.3),  # turn_on_spot: lanes of zero length
]
FOOTPRINT = Footprint(along_m=3.2, across_m=2.4)
OVERLAPS = [0.0, 0.2, 0.5]


def direction(leg) -> float:
    """Direction of a line leg, from north clockwise [rad]."""
    return math.atan2(leg.end_ned_m[1] - leg.start_ned_m[1], leg.end_ned_m[0] - leg.start_ned_m[0])


def test_rectangle_local_frame_and_corners():
    r = Rectangle((10.0, 20.0, 5.0), 4.0, 2.0, math.radians(90.0))  # long side points east
    # 2 m north, 1 m east of the centre: 1 m along, 2 m to port
    np.testing.assert_allclose(r.to_local([12.0, 21.0]), [1.0, -2.0], atol=1e-12)
    back = r.to_ned(r.to_local([[12.0, 21.0, 0.0]]))
    np.testing.assert_allclose(back, [[12.0, 21.0, 5.0]], atol=1e-12)
    # front-port (north-east), front-starboard, rear-starboard, rear-port: clockwise from above
    np.testing.assert_allclose(r.corners_ned(), [[11.0, 22.0, 5.0], [9.0, 22.0, 5.0],
                                                 [9.0, 18.0, 5.0], [11.0, 18.0, 5.0]], atol=1e-12)
    assert r.contains((10.0, 22.0)) and r.contains((11.0, 18.0))  # edges and corners included
    assert not r.contains((10.0, 22.0 + 1e-6)) and not r.contains((11.001, 20.0))
    assert r.contains(r.corners_ned()).all()
    assert r.area_m2 == 8.0 and r.long_side_heading_rad == pytest.approx(math.radians(90.0))
    with pytest.raises(ValueError):
        Rectangle((0, 0, 0), 0.0, 1.0, 0.0)


def test_footprint_is_2h_tan_half_fov():
    cam = Camera(fov_along_deg=60.0, fov_across_deg=90.0)
    fp = cam.footprint(3.0)
    assert fp.along_m == pytest.approx(2 * 3.0 * math.tan(math.radians(30.0)), abs=1e-12)
    assert fp.across_m == pytest.approx(6.0, abs=1e-12)
    assert camera_footprint(cam, depth_m=17.0, seabed_depth_m=20.0) == fp
    assert footprint_size_m(90.0, 1.0) == pytest.approx(2.0)
    with pytest.raises(ValueError):
        footprint_size_m(60.0, 0.0)


def test_lane_spacing_and_offsets():
    assert lane_spacing_m(2.0, 0.25) == pytest.approx(1.5)
    offsets = lane_offsets_m(10.0, 2.0, 0.25)  # span 8 m in <= 1.5 m steps: 7 lanes, 1.333 m apart
    assert len(offsets) == 7
    assert offsets[0] == pytest.approx(-4.0) and offsets[-1] == pytest.approx(4.0)
    np.testing.assert_allclose(np.diff(offsets), 8.0 / 6.0)
    exact_fit = lane_offsets_m(10.0, 2.0, 0.0)
    np.testing.assert_allclose(exact_fit, [-4.0, -2.0, 0.0, 2.0, 4.0])
    assert list(lane_offsets_m(1.5, 2.0, 0.2)) == [0.0]
    with pytest.raises(ValueError):
        lane_spacing_m(2.0, 1.0)


@pytest.mark.parametrize("policy", list(LanePolicy))
@pytest.mark.parametrize("overlap", OVERLAPS)
@pytest.mark.parametrize("rect", RECTANGLES)
def test_lanes_inside_and_cover_the_width(rect, overlap, policy):
    across_lanes, along_lanes = footprint_on_lanes(FOOTPRINT, policy)
    lanes = mapping_lanes(rect, FOOTPRINT, overlap, policy, 15.0, (-50.0, 3.0, 0.0))
    # lanes parallel to the long side
    for k, (start, end) in enumerate(lanes.lines):
        if math.dist(start[:2], end[:2]) > TOL:
            d = math.atan2(end[1] - start[1], end[0] - start[0])
            assert abs(math.sin(d - rect.long_side_heading_rad)) < 1e-9
            assert abs(wrap_angle(d - lanes.headings_rad[k])) < 1e-9
    # every lane point inside the rectangle
    for start, end in lanes.lines:
        t = np.linspace(0.0, 1.0, 51)[:, None]
        points = np.asarray(start) + t * (np.asarray(end) - np.asarray(start))
        assert rect.contains(points, tol_m=TOL).all()
    # offsets across the lanes: outer lanes half a footprint inside,
    # spacing <= footprint * (1 - overlap)
    long_m, short_m = max(rect.length_m, rect.width_m), min(rect.length_m, rect.width_m)
    offsets = np.sort(np.asarray(lanes.offsets_m))
    spacing = lane_spacing_m(across_lanes, overlap)
    if short_m > across_lanes:
        assert offsets[0] == pytest.approx(-(short_m - across_lanes) / 2, abs=TOL)
        assert offsets[-1] == pytest.approx((short_m - across_lanes) / 2, abs=TOL)
        assert np.all(np.diff(offsets) <= spacing + TOL)
        fewest = math.ceil((short_m - across_lanes) / spacing - 1e-9) + 1
        assert len(offsets) == fewest  # no extra lane
    else:
        assert list(offsets) == [0.0]
    # the union of the footprints spans the full width, with at least the requested overlap
    lo, hi = offsets - across_lanes / 2, offsets + across_lanes / 2
    assert lo[0] <= -short_m / 2 + TOL and hi[-1] >= short_m / 2 - TOL
    assert np.all(lo[1:] <= hi[:-1] - overlap * across_lanes + TOL)
    # the footprint reaches the lane ends' edges, lane ends half a footprint inside
    for start, end in lanes.lines:
        q = rect.to_local([start, end])
        along = q[:, 0] if rect.length_m >= rect.width_m else q[:, 1]
        expected = max(long_m / 2 - along_lanes / 2, 0.0)
        np.testing.assert_allclose(np.sort(np.abs(along)), [expected, expected], atol=TOL)


@pytest.mark.parametrize("rect", RECTANGLES)
def test_sway_policy_holds_one_heading_across_the_lanes(rect):
    legs = lawnmower_legs(rect, FOOTPRINT, 0.2, LanePolicy.SWAY_BETWEEN_LANES, 15.0, 0.25)
    assert legs[0].kind == LegKind.TURN and legs[0].is_hold
    psi = legs[0].heading_rad
    assert all(leg.heading_rad == pytest.approx(psi) for leg in legs)
    assert all(leg.heading_policy == HeadingPolicy.HOLD for leg in legs)
    assert not any(leg.kind == LegKind.TURN for leg in legs[1:])  # never turns
    for leg in legs[1:]:
        assert leg.speed_m_s == 0.25
        if leg.length_m < TOL:
            continue
        d = direction(leg)
        if leg.kind == LegKind.LANE:  # pure sway: line perpendicular to the heading
            assert abs(math.cos(d - psi)) < 1e-9
        else:  # transfer: a short surge ahead
            assert leg.kind == LegKind.TRANSFER and abs(wrap_angle(d - psi)) < 1e-9
    kinds = [leg.kind for leg in legs[1:]]
    assert kinds == [LegKind.LANE, LegKind.TRANSFER] * (len(kinds) // 2) + [LegKind.LANE]


@pytest.mark.parametrize("rect", RECTANGLES)
def test_turn_on_spot_policy_surges_lanes_turns_and_sways_over(rect):
    legs = lawnmower_legs(rect, FOOTPRINT, 0.2, LanePolicy.TURN_ON_SPOT, 15.0, 0.25)
    kinds = [leg.kind for leg in legs]
    n_lanes = kinds.count(LegKind.LANE)
    zero_length = legs[1].length_m < TOL  # rectangle no longer than the footprint along the lanes
    between = [LegKind.TRANSFER, LegKind.LANE]
    if not zero_length:
        between = [LegKind.TURN, *between]
    assert kinds == [LegKind.TURN, LegKind.LANE] + between * (n_lanes - 1)
    for k, leg in enumerate(legs):
        if leg.kind == LegKind.LANE:
            assert leg.heading_policy == HeadingPolicy.ALONG_LINE
            assert legs[k - 1].heading_rad == pytest.approx(leg.heading_rad)  # aligned before it
            if leg.length_m > TOL:
                assert abs(wrap_angle(direction(leg) - leg.heading_rad)) < 1e-9
        elif leg.kind == LegKind.TURN and k > 0:  # rotate 180 deg on the spot at the lane's end
            assert leg.start_ned_m == leg.end_ned_m == legs[k - 1].end_ned_m
            turn = wrap_angle(leg.heading_rad - legs[k - 1].heading_rad)
            assert abs(turn) == pytest.approx(math.pi)
        elif leg.kind == LegKind.TRANSFER:  # sway: heading held, line perpendicular to it
            assert leg.heading_policy == HeadingPolicy.HOLD
            assert leg.heading_rad == pytest.approx(legs[k - 1].heading_rad)
            assert abs(math.cos(direction(leg) - leg.heading_rad)) < 1e-9


def test_thesis_mapping_example_surge_20_sway_4():
    """Surge 20 m, sway 4 m, rotate 180 deg: a rectangle whose lanes are 20 m long, 4 m apart."""
    footprint = Footprint(along_m=2.0, across_m=5.0)  # 4 m spacing at 20 % overlap
    rect = Rectangle((0.0, 0.0, 20.0), 22.0, 13.0, 0.0)
    legs = lawnmower_legs(rect, footprint, 0.2, LanePolicy.TURN_ON_SPOT, 15.0, 0.3)
    lanes = [leg for leg in legs if leg.kind == LegKind.LANE]
    transfers = [leg for leg in legs if leg.kind == LegKind.TRANSFER]
    assert len(lanes) == 3 and all(leg.length_m == pytest.approx(20.0) for leg in lanes)
    assert all(leg.length_m == pytest.approx(4.0) for leg in transfers)


def test_start_near_picks_the_nearest_corner():
    """Of the four ways to fly the lanes, the one whose first point is nearest the approach."""
    rect = RECTANGLES[1]
    centre = np.asarray(rect.center_ned_m[:2])
    default = mapping_lanes(rect, FOOTPRINT, 0.2, LanePolicy.TURN_ON_SPOT, 15.0)
    candidates = [np.asarray(p[:2]) for p in (*default.lines[0], *default.lines[-1])]
    firsts = set()
    for corner in rect.corners_ned():
        near = centre + 1.5 * (corner[:2] - centre)
        lanes = mapping_lanes(rect, FOOTPRINT, 0.2, LanePolicy.TURN_ON_SPOT, 15.0, (*near, 0.0))
        first = np.asarray(lanes.lines[0][0][:2])
        nearest = min(np.linalg.norm(c - near) for c in candidates)
        assert np.linalg.norm(first - near) == pytest.approx(nearest)
        firsts.add(tuple(np.round(first, 6)))
    assert len(firsts) == 4
