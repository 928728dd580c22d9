"""PID of the autopilot core: terms, derivative on measurement and its filter, anti-windup."""

import math

import pytest

from autopilot.core.pid import Pid, PidGains

DT_S = 0.1


def test_proportional_term_is_kp_times_error():
    pid = Pid(PidGains(kp=30.0))  # thesis table 4.4: P = 30 N/m
    assert pid.update(error=0.8, measured=0.0, dt_s=DT_S) == pytest.approx(24.0, abs=1e-12)


def test_integral_is_forward_euler_sum_of_ki_error_dt():
    """Constant error e for n periods: integrator = ki e n dt (forward Euler), and the output of
    period k uses the integrator of the k-1 periods before it."""
    pid = Pid(PidGains(kp=0.0, ki=2.0))
    outputs = [pid.update(error=0.5, measured=0.0, dt_s=DT_S) for _ in range(50)]
    assert pid.integral == pytest.approx(2.0 * 0.5 * 50 * DT_S, abs=1e-9)
    assert outputs[-1] == pytest.approx(2.0 * 0.5 * 49 * DT_S, abs=1e-9)


def test_no_derivative_kick_on_a_reference_step():
    """Derivative on measurement: a step of the error with a still measurement adds nothing."""
    pid = Pid(PidGains(kp=1.0, kd=100.0))
    pid.update(error=0.0, measured=2.0, dt_s=DT_S)
    assert pid.update(error=1.0, measured=2.0, dt_s=DT_S) == pytest.approx(1.0, abs=1e-12)


def test_derivative_of_a_measurement_ramp_is_minus_kd_times_slope():
    pid = Pid(PidGains(kp=0.0, kd=4.0))
    slope = 0.3  # m/s
    for k in range(5):
        output = pid.update(error=0.0, measured=slope * k * DT_S, dt_s=DT_S)
    assert output == pytest.approx(-4.0 * slope, abs=1e-9)


def test_measured_and_reference_rates_enter_as_kd_times_their_difference():
    pid = Pid(PidGains(kp=0.0, kd=20.0))
    output = pid.update(error=0.0, measured=5.0, dt_s=DT_S, measured_rate=0.25, reference_rate=0.1)
    assert output == pytest.approx(20.0 * (0.1 - 0.25), abs=1e-12)


def test_derivative_filter_reaches_63_percent_of_a_rate_step_after_one_time_constant():
    """First-order filter, exact discretization: after t = T_f the filtered rate is 1 - 1/e of a
    rate step (to rounding)."""
    time_constant_s = 0.5
    pid = Pid(PidGains(kp=0.0, kd=1.0, derivative_filter_time_constant_s=time_constant_s))
    pid.update(error=0.0, measured=0.0, dt_s=DT_S, measured_rate=0.0)
    for _ in range(round(time_constant_s / DT_S)):
        output = pid.update(error=0.0, measured=0.0, dt_s=DT_S, measured_rate=1.0)
    assert -output == pytest.approx(1.0 - math.exp(-1.0), abs=1e-12)


def test_heading_differences_wrap_across_plus_minus_pi():
    """A heading going from 179 deg to -179 deg turns +2 deg, not -358 deg."""
    pid = Pid(PidGains(kp=0.0, kd=1.0), angle=True)
    pid.update(error=0.0, measured=math.radians(179.0), dt_s=DT_S)
    output = pid.update(error=0.0, measured=math.radians(-179.0), dt_s=DT_S)
    assert output == pytest.approx(-math.radians(2.0) / DT_S, abs=1e-9)


def test_output_limits_clamp_the_demand():
    pid = Pid(PidGains(kp=100.0, output_min=-13.0, output_max=22.0))
    assert pid.update(error=1.0, measured=0.0, dt_s=DT_S) == 22.0
    assert pid.update(error=-1.0, measured=0.0, dt_s=DT_S) == -13.0


def test_conditional_integration_stops_the_integrator_while_saturated():
    """With the output at its limit the integrator does not move towards the limit, so when the
    error reverses the output leaves saturation at once (no windup to unwind)."""
    gains = PidGains(kp=10.0, ki=5.0, output_min=-20.0, output_max=20.0)
    pid = Pid(gains)
    for _ in range(200):
        assert pid.update(error=5.0, measured=0.0, dt_s=DT_S) == 20.0  # kp e = 50 N > 20 N
    assert pid.integral == 0.0
    assert pid.update(error=-0.5, measured=0.0, dt_s=DT_S) == pytest.approx(-5.0, abs=1e-12)


def test_integrator_never_exceeds_the_output_limits():
    pid = Pid(PidGains(kp=0.0, ki=50.0, output_min=-8.0, output_max=8.0))
    for _ in range(1000):
        pid.update(error=3.0, measured=0.0, dt_s=DT_S)
        assert abs(pid.integral) <= 8.0
    assert pid.integral == pytest.approx(8.0, abs=1e-12)


def test_actuator_saturation_reported_back_undoes_the_integration_step():
    """The allocation delivers 1 N of a larger demand: the integrator must not grow."""
    pid = Pid(PidGains(kp=2.0, ki=1.0))
    for _ in range(100):
        pid.update(error=1.0, measured=0.0, dt_s=DT_S)
        pid.track_applied(1.0)
    assert pid.integral == 0.0
    pid.update(error=1.0, measured=0.0, dt_s=DT_S)
    pid.track_applied(2.0)  # delivered in full: integration stays
    assert pid.integral == pytest.approx(DT_S, abs=1e-12)


def test_reset_clears_integrator_and_derivative_memory():
    pid = Pid(PidGains(kp=1.0, ki=1.0, kd=1.0))
    for k in range(10):
        pid.update(error=1.0, measured=float(k), dt_s=DT_S)
    pid.reset()
    assert pid.integral == 0.0
    assert pid.update(error=1.0, measured=50.0, dt_s=DT_S) == pytest.approx(1.0, abs=1e-12)


def test_invalid_limits_are_rejected():
    with pytest.raises(ValueError):
        PidGains(kp=1.0, output_min=5.0, output_max=5.0)
