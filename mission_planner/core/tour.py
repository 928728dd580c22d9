"""Visit order of points of interest: the shortest open tour from a start point (optionally
ending at a fixed point), horizontal Euclidean distances. Exact (all permutations, vectorised)
up to `exact_max_n` points, nearest neighbour improved by 2-opt above."""

from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np

EXACT_MAX_N = 8
_IMPROVEMENT_M = 1e-9


@lru_cache(maxsize=None)
def _permutations(n: int) -> np.ndarray:
    return np.array(list(itertools.permutations(range(n))), dtype=np.intp).reshape(-1, n)


def _nodes(start_ne, points_ne, end_ne) -> tuple[np.ndarray, np.ndarray]:
    """Distance matrix over [points..., start, (end)]."""
    points = np.asarray(points_ne, dtype=float)
    points = np.zeros((0, 2)) if points.size == 0 else points.reshape(len(points), -1)[:, :2]
    rows = [points, np.asarray(start_ne, dtype=float)[None, :2]]
    if end_ne is not None:
        rows.append(np.asarray(end_ne, dtype=float)[None, :2])
    nodes = np.concatenate(rows)
    distances = np.linalg.norm(nodes[:, None, :] - nodes[None, :, :], axis=-1)
    return points, distances


def tour_length_m(start_ne, points_ne, order, end_ne=None) -> float:
    """Length of start -> points[order[0]] -> ... -> (end) [m]."""
    points, d = _nodes(start_ne, points_ne, end_ne)
    n = len(points)
    path = [n, *order] + ([n + 1] if end_ne is not None else [])
    return float(sum(d[a, b] for a, b in zip(path[:-1], path[1:])))


def _exact(d: np.ndarray, n: int, has_end: bool) -> list[int]:
    perms = _permutations(n)
    cost = d[n, perms[:, 0]] + d[perms[:, :-1], perms[:, 1:]].sum(axis=1)
    if has_end:
        cost = cost + d[perms[:, -1], n + 1]
    return [int(i) for i in perms[int(np.argmin(cost))]]  # first (lexicographic) of equals


def _nearest_neighbour(d: np.ndarray, n: int) -> list[int]:
    order, left, here = [], set(range(n)), n
    while left:
        nxt = min(left, key=lambda j: (d[here, j], j))
        order.append(nxt)
        left.remove(nxt)
        here = nxt
    return order


def _two_opt(d: np.ndarray, order: list[int], n: int, has_end: bool) -> list[int]:
    """Reverse segments of the open path [start, order..., (end)] while that shortens it."""
    path = [n, *order] + ([n + 1] if has_end else [])
    last = len(path) - (2 if has_end else 1)  # last index that may move
    improved = True
    while improved:
        improved = False
        for i in range(1, last):
            for j in range(i + 1, last + 1):
                before = d[path[i - 1], path[i]]
                after = d[path[i - 1], path[j]]
                if j + 1 < len(path):
                    before += d[path[j], path[j + 1]]
                    after += d[path[i], path[j + 1]]
                if after < before - _IMPROVEMENT_M:
                    path[i:j + 1] = path[i:j + 1][::-1]
                    improved = True
    return path[1:last + 1]


def visit_order(start_ne, points_ne, end_ne=None, exact_max_n: int = EXACT_MAX_N) -> list[int]:
    """Indices into points_ne (N, >=2) in visiting order from start_ne, the shortest open tour
    (ending at end_ne if given): exact for N <= exact_max_n, nearest neighbour + 2-opt above."""
    points, d = _nodes(start_ne, points_ne, end_ne)
    n = len(points)
    if n == 0:
        return []
    if n <= exact_max_n:
        return _exact(d, n, end_ne is not None)
    return _two_opt(d, _nearest_neighbour(d, n), n, end_ne is not None)
