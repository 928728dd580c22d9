"""Visit order: exact on small cases (checked against an independent brute force and known
answers), nearest neighbour + 2-opt above the exact limit, fast."""

import itertools
import math
import time

import numpy as np
import pytest

from mission_planner.core.tour import tour_length_m, visit_order


def brute_force_length(start, points, end=None):
    best = math.inf
    for perm in itertools.permutations(range(len(points))):
        path = [start] + [points[i] for i in perm] + ([end] if end is not None else [])
        best = min(best, sum(math.dist(a[:2], b[:2]) for a, b in zip(path[:-1], path[1:])))
    return best


def test_known_answers():
    assert visit_order((0.0, 0.0), []) == []
    assert visit_order((0.0, 0.0), [(5.0, 0.0)]) == [0]
    # on a line from the start: nearest first, no back and forth
    assert visit_order((0.0, 0.0), [(30.0, 0.0), (10.0, 0.0), (20.0, 0.0)]) == [1, 2, 0]
    # start in the middle: go to the nearer end first, then sweep to the far end
    line = [(-1.0, 0.0), (4.0, 0.0), (-2.0, 0.0), (8.0, 0.0)]
    assert visit_order((0.0, 0.0), line) == [0, 2, 1, 3]
    # a fixed end (return home) changes the answer: a square visited around, ending next to home
    square = [(10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
    assert visit_order((0.0, 0.0), square, end_ne=(0.0, 0.0)) in ([0, 1, 2], [2, 1, 0])


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("with_end", [False, True])
def test_exact_is_optimal_on_random_small_cases(seed, with_end):
    rng = np.random.default_rng(seed)
    n = 1 + seed % 7
    points = [tuple(p) for p in rng.uniform(-50.0, 50.0, (n, 3))]
    start = tuple(rng.uniform(-50.0, 50.0, 2))
    end = tuple(rng.uniform(-50.0, 50.0, 2)) if with_end else None
    order = visit_order(start, points, end)
    assert sorted(order) == list(range(n))
    best = brute_force_length(start, points, end)
    assert tour_length_m(start, points, order, end) == pytest.approx(best, abs=1e-9)


def test_eight_points_exact_and_fast():
    rng = np.random.default_rng(42)
    points = [tuple(p) for p in rng.uniform(0.0, 100.0, (8, 2))]
    t0 = time.perf_counter()
    order = visit_order((0.0, 0.0), points)
    assert time.perf_counter() - t0 < 0.5
    best = brute_force_length((0.0, 0.0), points)
    assert tour_length_m((0.0, 0.0), points, order) == pytest.approx(best)


def _nearest_neighbour_length(start, points):
    left, here, total = list(range(len(points))), start, 0.0
    while left:
        j = min(left, key=lambda k: math.dist(here[:2], points[k][:2]))
        total += math.dist(here[:2], points[j][:2])
        here = points[j]
        left.remove(j)
    return total


@pytest.mark.parametrize("seed", range(5))
def test_heuristic_above_eight_is_valid_and_not_worse_than_nearest_neighbour(seed):
    rng = np.random.default_rng(100 + seed)
    points = [tuple(p) for p in rng.uniform(0.0, 200.0, (30, 2))]
    t0 = time.perf_counter()
    order = visit_order((0.0, 0.0), points)
    assert time.perf_counter() - t0 < 0.5
    assert sorted(order) == list(range(30))
    greedy = _nearest_neighbour_length((0.0, 0.0), points)
    assert tour_length_m((0.0, 0.0), points, order) <= greedy + 1e-9


def test_heuristic_finds_the_optimum_where_it_is_obvious():
    # nine points on a shuffled line: the optimum is the sorted order
    xs = [3.0, 9.0, 1.0, 7.0, 5.0, 2.0, 8.0, 4.0, 6.0]
    order = visit_order((0.0, 0.0), [(x, 0.0) for x in xs])
    assert [xs[i] for i in order] == sorted(xs)
    # nine points on a circle, start on the circle: around the circle, length 8 chords
    angles = np.linspace(0.0, 2 * math.pi, 11)[1:-1]  # 36 deg apart, none at the start
    rng = np.random.default_rng(1)
    perm = rng.permutation(9)
    circle = [(10 * math.cos(angles[i]), 10 * math.sin(angles[i])) for i in perm]
    order = visit_order((10.0, 0.0), circle)
    chord = 2 * 10 * math.sin(math.pi / 10)
    assert tour_length_m((10.0, 0.0), circle, order) == pytest.approx(9 * chord, rel=1e-9)
