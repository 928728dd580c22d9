"""Survey detection model: a pass within swath/2 detects with probability p (seeded, binomial
tolerance), deterministic for a seed and independent of how the track is sampled."""

import math

import numpy as np
import pytest

from mission_planner.core.detection import (DetectionModel, Detector, Target, detect_along_track,
                                            pass_count)

SWATH = 10.0


def straight_track(length_m=100.0, step_m=0.5, east_m=0.0):
    north = np.arange(0.0, length_m + 1e-9, step_m)
    return np.stack([north, np.full_like(north, east_m), np.full_like(north, 5.0)], axis=-1)


def test_inside_the_swath_detected_outside_not():
    targets = [Target(0, (50.0, SWATH / 2 - 1e-6, 20.0)),   # just inside, starboard
               Target(1, (50.0, -SWATH / 2 + 1e-6, 20.0)),  # just inside, port
               Target(2, (50.0, SWATH / 2 + 1e-3, 20.0)),   # just outside
               Target(3, (-3.0, 0.0, 20.0)),                # behind the start: never abeam
               Target(4, (103.0, 0.0, 20.0))]               # beyond the end
    found = detect_along_track(targets, DetectionModel(SWATH, 1.0), straight_track())
    assert sorted(d.target_id for d in found) == [0, 1]
    assert all(d.position_ned_m == d.true_position_ned_m for d in found)  # no noise configured
    d0 = next(d for d in found if d.target_id == 0)
    # reported with the segment from 50 m (sample 100) to sample 101
    assert d0.time_s == pytest.approx(101.0)


def test_each_straight_pass_counts_once():
    track = straight_track(step_m=0.5)
    assert pass_count((50.0, 3.0), track, SWATH) == 1
    assert pass_count((50.0, 0.0), track, SWATH) == 1  # exactly on the track, at a sample
    back_and_forth = np.concatenate([track, track[::-1], track])
    assert pass_count((50.0, 3.0), back_and_forth, SWATH) == 3
    assert pass_count((50.0, 7.0), back_and_forth, SWATH) == 0


def test_seeded_deterministic_and_independent_of_sampling():
    rng = np.random.default_rng(5)
    targets = [Target(i, (float(n), float(e), 20.0))
               for i, (n, e) in enumerate(rng.uniform([0, -5], [100, 5], (40, 2)))]
    model = DetectionModel(SWATH, probability=0.5, position_noise_std_m=0.7, seed=11)
    a = detect_along_track(targets, model, straight_track(step_m=0.5))
    b = detect_along_track(targets, model, straight_track(step_m=0.5))
    c = detect_along_track(targets[::-1], model, straight_track(step_m=0.13))  # other rate, order
    key = lambda found: sorted((d.target_id, d.position_ned_m) for d in found)
    assert key(a) == key(b) == key(c)
    assert 5 < len(a) < 35  # p = 0.5 of 40
    other = detect_along_track(targets, DetectionModel(SWATH, 0.5, 0.7, seed=12), straight_track())
    assert key(other) != key(a)


@pytest.mark.parametrize("p", [0.1, 0.5, 0.85])
def test_detection_probability_per_pass(p):
    """n = 4000 seeded trials of one pass: the fraction detected is within 4 binomial standard
    deviations sqrt(p (1 - p) / n) of p; two passes give 1 - (1 - p)^2."""
    n = 4000
    target = [Target(7, (50.0, 2.0, 20.0))]
    one = straight_track(step_m=100.0)  # a single segment past the target
    two = np.concatenate([one, one[::-1]])
    def hits(track):
        return sum(bool(detect_along_track(target, DetectionModel(SWATH, p, seed=s), track))
                   for s in range(n))

    hits_one, hits_two = hits(one), hits(two)
    sigma = math.sqrt(p * (1 - p) / n)
    assert abs(hits_one / n - p) <= 4 * sigma
    p2 = 1 - (1 - p) ** 2
    assert abs(hits_two / n - p2) <= 4 * math.sqrt(p2 * (1 - p2) / n)


def test_position_noise_statistics_and_detect_once():
    sigma, n = 0.5, 2000
    errors = []
    there = straight_track(step_m=25.0)
    for s in range(n):
        model = DetectionModel(SWATH, 1.0, sigma, seed=s)
        detector = Detector((Target(3, (50.0, 1.0, 20.0)),), model)
        found = []
        for p in np.concatenate([there, there[::-1]]):
            found += detector.update(0.0, p)
        assert len(found) == 1 and detector.passes[3] == 1  # detected once, no further trials
        d = found[0]
        assert d.position_ned_m[2] == 20.0
        errors.append(np.subtract(d.position_ned_m[:2], d.true_position_ned_m[:2]))
    errors = np.asarray(errors)
    np.testing.assert_allclose(errors.mean(axis=0), 0.0, atol=4 * sigma / math.sqrt(n))
    np.testing.assert_allclose(errors.std(axis=0), sigma, rtol=0.1)


def test_break_track_and_validation():
    detector = Detector((Target(0, (5.0, 0.0, 0.0)),), DetectionModel(SWATH))
    assert detector.update(0.0, (0.0, 0.0, 0.0)) == []
    detector.break_track()
    assert detector.update(1.0, (10.0, 0.0, 0.0)) == []  # no segment across the gap
    with pytest.raises(ValueError):
        DetectionModel(SWATH, probability=1.5)
    with pytest.raises(ValueError):
        Detector((Target(1, (0, 0, 0)), Target(1, (1, 1, 0))), DetectionModel(SWATH))
