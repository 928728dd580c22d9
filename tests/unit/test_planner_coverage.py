"""Camera coverage raster: a straight pass covers footprint width * length / area (within one cell),
the planned lanes flown exactly cover >= 99 %, incremental updates equal one batch."""

import math

import numpy as np
import pytest

from mission_planner.core.coverage import (CoverageGrid, coverage_fraction, default_cell_size_m,
                                           poses_along_legs)
from mission_planner.core.geometry import Camera, Footprint, LanePolicy, Rectangle, lawnmower_legs

RECT = Rectangle((40.0, -10.0, 20.0), 20.0, 10.0, math.radians(30.0))
FOOTPRINT = Footprint(along_m=2.0, across_m=3.0)
CELL = 0.1


def _straight_pass(rect, offset_across_m, heading_offset_rad, step_m=0.02):
    along = np.arange(-rect.length_m / 2, rect.length_m / 2 + 1e-12, step_m)
    local = np.stack([along, np.full_like(along, offset_across_m)], axis=-1)
    return rect.to_ned(local), np.full(len(along), rect.heading_rad + heading_offset_rad)


@pytest.mark.parametrize("offset_m", [0.0, 0.73, -2.31])
def test_straight_surge_pass_covers_width_times_length(offset_m):
    positions, headings = _straight_pass(RECT, offset_m, 0.0)
    fraction = coverage_fraction(RECT, positions, headings, FOOTPRINT, CELL)
    expected = FOOTPRINT.across_m * RECT.length_m / RECT.area_m2  # across footprint spans the strip
    one_cell = CELL * RECT.length_m / RECT.area_m2  # one column of cells along the pass
    assert abs(fraction - expected) <= one_cell


def test_straight_sway_pass_uses_the_along_footprint():
    positions, headings = _straight_pass(RECT, 1.1, math.pi / 2)  # bow across the pass: sway
    fraction = coverage_fraction(RECT, positions, headings, FOOTPRINT, CELL)
    expected = FOOTPRINT.along_m * RECT.length_m / RECT.area_m2
    assert abs(fraction - expected) <= CELL * RECT.length_m / RECT.area_m2


def test_single_pose_and_outside_pose():
    grid = CoverageGrid(RECT, CELL)
    assert grid.fraction == 0.0
    centre = RECT.center_ned_m
    grid.add_pose(centre, RECT.heading_rad, FOOTPRINT)
    assert grid.covered_area_m2 == pytest.approx(FOOTPRINT.along_m * FOOTPRINT.across_m, abs=1e-9)
    grid.add_pose((centre[0] + 100.0, centre[1], 0.0), 0.0, FOOTPRINT)  # far away: nothing
    assert grid.covered_area_m2 == pytest.approx(6.0, abs=1e-9)
    grid.reset()
    assert grid.fraction == 0.0


def test_footprint_larger_than_rectangle_covers_all():
    small = Rectangle((0.0, 0.0, 0.0), 1.0, 0.5, 1.0)
    assert coverage_fraction(small, [(0.0, 0.0)], [0.3], FOOTPRINT, 0.05) == 1.0


def test_incremental_equals_batch_and_per_pose_footprints():
    positions, headings = _straight_pass(RECT, 0.5, 0.4, step_m=0.05)
    batch = CoverageGrid(RECT, CELL)
    batch.add_poses(positions, headings, FOOTPRINT.along_m, FOOTPRINT.across_m)
    live = CoverageGrid(RECT, CELL)
    for p, h in zip(positions, headings):
        live.add_pose(p, h, FOOTPRINT)
    np.testing.assert_array_equal(batch.covered, live.covered)
    sizes = np.linspace(1.0, 3.0, len(positions))  # per-pose footprint (altitude changes)
    varying = CoverageGrid(RECT, CELL)
    varying.add_poses(positions, headings, sizes, sizes)
    assert 0.0 < varying.fraction < 1.0


def test_default_cell_size_and_grid_fit():
    assert default_cell_size_m(FOOTPRINT) == pytest.approx(0.2)
    assert default_cell_size_m(None) == 0.1
    grid = CoverageGrid(RECT, 0.3)  # 20 / 0.3 -> 67 cells, resized to fit exactly
    assert grid.n_along * grid.cell_along_m == pytest.approx(RECT.length_m)
    assert grid.n_across * grid.cell_across_m == pytest.approx(RECT.width_m)


@pytest.mark.parametrize("policy", list(LanePolicy))
@pytest.mark.parametrize("overlap", [0.0, 0.1, 0.3])
@pytest.mark.parametrize("rect", [RECT, Rectangle((0.0, 0.0, 20.0), 7.0, 16.0, -2.0)])
def test_planned_lanes_flown_exactly_cover_99_percent(rect, overlap, policy):
    footprint = Camera(60.0, 45.0).footprint(3.0)
    legs = lawnmower_legs(rect, footprint, overlap, policy, 17.0, 0.3)
    positions, headings = poses_along_legs(legs, step_m=0.05, step_rad=0.05)
    assert rect.contains(positions, tol_m=1e-9).all()  # the whole track stays inside
    fraction = coverage_fraction(rect, positions, headings, footprint)
    assert fraction >= 0.99
