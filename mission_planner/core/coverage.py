"""Seabed coverage of a rectangle by the camera footprint along a trajectory.

The rectangle is rasterised into cells (in its own along/across axes); a cell counts as seen
once its centre lies inside the oriented footprint rectangle at some pose. Poses can be added
as they arrive (the planner reports coverage live). Marking is vectorised: per pose only the
cells of the footprint's bounding box are tested, poses in chunks.
"""

from __future__ import annotations

import math

import numpy as np

from auvbus.angles import wrap_angle
from auvbus.contract import HeadingPolicy

from .geometry import EPS_M, Footprint, Leg, Rectangle, course_rad

DEFAULT_CELL_SIZE_M = 0.1
MAX_CELLS = 4_000_000  # a finer grid is coarsened to this many cells
_CHUNK_ELEMENTS = 2_000_000  # candidate cells tested per vectorised chunk


def default_cell_size_m(footprint: Footprint | None = None) -> float:
    """A tenth of the footprint's smaller side, or 0.1 m without a footprint."""
    if footprint is None:
        return DEFAULT_CELL_SIZE_M
    return min(footprint.along_m, footprint.across_m) / 10.0


class CoverageGrid:
    """Which cells of a rectangle the camera has seen."""

    def __init__(self, rectangle: Rectangle, cell_size_m: float | None = None,
                 footprint: Footprint | None = None) -> None:
        size = default_cell_size_m(footprint) if cell_size_m is None else float(cell_size_m)
        if not size > 0.0:
            raise ValueError(f"cell size must be > 0, got {size}")
        if rectangle.area_m2 / size**2 > MAX_CELLS:
            size = math.sqrt(rectangle.area_m2 / MAX_CELLS)
        self.rectangle = rectangle
        self.n_along = max(1, math.ceil(rectangle.length_m / size - 1e-9))
        self.n_across = max(1, math.ceil(rectangle.width_m / size - 1e-9))
        self.cell_along_m = rectangle.length_m / self.n_along  # the grid fits exactly
        self.cell_across_m = rectangle.width_m / self.n_across
        self.covered = np.zeros((self.n_along, self.n_across), dtype=bool)
        self._count = 0

    @property
    def cell_area_m2(self) -> float:
        return self.cell_along_m * self.cell_across_m

    @property
    def fraction(self) -> float:
        """Fraction of the rectangle's cells seen [0..1]."""
        return self._count / self.covered.size

    @property
    def covered_area_m2(self) -> float:
        return self._count * self.cell_area_m2

    def cell_centres_local(self) -> np.ndarray:
        """(n_along, n_across, 2) cell centres (along, across) from the rectangle's centre."""
        a = (np.arange(self.n_along) + 0.5) * self.cell_along_m - 0.5 * self.rectangle.length_m
        c = (np.arange(self.n_across) + 0.5) * self.cell_across_m - 0.5 * self.rectangle.width_m
        return np.stack(np.meshgrid(a, c, indexing="ij"), axis=-1)

    def cell_centres_ned(self) -> np.ndarray:
        """(n_along, n_across, 3) cell centres NED at the rectangle's centre depth."""
        return self.rectangle.to_ned(self.cell_centres_local())

    def reset(self) -> None:
        self.covered[:] = False
        self._count = 0

    def add_pose(self, position_ned_m, heading_rad: float, footprint: Footprint) -> float:
        """One camera pose; returns the coverage fraction."""
        return self.add_poses([position_ned_m], [heading_rad], footprint.along_m,
                              footprint.across_m)

    def add_poses(self, positions_ned_m, headings_rad, footprint_along_m,
                  footprint_across_m) -> float:
        """Poses (P, >=2) NED [m] with headings (P,) [rad] and footprint sides (scalars or
        (P,) arrays, [m]: along and across the vehicle); returns the coverage fraction."""
        positions = np.atleast_2d(np.asarray(positions_ned_m, dtype=float))
        count = positions.shape[0]
        if count == 0:
            return self.fraction
        headings = np.broadcast_to(np.asarray(headings_rad, dtype=float), (count,))
        half_a = 0.5 * np.broadcast_to(np.asarray(footprint_along_m, dtype=float), (count,))
        half_c = 0.5 * np.broadcast_to(np.asarray(footprint_across_m, dtype=float), (count,))
        rect = self.rectangle
        local = rect.to_local(positions)
        relative = headings - rect.heading_rad
        cos_r, sin_r = np.cos(relative), np.sin(relative)
        # footprint's bounding box in the rectangle's axes
        extent_a = np.abs(cos_r) * half_a + np.abs(sin_r) * half_c
        extent_c = np.abs(sin_r) * half_a + np.abs(cos_r) * half_c
        da, dc = self.cell_along_m, self.cell_across_m
        origin_a, origin_c = 0.5 * rect.length_m, 0.5 * rect.width_m
        i_lo = np.ceil((local[:, 0] - extent_a + origin_a) / da - 0.5 - 1e-9).astype(np.int64)
        i_hi = np.floor((local[:, 0] + extent_a + origin_a) / da - 0.5 + 1e-9).astype(np.int64)
        j_lo = np.ceil((local[:, 1] - extent_c + origin_c) / dc - 0.5 - 1e-9).astype(np.int64)
        j_hi = np.floor((local[:, 1] + extent_c + origin_c) / dc - 0.5 + 1e-9).astype(np.int64)
        i_lo, j_lo = np.maximum(i_lo, 0), np.maximum(j_lo, 0)
        i_hi, j_hi = np.minimum(i_hi, self.n_along - 1), np.minimum(j_hi, self.n_across - 1)
        keep = (i_lo <= i_hi) & (j_lo <= j_hi) & (half_a > 0.0) & (half_c > 0.0)
        if not np.any(keep):
            return self.fraction
        idx = np.flatnonzero(keep)
        ki = int(np.max(i_hi[idx] - i_lo[idx])) + 1
        kj = int(np.max(j_hi[idx] - j_lo[idx])) + 1
        chunk = max(1, _CHUNK_ELEMENTS // (ki * kj))
        steps_i, steps_j = np.arange(ki), np.arange(kj)
        for begin in range(0, idx.size, chunk):
            sel = idx[begin:begin + chunk]
            ii = i_lo[sel, None, None] + steps_i[None, :, None]  # (p, ki, 1)
            jj = j_lo[sel, None, None] + steps_j[None, None, :]  # (p, 1, kj)
            valid = (ii <= i_hi[sel, None, None]) & (jj <= j_hi[sel, None, None])
            ca = (ii + 0.5) * da - origin_a - local[sel, 0, None, None]
            cc = (jj + 0.5) * dc - origin_c - local[sel, 1, None, None]
            cs, sn = cos_r[sel, None, None], sin_r[sel, None, None]
            forward = ca * cs + cc * sn  # cell centre in the footprint's axes
            starboard = -ca * sn + cc * cs
            inside = (valid
                      & (np.abs(forward) <= half_a[sel, None, None] + EPS_M)
                      & (np.abs(starboard) <= half_c[sel, None, None] + EPS_M))
            hit = np.nonzero(inside)
            if hit[0].size:
                rows = np.broadcast_to(ii, inside.shape)[hit]
                cols = np.broadcast_to(jj, inside.shape)[hit]
                self.covered[rows, cols] = True
        self._count = int(np.count_nonzero(self.covered))
        return self.fraction

    def overlaps(self, position_ned_m, footprint: Footprint) -> bool:
        """Cheap test: could a footprint at this position touch the rectangle?"""
        d = math.hypot(position_ned_m[0] - self.rectangle.center_ned_m[0],
                       position_ned_m[1] - self.rectangle.center_ned_m[1])
        reach = 0.5 * math.hypot(footprint.along_m, footprint.across_m)
        return d <= self.rectangle.half_diagonal_m + reach + EPS_M


def coverage_fraction(rectangle: Rectangle, positions_ned_m, headings_rad,
                      footprint: Footprint, cell_size_m: float | None = None) -> float:
    """Coverage of a rectangle by a constant footprint along poses (one shot)."""
    grid = CoverageGrid(rectangle, cell_size_m, footprint)
    return grid.add_poses(positions_ned_m, headings_rad, footprint.along_m, footprint.across_m)


def poses_along_legs(legs: list[Leg], step_m: float = 0.05, step_rad: float = 0.05,
                     initial_heading_rad: float | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The poses of flying legs exactly: lines sampled every <= step_m at the leg's heading
    (the line's direction under ALONG_LINE), hold legs as a turn on the spot from the previous
    heading (shortest way) every <= step_rad. Returns (P, 3) positions NED and (P,) headings."""
    positions: list[np.ndarray] = []
    headings: list[np.ndarray] = []
    heading = initial_heading_rad
    for leg in legs:
        start, end = np.asarray(leg.start_ned_m), np.asarray(leg.end_ned_m)
        if leg.is_hold:
            h0 = leg.heading_rad if heading is None else heading
            turn = wrap_angle(leg.heading_rad - h0)
            n = max(2, math.ceil(abs(turn) / step_rad) + 1)
            headings.append(h0 + np.linspace(0.0, turn, n))
            positions.append(np.repeat(end[None, :], n, axis=0))
            heading = leg.heading_rad
            continue
        along = course_rad(leg.start_ned_m, leg.end_ned_m)
        h = leg.heading_rad
        if leg.heading_policy == HeadingPolicy.ALONG_LINE and along is not None:
            h = along
        n = max(2, math.ceil(np.linalg.norm(end - start) / step_m) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        positions.append(start + t * (end - start))
        headings.append(np.full(n, h))
        heading = h
    if not positions:
        return np.zeros((0, 3)), np.zeros(0)
    return np.concatenate(positions), np.concatenate(headings)
