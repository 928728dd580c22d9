"""Hidden targets found during the survey by a simulated swath sensor.

A pass over a target is the track crossing abeam of it (the foot of the target on a track
segment lies within the segment, start included, end excluded) at a cross-track distance of at
most swath_width / 2. Each pass detects a not-yet-detected target with probability p; the
reported position is the true one plus optional Gaussian noise in north and east. The draws of
a pass come from a numpy Generator seeded with (seed, target id, pass number), so results do
not depend on the navigation rate, the order of the targets or how the track is chunked.
The track is the planner's measured navigation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .geometry import EPS_M, Vector3, as_vector3


@dataclass(frozen=True)
class Target:
    """A point on the seabed the survey may find."""

    target_id: int  # >= 0
    position_ned_m: Vector3

    def __post_init__(self) -> None:
        if int(self.target_id) < 0:
            raise ValueError(f"target_id must be >= 0, got {self.target_id}")
        object.__setattr__(self, "position_ned_m", as_vector3(self.position_ned_m))


@dataclass(frozen=True)
class DetectionModel:
    swath_width_m: float  # full width of the sensor's swath, centred on the track
    probability: float = 1.0  # detection probability per pass
    position_noise_std_m: float = 0.0  # std of the reported north and east [m]
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.swath_width_m > 0.0:
            raise ValueError(f"swath_width_m must be > 0, got {self.swath_width_m}")
        if not 0.0 <= self.probability <= 1.0:
            raise ValueError(f"probability must be in [0, 1], got {self.probability}")
        if not self.position_noise_std_m >= 0.0:
            raise ValueError("position_noise_std_m must be >= 0")


@dataclass(frozen=True)
class Detection:
    target_id: int
    time_s: float  # when the pass happened [s]
    position_ned_m: Vector3  # reported (noisy) position
    true_position_ned_m: Vector3
    pass_number: int  # 0 for the first pass over the target


@dataclass
class Detector:
    """Incremental detector: feed it the track, get detections as they happen."""

    targets: tuple[Target, ...]
    model: DetectionModel
    passes: dict[int, int] = field(default_factory=dict)  # target id -> passes so far
    detected: dict[int, Detection] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.targets = tuple(self.targets)
        ids = [t.target_id for t in self.targets]
        if len(set(ids)) != len(ids):
            raise ValueError("target ids must be unique")
        self._xy = np.array([t.position_ned_m[:2] for t in self.targets], dtype=float
                            ).reshape(-1, 2)
        self._previous: np.ndarray | None = None

    def break_track(self) -> None:
        """Forget the last position (the sensor was off); the next one starts a new track."""
        self._previous = None

    def update(self, time_s: float, position_ned_m) -> list[Detection]:
        """The next track position; returns the targets detected on the segment to it."""
        here = np.asarray(position_ned_m, dtype=float)[:2]
        previous, self._previous = self._previous, here
        if previous is None or not self.targets:
            return []
        segment = here - previous
        length = float(np.hypot(*segment))
        if length <= EPS_M:
            return []
        unit = segment / length
        rel = self._xy - previous
        along = rel @ unit
        cross = rel @ np.array([-unit[1], unit[0]])
        hits = np.flatnonzero((along >= 0.0) & (along < length)
                              & (np.abs(cross) <= 0.5 * self.model.swath_width_m + EPS_M))
        found = []
        for k in hits:
            target = self.targets[int(k)]
            if target.target_id in self.detected:
                continue
            number = self.passes.get(target.target_id, 0)
            self.passes[target.target_id] = number + 1
            rng = np.random.default_rng([self.model.seed, target.target_id, number])
            if rng.random() >= self.model.probability:
                continue
            noise = rng.normal(0.0, self.model.position_noise_std_m, 2) \
                if self.model.position_noise_std_m > 0.0 else np.zeros(2)
            true = target.position_ned_m
            reported = (true[0] + float(noise[0]), true[1] + float(noise[1]), true[2])
            detection = Detection(target.target_id, float(time_s), reported, true, number)
            self.detected[target.target_id] = detection
            found.append(detection)
        return found


def detect_along_track(targets, model: DetectionModel, positions_ned_m,
                       times_s=None) -> list[Detection]:
    """All detections along a whole track (positions (P, >=2), times default 0, 1, 2 ...)."""
    detector = Detector(tuple(targets), model)
    positions = np.asarray(positions_ned_m, dtype=float)
    times = np.arange(len(positions), dtype=float) if times_s is None else times_s
    found: list[Detection] = []
    for t, p in zip(times, positions):
        found.extend(detector.update(float(t), p))
    return found


def pass_count(target_ne, positions_ned_m, swath_width_m: float) -> int:
    """Number of passes of a track over a point (the same test as the detector)."""
    detector = Detector((Target(0, (target_ne[0], target_ne[1], 0.0)),),
                        DetectionModel(swath_width_m, probability=0.0))
    for p in np.asarray(positions_ned_m, dtype=float):
        detector.update(0.0, p)
    return detector.passes.get(0, 0)

