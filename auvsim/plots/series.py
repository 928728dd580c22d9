"""What the time series of summary.png draw, as pure functions (no matplotlib): the vertical range
of a panel, angles without wrap jumps, mission-phase bands, curves that coincide.

A panel whose curves move by less than a floor is noise or rounding, not motion: it is drawn on a
fixed range of FLOOR_RANGE_MULTIPLE floors around its mean, so 1e-16 m of North is a flat line
at 0 on a range of +-0.5 m (with a 0.1 m position sensor), not a full-height curve. The floor is
the sensor's resolution where the scenario gives one, else DEFAULT_FLOORS for the unit."""
from __future__ import annotations

from typing import Iterable, Optional

import numpy as np

# Smallest motion worth a panel's full height, per unit, when the scenario gives no sensor
# resolution for the quantity: 1 mm, 0.01 deg, 1 mm/s, 0.01 deg/s, 0.01 N, 0.01 W.
DEFAULT_FLOORS = {"m": 1e-3, "deg": 0.01, "m/s": 1e-3, "deg/s": 0.01, "N": 0.01, "W": 0.01, "-": 1e-3}
FLOOR_RANGE_MULTIPLE = 5.0  # a quiet panel spans +-5 floors about its mean


def floor_for(unit: str, resolution: Optional[float] = None) -> float:
    """The sensor resolution if it is given and positive, else the unit's default floor."""
    if resolution is not None and np.isfinite(resolution) and resolution > 0.0:
        return float(resolution)
    return DEFAULT_FLOORS[unit]


def honest_limits(curves: Iterable[np.ndarray], floor: float) -> Optional[tuple[float, float]]:
    """(low, high) for a panel whose curves together span less than `floor`: +-
    FLOOR_RANGE_MULTIPLE floors about the mean of their finite values. None when they move by
    `floor` or more (the panel is scaled to its data) or hold no finite value."""
    values = [np.asarray(c, dtype=float).ravel() for c in curves]
    values = [v[np.isfinite(v)] for v in values]
    finite = np.concatenate(values) if values else np.zeros(0)
    if finite.size == 0:
        return None
    if float(finite.max() - finite.min()) >= floor:
        return None
    centre = float(finite.mean())
    half = FLOOR_RANGE_MULTIPLE * floor
    return centre - half, centre + half


def unwrapped_deg(angle_rad: np.ndarray) -> np.ndarray:
    """An angle without its +-180 deg jumps (gaps, NaN, kept) [deg]."""
    angle_rad = np.asarray(angle_rad, dtype=float)
    out = np.full(angle_rad.shape, np.nan)
    ok = np.isfinite(angle_rad)
    out[ok] = np.degrees(np.unwrap(angle_rad[ok]))
    return out


def beside(t_ref: np.ndarray, ref_deg: np.ndarray, t: np.ndarray, deg: np.ndarray) -> np.ndarray:
    """Angles `deg` moved by whole turns to within 180 deg of the (unwrapped) `ref_deg` at the same
    times: a heading and its reference then plot side by side, not a turn apart [deg]."""
    ref_deg = np.asarray(ref_deg, dtype=float)
    ok = np.isfinite(ref_deg)
    if not ok.any():
        return deg
    near = np.interp(t, np.asarray(t_ref)[ok], ref_deg[ok])
    return near + (np.asarray(deg, dtype=float) - near + 180.0) % 360.0 - 180.0


def wrapped_difference_deg(a_deg: np.ndarray, b_deg: np.ndarray) -> np.ndarray:
    """a - b as the shortest turn, in [-180, 180) [deg]: -180 and +180 differ by 0."""
    return (np.asarray(a_deg, dtype=float) - np.asarray(b_deg, dtype=float) + 180.0) % 360.0 - 180.0


def phase_runs(t_s: np.ndarray, phase: np.ndarray) -> list[tuple[float, float, int]]:
    """(start, end, phase) of each stretch of equal phase, in time order: a stretch ends where the
    next begins (the last at the last time)."""
    t_s, phase = np.asarray(t_s, dtype=float), np.asarray(phase)
    if t_s.size == 0:
        return []
    starts = np.concatenate([[0], np.flatnonzero(phase[1:] != phase[:-1]) + 1])
    ends = np.concatenate([starts[1:], [t_s.size - 1]])
    return [(float(t_s[a]), float(t_s[b]), int(phase[a])) for a, b in zip(starts, ends)]


VISIBLE_BAND_FRACTION = 0.005  # a phase band narrower than this part of the time axis (~2 px) is not named


