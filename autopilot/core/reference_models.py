"""Reference models that turn a setpoint into a smooth reference and its rate.

Second order (thesis eq. 3.1): x'' = omega_n^2 (r - x) - 2 zeta omega_n x', discretized exactly
(zero-order hold on the target); with rate or acceleration limits it advances in substeps of at
most 0.02 / omega_n, each exact while within the limits and at the limiting acceleration or
rate otherwise. First order (eqs. 6.1-6.3): x' = (r - x) / T, exact. Step: x = r. With
`angle=True` the value is a heading in (-pi, pi] and the target is approached along the
shortest turn.

A target that moves at a known rate r' (the point a tracked line's reference runs along) is fed
forward: x'' = omega_n^2 (r - x) + 2 zeta omega_n (r' - x'), x' = (r - x) / T + r', and the step
takes the rate r'. The error x - r then obeys the same equations as for a fixed target, so the
reference follows a steadily moving target without lag (without feed-forward a second-order
model lags a ramp by 2 zeta r' / omega_n, a first-order one by r' T, and a step's zero rate
makes the D term brake against the motion). Discretized exactly for a target moving linearly
over the period, ending at `target`.
"""

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from auvbus.angles import wrap_angle


# A value made every control period: a plain class, not a dataclass, so that mypyc compiles its
# __init__ (autopilot/core/__init__.py).
class ReferenceState:
    value: float  # reference [m, m/s or rad]
    rate: float  # its time derivative [m/s, m/s^2 or rad/s]

    def __init__(self, value: float, rate: float) -> None:
        self.value = value
        self.rate = rate


class ReferenceModel:
    """Base: holds the state; subclasses advance it in `_advance`."""

    def __init__(self, angle: bool = False) -> None:
        self.angle = angle
        self.state = ReferenceState(0.0, 0.0)

    def reset(self, value: float, rate: float = 0.0) -> ReferenceState:
        """Start from a value and rate (e.g. the measured ones when a DOF engages)."""
        self.state = ReferenceState(wrap_angle(value) if self.angle else value, rate)
        return self.state

    def step(self, target: float, dt_s: float, target_rate: float = 0.0) -> ReferenceState:
        """Advance one period towards `target` (where it is at the end of the period; it moved
        at `target_rate` [unit/s] over it); dt_s = 0 (or less) keeps the value of the smooth
        models (a step jumps at once)."""
        if self.angle:
            target = self.state.value + wrap_angle(target - self.state.value)
        value, rate = self._advance(target, target_rate, max(dt_s, 0.0))
        self.state = ReferenceState(wrap_angle(value) if self.angle else value, rate)
        return self.state

    def _advance(self, target: float, target_rate: float, dt_s: float) -> tuple[float, float]:
        raise NotImplementedError


class StepReference(ReferenceModel):
    """The reference is the target itself, with the target's rate."""

    def _advance(self, target: float, target_rate: float, dt_s: float) -> tuple[float, float]:
        return target, target_rate


class FirstOrderReference(ReferenceModel):
    """1 / (T s + 1), thesis eqs. 6.1-6.3 (T = 10, 20, 30 s)."""

    def __init__(self, time_constant_s: float, angle: bool = False) -> None:
        if not time_constant_s > 0.0:
            raise ValueError("time_constant_s must be > 0")
        super().__init__(angle)
        self.time_constant_s = time_constant_s

    def _advance(self, target: float, target_rate: float, dt_s: float) -> tuple[float, float]:
        start_target = target - target_rate * dt_s
        value = target + (self.state.value - start_target) * math.exp(-dt_s / self.time_constant_s)
        return value, (target - value) / self.time_constant_s + target_rate


def _expm_2x2(a: np.ndarray) -> np.ndarray:
    """exp(a) of a real 2x2 matrix in closed form (Cayley-Hamilton)."""
    half_trace = 0.5 * (a[0, 0] + a[1, 1])
    shifted = a - half_trace * np.eye(2)
    discriminant = -np.linalg.det(shifted)  # eigenvalues of `shifted` are +-sqrt(discriminant)
    if discriminant > 0.0:
        d = math.sqrt(discriminant)
        c, s = math.cosh(d), math.sinh(d) / d
    elif discriminant < 0.0:
        d = math.sqrt(-discriminant)
        c, s = math.cos(d), math.sin(d) / d
    else:
        c, s = 1.0, 1.0
    return math.exp(half_trace) * (c * np.eye(2) + s * shifted)


