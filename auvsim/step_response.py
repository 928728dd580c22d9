"""Step-response metrics of a sampled signal against its final reference, and power/energy of
thruster telemetry (pure numpy; used by metrics.json and the scenario tests).

A step goes from `start` (the signal's first value unless given) to `target` (the final
reference). Every time is measured from `t[0]`, the instant of the step, and crossings are
interpolated linearly between samples. Definitions (Ogata, Modern Control Engineering, sec. 5-3):
- overshoot: largest excursion beyond the target in the direction of the step, as a fraction of
  |target - start| (0 when the signal never passes the target);
- rise time: from the first 10 % crossing to the first 90 % crossing of the step;
- settling time: from t[0] to the moment the signal enters the band |y - target| <= band for the
  last time (it stays inside until the end of the record); the band is `band_fraction` of the
  step (default 5 %) or `band_abs` in the signal's unit;
- steady-state error: mean of (target - y) over the last `window_s` seconds.
A quantity that the record does not show (never rose, never settled) is NaN. In `step_metrics`
a signal that entered the band for good less than `window_s` before the end of the record has
not been seen settled (it may be swinging through the band): its settling time is None too.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

DEFAULT_BAND_FRACTION = 0.05  # 5 % settling band
DEFAULT_WINDOW_S = 5.0        # steady-state window: the last 5 s of the record


def _arrays(t, y) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape[:1] or t.size < 2:
        raise ValueError("t must be 1-D with at least 2 samples and y must have one row per sample")
    if np.any(np.diff(t) <= 0.0):
        raise ValueError("t must increase strictly")
    return t, y


def _step(y: np.ndarray, target: float, start: Optional[float]) -> tuple[float, float]:
    start = float(y[0]) if start is None else float(start)
    step = float(target) - start
    if step == 0.0:
        raise ValueError("the step is zero: target equals start")
    return start, step


def _first_crossing(t: np.ndarray, progress: np.ndarray, level: float) -> float:
    """First time at which `progress` (0 at the start, 1 at the target) reaches `level`."""
    above = np.nonzero(progress >= level)[0]
    if above.size == 0:
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(t[0])
    p0, p1 = progress[i - 1], progress[i]
    return float(t[i - 1] + (level - p0) / (p1 - p0) * (t[i] - t[i - 1]))


def overshoot(t, y, target: float, start: Optional[float] = None) -> float:
    """Peak excursion beyond the target, as a fraction of the step [-] (>= 0)."""
    t, y = _arrays(t, y)
    start, step = _step(y, target, start)
    progress = (y - start) / step
    return float(max(0.0, progress.max() - 1.0))


def rise_time(t, y, target: float, start: Optional[float] = None, low: float = 0.1, high: float = 0.9) -> float:
    """Time from the first `low` to the first `high` crossing of the step [s]; NaN if not reached."""
    if not 0.0 <= low < high <= 1.0:
        raise ValueError("need 0 <= low < high <= 1")
    t, y = _arrays(t, y)
    start, step = _step(y, target, start)
    progress = (y - start) / step
    return _first_crossing(t, progress, high) - _first_crossing(t, progress, low)


def settling_band(target: float, start: float, band_fraction: float = DEFAULT_BAND_FRACTION,
                  band_abs: Optional[float] = None) -> float:
    """Half-width of the settling band in the signal's unit."""
    band = abs(target - start) * band_fraction if band_abs is None else band_abs
    if not band > 0.0:
        raise ValueError("the settling band must be > 0")
    return float(band)


def settling_time(t, y, target: float, start: Optional[float] = None,
                  band_fraction: float = DEFAULT_BAND_FRACTION, band_abs: Optional[float] = None) -> float:
    """Time from t[0] until the signal enters the band around the target for good [s]; NaN if
    the last sample is outside the band, 0 if no sample ever is."""
    t, y = _arrays(t, y)
    start, _ = _step(y, target, start)
    band = settling_band(target, start, band_fraction, band_abs)
    distance = np.abs(y - target)
    outside = np.nonzero(distance > band)[0]
    if outside.size == 0:
        return 0.0
    i = int(outside[-1])
    if i == t.size - 1:
        return math.nan
    d0, d1 = distance[i], distance[i + 1]
    return float(t[i] + (d0 - band) / (d0 - d1) * (t[i + 1] - t[i]) - t[0])


def steady_state_error(t, y, target: float, window_s: float = DEFAULT_WINDOW_S) -> float:
    """Mean of (target - y) over the samples of the last window_s seconds [signal unit]."""
    t, y = _arrays(t, y)
    if not window_s > 0.0:
        raise ValueError("window_s must be > 0")
    last = t >= t[-1] - window_s
    return float(np.mean(target - y[last]))


def energy(t, power) -> float:
    """Electrical energy [J]: trapezoidal integral of power [W] over t [s]; power may be one
    column per thruster (summed)."""
    t, p = _arrays(t, power)
    total = p.sum(axis=1) if p.ndim == 2 else p
    return float(np.sum(0.5 * (total[1:] + total[:-1]) * np.diff(t)))


def average_power(t, power) -> float:
    """Time-averaged electrical power [W] over the record: energy / duration."""
    t, _ = _arrays(t, power)
    return energy(t, power) / float(t[-1] - t[0])


def step_metrics(t, y, target: float, start: Optional[float] = None,
                 band_fraction: float = DEFAULT_BAND_FRACTION, band_abs: Optional[float] = None,
                 window_s: float = DEFAULT_WINDOW_S) -> dict:
    """All step-response metrics of one signal as a JSON-ready dict (NaN -> None)."""
    t, y = _arrays(t, y)
    start, _ = _step(y, target, start)

    def clean(x: float) -> Optional[float]:
        return None if math.isnan(x) else float(x)

    settled = settling_time(t, y, target, start, band_fraction, band_abs)
    if float(t[-1] - t[0]) - settled < window_s:  # in the band for less than the steady-state window
        settled = math.nan

    return {
        "start": start,
        "target": float(target),
        "overshoot": overshoot(t, y, target, start),
        "rise_time_s": clean(rise_time(t, y, target, start)),
        "settling_time_s": clean(settled),
        "settling_band": settling_band(target, start, band_fraction, band_abs),
        "steady_state_error": steady_state_error(t, y, target, window_s),
        "steady_state_window_s": float(window_s),
    }