def visible_phases(runs: list[tuple[float, float, int]]) -> list[int]:
    """The phases of `runs` (phase_runs) that last VISIBLE_BAND_FRACTION of the time span or more in
    all, in the order they first came: the phase legend names only bands one can see (not the one
    IDLE tick at the start, nor the DONE tick at the end)."""
    if not runs:
        return []
    span = max(runs[-1][1] - runs[0][0], 1e-9)
    total: dict[int, float] = {}
    for t0, t1, phase in runs:
        total[phase] = total.get(phase, 0.0) + (t1 - t0)
    return [p for p, d in total.items() if d >= VISIBLE_BAND_FRACTION * span]


def coinciding(curves: dict[str, np.ndarray], tolerance: float) -> dict[str, str]:
    """{name: earlier name} for each curve within `tolerance` of an earlier one (in the dict's
    order) at every sample: the later is drawn over it, and says so in its legend."""
    out: dict[str, str] = {}
    names = list(curves)
    for j, name in enumerate(names):
        b = np.asarray(curves[name], dtype=float)
        for earlier in names[:j]:
            a = np.asarray(curves[earlier], dtype=float)
            if a.shape == b.shape and np.all(np.abs(a - b) <= tolerance):
                out[name] = out.get(earlier, earlier)
                break
    return out


def on_truth(t_s: np.ndarray, truth: np.ndarray, tn_s: np.ndarray, measured: np.ndarray, tolerance: float) -> bool:
    """Whether the measured curve lies on the truth within `tolerance` wherever it has a value
    (the truth interpolated at its times): perfect sensors without delay, whose curve the truth
    would hide. False without a measured value inside the truth's time span."""
    t_s, truth = np.asarray(t_s, dtype=float), np.asarray(truth, dtype=float)
    tn_s, measured = np.asarray(tn_s, dtype=float), np.asarray(measured, dtype=float)
    if t_s.size < 2 or tn_s.size == 0:
        return False
    ok = np.isfinite(measured) & (tn_s >= t_s[0]) & (tn_s <= t_s[-1])
    good = np.isfinite(truth)
    if not ok.any() or good.sum() < 2:
        return False
    return bool(np.all(np.abs(np.interp(tn_s[ok], t_s[good], truth[good]) - measured[ok]) <= tolerance))


def on_track(track_ne: np.ndarray, other_ne: np.ndarray, tolerance_m: float) -> bool:
    """Whether every finite point of `other_ne` lies within `tolerance_m` of the track's polyline
    (its segments between consecutive finite points): a navigation track the true track's line
    would hide."""
    track = np.asarray(track_ne, dtype=float).reshape(-1, 2)
    other = np.asarray(other_ne, dtype=float).reshape(-1, 2)
    track = track[np.isfinite(track).all(axis=1)]
    other = other[np.isfinite(other).all(axis=1)]
    if not len(track) or not len(other):
        return False
    if len(track) == 1:
        return bool(np.all(np.hypot(*(other - track[0]).T) <= tolerance_m))
    from scipy.spatial import cKDTree
    _, nearest = cKDTree(track).query(other)
    best = np.full(len(other), np.inf)
    for first in (nearest - 1, nearest):  # the segments on either side of the nearest vertex
        first = np.clip(first, 0, len(track) - 2)
        a, b = track[first], track[first + 1]
        ab = b - a
        length2 = np.einsum("ij,ij->i", ab, ab)
        u = np.where(length2 > 0, np.einsum("ij,ij->i", other - a, ab) / np.where(length2 > 0, length2, 1.0), 0.0)
        foot = a + np.clip(u, 0.0, 1.0)[:, None] * ab
        best = np.minimum(best, np.hypot(*(other - foot).T))
    return bool(np.all(best <= tolerance_m))


def status_reference_ned(status: list):
    """(time, north, east) of the autopilot's horizontal reference while surge or sway was
    enabled: its surge/sway references are on the level axes of the heading it measured (the
    yaw DOF's measured value), and for a DOF it does not control the reference is the measurement."""
    if not status or not {"surge", "sway", "yaw"} <= set(status[-1].dof_names):
        return None
    names = list(status[-1].dof_names)
    i_surge, i_sway, i_yaw = names.index("surge"), names.index("sway"), names.index("yaw")
    rows = [(m.utime * 1e-6, m.reference[i_surge], m.reference[i_sway], m.measured[i_yaw])
            if m.enabled[i_surge] or m.enabled[i_sway] else (m.utime * 1e-6, np.nan, np.nan, 0.0) for m in status]
    t, forward, starboard, heading = (np.array(c) for c in zip(*rows))
    if not np.isfinite(forward).any():
        return None
    c, s = np.cos(heading), np.sin(heading)
    return t, c * forward - s * starboard, s * forward + c * starboard
