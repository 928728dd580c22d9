"""Step-response metrics (auvsim.step_response) against signals whose metrics are known in
closed form. Sampling at 1 ms; crossings are interpolated, so the tolerances are a few samples'
worth of interpolation error unless stated otherwise."""

import math

import numpy as np
import pytest

from auvsim.step_response import (average_power, energy, overshoot, rise_time, settling_time, step_metrics,
                                  steady_state_error)

DT_S = 0.001


def second_order(t: np.ndarray, zeta: float, omega_n: float) -> np.ndarray:
    """Unit step response of omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2), 0 < zeta < 1."""
    wd = omega_n * math.sqrt(1.0 - zeta * zeta)
    phi = math.acos(zeta)
    return 1.0 - np.exp(-zeta * omega_n * t) * np.sin(wd * t + phi) / math.sqrt(1.0 - zeta * zeta)


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.5, 0.7])
def test_second_order_overshoot_is_exp_of_minus_zeta_pi_over_sqrt(zeta):
    """M_p = exp(-zeta pi / sqrt(1 - zeta^2)) at t_p = pi / omega_d; sampled at 1 ms, so the
    sampled peak is within (omega_d dt)^2 / 2 * M_p-ish of it: 1e-5 absolute."""
    omega_n = 2.0
    t = np.arange(0.0, 30.0, DT_S)
    y = second_order(t, zeta, omega_n)
    expected = math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))
    assert overshoot(t, y, target=1.0) == pytest.approx(expected, abs=1e-5)


def test_overshoot_is_a_fraction_of_the_step_for_any_start_and_sign():
    """Same shape scaled to a step from 3 m down to 1 m: same fraction."""
    zeta, omega_n = 0.4, 1.0
    t = np.arange(0.0, 40.0, DT_S)
    y = 3.0 - 2.0 * second_order(t, zeta, omega_n)
    expected = math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))
    assert overshoot(t, y, target=1.0) == pytest.approx(expected, abs=1e-5)


def test_first_order_has_no_overshoot_and_known_rise_and_settling_times():
    """y = A (1 - exp(-t/T)): rise 10-90 % = T ln 9, settling into 5 % = T ln 20, into an
    absolute band b = T ln(A / b); the step may be shifted in time (t starts at t0)."""
    tc, amplitude, t0 = 2.0, 0.8, 5.0
    t = t0 + np.arange(0.0, 40.0, DT_S)
    y = amplitude * (1.0 - np.exp(-(t - t0) / tc))
    assert overshoot(t, y, target=amplitude) == 0.0
    assert rise_time(t, y, target=amplitude) == pytest.approx(tc * math.log(9.0), abs=1e-6)
    assert settling_time(t, y, target=amplitude) == pytest.approx(tc * math.log(20.0), abs=1e-6)
    assert settling_time(t, y, target=amplitude, band_abs=0.1) == pytest.approx(tc * math.log(8.0), abs=1e-6)


def test_settling_time_is_the_last_entry_into_the_band():
    """Second order, zeta = 0.2: the envelope bound t_s ~ ln(1/(0.05 sqrt(1-zeta^2)))/(zeta omega_n)
    is an upper bound of the true 5 % settling time, and the true one is where |y - 1| crosses
    0.05 for the last time, found here by brute force on a 10x finer grid (tolerance 1 ms)."""
    zeta, omega_n = 0.2, 1.5
    t = np.arange(0.0, 40.0, DT_S)
    y = second_order(t, zeta, omega_n)
    fine_t = np.arange(0.0, 40.0, DT_S / 10)
    fine_y = second_order(fine_t, zeta, omega_n)
    last_outside = fine_t[np.nonzero(np.abs(fine_y - 1.0) > 0.05)[0][-1]]
    ts = settling_time(t, y, target=1.0)
    assert ts == pytest.approx(last_outside, abs=DT_S)
    assert ts <= math.log(1.0 / (0.05 * math.sqrt(1.0 - zeta * zeta))) / (zeta * omega_n)
    assert np.all(np.abs(y[t > ts + DT_S] - 1.0) <= 0.05)


def test_not_settled_and_not_risen_are_nan():
    t = np.arange(0.0, 10.0, DT_S)
    y = 0.5 * (1.0 - np.exp(-t))  # reaches only half the unit step
    assert math.isnan(settling_time(t, y, target=1.0))
    assert math.isnan(rise_time(t, y, target=1.0))
    metrics = step_metrics(t, y, target=1.0)
    assert metrics["settling_time_s"] is None and metrics["rise_time_s"] is None


def test_a_signal_that_enters_the_band_just_before_the_end_is_not_reported_settled():
    """A first-order rise with T = 2 s enters the 5 % band at 2 ln 20 = 5.99 s: in a 7 s record
    that is 1 s before the end, less than the 5 s steady-state window, so step_metrics does not
    call it settled (it may be swinging through the band); in a 12 s record it does, at 5.99 s."""
    for duration_s, settled in ((7.0, None), (12.0, 2.0 * math.log(20.0))):
        t = np.arange(0.0, duration_s + DT_S / 2, DT_S)
        y = 1.0 - np.exp(-t / 2.0)
        ts = step_metrics(t, y, target=1.0)["settling_time_s"]
        assert ts is None if settled is None else ts == pytest.approx(settled, abs=DT_S)


def test_always_inside_the_band_settles_at_once():
    t = np.arange(0.0, 1.0, DT_S)
    assert settling_time(t, np.full_like(t, 1.0), target=1.0, start=0.0) == 0.0


def test_steady_state_error_is_the_mean_error_of_the_last_window():
    """y = 0.84 + 0.05 sin(2 pi t) (a P-controller's shortfall with a limit cycle): over whole
    periods the mean error is exactly 1 - 0.84."""
    t = np.arange(0.0, 30.0 + DT_S / 2, DT_S)
    y = 0.84 + 0.05 * np.sin(2.0 * math.pi * t)
    assert steady_state_error(t, y, target=1.0, window_s=5.0) == pytest.approx(0.16, abs=1e-4)


def test_energy_and_average_power_of_thruster_telemetry():
    """Two thrusters: constant 10 W and a ramp 0 -> 20 W over 10 s: 100 J + 100 J (the
    trapezoidal rule is exact for piecewise-linear power), average 20 W."""
    t = np.linspace(0.0, 10.0, 1001)
    power = np.column_stack([np.full_like(t, 10.0), 2.0 * t])
    assert energy(t, power) == pytest.approx(200.0, rel=1e-12)
    assert average_power(t, power) == pytest.approx(20.0, rel=1e-12)
    assert energy(t, power[:, 1]) == pytest.approx(100.0, rel=1e-12)


def test_bad_input_is_rejected():
    t = np.arange(0.0, 1.0, DT_S)
    with pytest.raises(ValueError):
        overshoot(t, np.zeros_like(t), target=0.0)  # no step
    with pytest.raises(ValueError):
        overshoot(t[::-1], t, target=1.0)  # time not increasing
    with pytest.raises(ValueError):
        settling_time(t, t, target=1.0, band_abs=0.0)
