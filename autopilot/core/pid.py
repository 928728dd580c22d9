"""PID controller for one DOF (thesis sec. 3.4.2, 4.3.2).

Derivative on measurement: the D term is kd (reference_rate - measured_rate), so a step in the
reference gives no derivative kick, while the rate of a smooth reference model is still fed
forward. The measured rate is a sensor rate when given (DVL velocity, gyro rate), else the
backward difference of the measurement; either passes a first-order low-pass filter.
Anti-windup by conditional integration: the integrator does not move further into a saturation,
whether the PID's own output limits or the actuators (reported through `track_applied`) set it,
and it is clamped to the output limits.
"""

import math
from dataclasses import dataclass

from auvbus.angles import wrap_angle


@dataclass(frozen=True)
class PidGains:
    """Gains and limits of one DOF. Demand units: N (surge, sway, heave) or N m (yaw); error units:
    m (position), m/s (surge speed) or rad (heading)."""

    kp: float  # proportional [N/m | N/(m/s) | N m/rad]
    ki: float = 0.0  # integral [N/(m s) | N/m | N m/(rad s)]
    kd: float = 0.0  # derivative [N s/m | N s^2/m | N m s/rad]
    derivative_filter_time_constant_s: float = 0.0  # low-pass on the measured rate; 0 = none
    output_min: float = -math.inf  # lower demand limit [N | N m]
    output_max: float = math.inf  # upper demand limit [N | N m]

    def __post_init__(self) -> None:
        if not all(math.isfinite(g) for g in (self.kp, self.ki, self.kd)):
            raise ValueError("PID gains must be finite")
        if self.derivative_filter_time_constant_s < 0.0:
            raise ValueError("derivative_filter_time_constant_s must be >= 0")
        if not self.output_min < self.output_max:
            raise ValueError("output_min must be below output_max")


class Pid:
    """PID of one DOF; `angle=True` wraps differences of the measurement (headings)."""

    def __init__(self, gains: PidGains, angle: bool = False) -> None:
        self.gains = gains
        self.angle = angle
        self.reset()

    def reset(self) -> None:
        """Forget the integrator, the filter and the previous measurement."""
        self.integral = 0.0  # integrator state, in output units [N | N m]
        self._filtered_rate: float | None = None
        self._previous_measured: float | None = None
        self._last_increment = 0.0
        self._last_output = 0.0

    def update(
        self,
        error: float,
        measured: float,
        dt_s: float,
        measured_rate: float | None = None,
        reference_rate: float = 0.0,
    ) -> float:
        """One control period: error = reference - measured (wrapped for headings); returns the
        demand [N | N m]. dt_s <= 0 integrates and differentiates nothing."""
        g = self.gains
        rate = self._measured_rate(measured, dt_s, measured_rate)
        proportional = g.kp * error
        derivative = g.kd * (reference_rate - rate)
        unlimited = proportional + self.integral + derivative
        output = min(max(unlimited, g.output_min), g.output_max)

        increment = g.ki * error * dt_s if dt_s > 0.0 else 0.0
        if increment * (unlimited - output) > 0.0:  # would push further into the limit
            increment = 0.0
        before = self.integral
        self.integral = min(max(self.integral + increment, g.output_min), g.output_max)
        self._last_increment = self.integral - before
        self._last_output = output
        return output

    def track_applied(self, applied: float, tolerance: float = 1e-9) -> None:
        """Report what the actuators delivered of the last output [N | N m]; if less, undo the
        last integration step when it pushed towards the undeliverable part."""
        shortfall = self._last_output - applied
        if abs(shortfall) > tolerance * (1.0 + abs(self._last_output)):
            if self._last_increment * shortfall > 0.0:
                self.integral -= self._last_increment
                self._last_increment = 0.0

    def _measured_rate(self, measured: float, dt_s: float, measured_rate: float | None) -> float:
        previous = self._previous_measured
        self._previous_measured = measured
        if measured_rate is None:
            if previous is None or dt_s <= 0.0:
                measured_rate = 0.0 if self._filtered_rate is None else self._filtered_rate
            else:
                change = measured - previous
                measured_rate = (wrap_angle(change) if self.angle else change) / dt_s
        time_constant_s = self.gains.derivative_filter_time_constant_s
        if self._filtered_rate is None or time_constant_s == 0.0:
            self._filtered_rate = measured_rate
        elif dt_s > 0.0:
            alpha = 1.0 - math.exp(-dt_s / time_constant_s)
            self._filtered_rate += alpha * (measured_rate - self._filtered_rate)
        return self._filtered_rate