class SecondOrderReference(ReferenceModel):
    """omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2), thesis eq. 3.1, with optional limits on
    the rate [unit/s] and the acceleration [unit/s^2]."""

    _MAX_SUBSTEP_RAD = 0.02  # omega_n * substep length when limits are set

    def __init__(
        self,
        omega_n_rad_s: float,
        zeta: float,
        max_rate: float = math.inf,
        max_acceleration: float = math.inf,
        angle: bool = False,
    ) -> None:
        if not omega_n_rad_s > 0.0 or not zeta > 0.0:
            raise ValueError("omega_n_rad_s and zeta must be > 0")
        if not max_rate > 0.0 or not max_acceleration > 0.0:
            raise ValueError("max_rate and max_acceleration must be > 0")
        super().__init__(angle)
        self.omega_n_rad_s = omega_n_rad_s
        self.zeta = zeta
        self.max_rate = max_rate
        self.max_acceleration = max_acceleration
        self._system = np.array(
            [[0.0, 1.0], [-omega_n_rad_s**2, -2.0 * zeta * omega_n_rad_s]]
        )
        self._transition_dt_s = math.nan
        self._transition = np.eye(2)

    def _advance(self, target: float, target_rate: float, dt_s: float) -> tuple[float, float]:
        """In the frame of the (moving) target the model is the fixed-target one: (x - r, x' - r');
        with limits, substeps as in the module docstring."""
        start_target = target - target_rate * dt_s
        if math.isinf(self.max_rate) and math.isinf(self.max_acceleration):
            offset, offset_rate = self._relative(self.state.value - start_target, self.state.rate - target_rate, dt_s)
            return target + offset, target_rate + offset_rate
        w, z = self.omega_n_rad_s, self.zeta
        substeps = max(1, math.ceil(dt_s * w / self._MAX_SUBSTEP_RAD))
        h = dt_s / substeps
        value, rate = self.state.value, min(max(self.state.rate, -self.max_rate), self.max_rate)
        for k in range(substeps):
            r_start = start_target + target_rate * h * k
            offset, offset_rate = self._relative(value - r_start, rate - target_rate, h)
            exact_value, exact_rate = r_start + target_rate * h + offset, target_rate + offset_rate
            if abs(exact_rate) <= self.max_rate and abs(exact_rate - rate) <= self.max_acceleration * h:
                value, rate = exact_value, exact_rate
                continue
            acceleration = w * w * (r_start - value) + 2.0 * z * w * (target_rate - rate)
            acceleration = min(max(acceleration, -self.max_acceleration), self.max_acceleration)
            new_rate = min(max(rate + h * acceleration, -self.max_rate), self.max_rate)
            value += 0.5 * h * (rate + new_rate)
            rate = new_rate
        return value, rate

    def _relative(self, offset: float, offset_rate: float, dt_s: float) -> tuple[float, float]:
        """The unlimited model over dt_s in the target's frame: (x - r, x' - r') after dt_s."""
        if dt_s != self._transition_dt_s:
            self._transition = _expm_2x2(self._system * dt_s)
            self._transition_dt_s = dt_s
        after = self._transition @ np.array([offset, offset_rate])
        return float(after[0]), float(after[1])


@dataclass(frozen=True)
class ReferenceModelSpec:
    """Which reference model a DOF uses, with its parameters (as a scenario file gives them)."""

    kind: Literal["second_order", "first_order", "step"] = "second_order"
    omega_n_rad_s: float = 0.5  # second order: natural frequency
    zeta: float = 1.0  # second order: damping ratio [-]
    max_rate: float = math.inf  # second order: rate limit [m/s, m/s^2 or rad/s]
    max_acceleration: float = math.inf  # second order: limit [m/s^2, m/s^3 or rad/s^2]
    time_constant_s: float = 10.0  # first order: T

    def build(self, angle: bool = False) -> ReferenceModel:
        """A fresh model of this kind; `angle=True` for headings."""
        if self.kind == "second_order":
            return SecondOrderReference(
                self.omega_n_rad_s, self.zeta, self.max_rate, self.max_acceleration, angle
            )
        if self.kind == "first_order":
            return FirstOrderReference(self.time_constant_s, angle)
        if self.kind == "step":
            return StepReference(angle)
        raise ValueError(f"unknown reference model kind {self.kind!r}")
