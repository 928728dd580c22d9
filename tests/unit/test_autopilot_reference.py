"""Reference models against their closed-form step responses (thesis eq. 3.1, eqs. 6.1-6.3)."""

import math

import numpy as np
import pytest

from auvbus.angles import wrap_angle
from autopilot.core.reference_models import (
    FirstOrderReference,
    ReferenceModelSpec,
    SecondOrderReference,
    StepReference,
)


def second_order_unit_step(omega_n: float, zeta: float, t: float) -> tuple[float, float]:
    """Closed-form unit-step response of omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2) from
    rest: (value, rate)."""
    if zeta < 1.0:
        omega_d = omega_n * math.sqrt(1.0 - zeta**2)
        decay = math.exp(-zeta * omega_n * t)
        ratio = zeta / math.sqrt(1.0 - zeta**2)
        value = 1.0 - decay * (math.cos(omega_d * t) + ratio * math.sin(omega_d * t))
        return value, omega_n / math.sqrt(1.0 - zeta**2) * decay * math.sin(omega_d * t)
    if zeta == 1.0:
        decay = math.exp(-omega_n * t)
        return 1.0 - (1.0 + omega_n * t) * decay, omega_n**2 * t * decay
    root = math.sqrt(zeta**2 - 1.0)
    s1, s2 = -omega_n * (zeta - root), -omega_n * (zeta + root)
    value = 1.0 + (s2 * math.exp(s1 * t) - s1 * math.exp(s2 * t)) / (s1 - s2)
    return value, s1 * s2 * (math.exp(s1 * t) - math.exp(s2 * t)) / (s1 - s2)


@pytest.mark.parametrize("zeta", [0.4, 0.7, 1.0, 1.5])
def test_second_order_step_follows_the_closed_form(zeta):
    """Exact discretization: samples equal the continuous response (tolerance 1e-3 asked, the
    discretization error is rounding only, so 1e-9 holds)."""
    omega_n, dt_s, amplitude = 0.8, 0.05, 2.0
    model = SecondOrderReference(omega_n, zeta)
    for k in range(1, 400):
        state = model.step(amplitude, dt_s)
        value, rate = second_order_unit_step(omega_n, zeta, k * dt_s)
        assert state.value == pytest.approx(amplitude * value, abs=1e-9)
        assert state.rate == pytest.approx(amplitude * rate, abs=1e-9)


def test_second_order_samples_do_not_depend_on_the_control_period():
    coarse = SecondOrderReference(0.5, 0.9)
    fine = SecondOrderReference(0.5, 0.9)
    for _ in range(20):
        coarse_state = coarse.step(1.0, 1.0)
        for _ in range(100):
            fine_state = fine.step(1.0, 0.01)
        assert coarse_state.value == pytest.approx(fine_state.value, abs=1e-9)
        assert coarse_state.rate == pytest.approx(fine_state.rate, abs=1e-9)


def test_second_order_limits_bound_rate_and_acceleration_and_still_converge():
    """A 10 m step with |rate| <= 0.3 m/s and |acceleration| <= 0.05 m/s^2: the limits hold at
    every sample (acceleration from the rate's change per period) and the model settles."""
    dt_s = 0.1
    model = SecondOrderReference(0.5, 1.0, max_rate=0.3, max_acceleration=0.05)
    previous_rate, peak_rate = 0.0, 0.0
    for _ in range(1500):
        state = model.step(10.0, dt_s)
        assert abs(state.rate) <= 0.3 + 1e-12
        assert abs(state.rate - previous_rate) / dt_s <= 0.05 + 1e-9
        previous_rate, peak_rate = state.rate, max(peak_rate, abs(state.rate))
    assert peak_rate == pytest.approx(0.3, abs=1e-12)  # the rate limit was reached
    assert state.value == pytest.approx(10.0, abs=1e-3)
    assert abs(state.rate) < 1e-3


def test_second_order_with_limits_that_never_bind_matches_the_closed_form():
    """Limits far above what the response reaches: every substep is the exact one, so the
    samples equal the closed form to rounding (1e-9)."""
    omega_n, zeta, dt_s = 0.6, 0.8, 0.1
    model = SecondOrderReference(omega_n, zeta, max_rate=100.0, max_acceleration=100.0)
    for k in range(1, 300):
        state = model.step(1.0, dt_s)
        value, rate = second_order_unit_step(omega_n, zeta, k * dt_s)
        assert state.value == pytest.approx(value, abs=1e-9)
        assert state.rate == pytest.approx(rate, abs=1e-9)


def test_second_order_rate_limited_cruise_is_a_ramp_at_the_rate_limit():
    """Once at the rate limit with the target far away, the reference moves exactly
    max_rate * dt per period."""
    model = SecondOrderReference(1.0, 1.0, max_rate=0.2)
    model.reset(0.0, 0.2)
    for k in range(1, 11):
        state = model.step(100.0, 0.1)
        assert state.value == pytest.approx(0.2 * 0.1 * k, abs=1e-12)
        assert state.rate == 0.2


@pytest.mark.parametrize("time_constant_s", [10.0, 20.0, 30.0])  # eqs. 6.1, 6.2, 6.3
def test_first_order_reaches_63_percent_at_one_time_constant(time_constant_s):
    dt_s, target = 0.01, 2.0  # case study 4: final reference 2 m
    model = FirstOrderReference(time_constant_s)
    for _ in range(round(time_constant_s / dt_s)):
        state = model.step(target, dt_s)
    assert state.value == pytest.approx(target * (1.0 - math.exp(-1.0)), abs=1e-9)
    assert state.rate == pytest.approx(target * math.exp(-1.0) / time_constant_s, abs=1e-9)


def test_step_reference_jumps_with_zero_rate():
    model = StepReference()
    state = model.step(3.5, 0.1)
    assert (state.value, state.rate) == (3.5, 0.0)


def test_zero_period_keeps_the_value_of_smooth_models():
    """dt = 0 (the first period after engaging): second order keeps value and rate, first order
    keeps its value with rate (r - x) / T, a step jumps to the target."""
    second = SecondOrderReference(1.0, 1.0)
    second.reset(1.0, 0.5)
    second.step(7.0, 0.0)
    assert second.state.value == pytest.approx(1.0, abs=1e-15)
    assert second.state.rate == pytest.approx(0.5, abs=1e-15)
    first = FirstOrderReference(4.0)
    first.reset(1.0)
    state = first.step(7.0, 0.0)
    assert (state.value, state.rate) == (1.0, pytest.approx(1.5, abs=1e-15))
    assert StepReference().step(7.0, 0.0).value == 7.0


@pytest.mark.parametrize("spec", [
    ReferenceModelSpec("second_order", omega_n_rad_s=0.5, zeta=1.0),
    ReferenceModelSpec("first_order", time_constant_s=5.0),
])
def test_heading_reference_takes_the_shortest_turn_across_north_south(spec):
    """From 170 deg to -170 deg is 20 deg through 180 deg: the reference never goes below
    170 deg in magnitude, ends at -170 deg and stays in (-pi, pi]."""
    model = spec.build(angle=True)
    model.reset(math.radians(170.0))
    for _ in range(3000):
        state = model.step(math.radians(-170.0), 0.05)
        assert -math.pi < state.value <= math.pi
        assert abs(state.value) >= math.radians(170.0) - 1e-9
        assert state.rate >= -1e-12  # clockwise (increasing heading) only, no overshoot for zeta=1
    assert wrap_angle(state.value - math.radians(-170.0)) == pytest.approx(0.0, abs=1e-6)


def test_wrap_angle_range():
    angles = np.linspace(-20.0, 20.0, 4001)
    wrapped = np.array([wrap_angle(a) for a in angles])
    assert np.all(wrapped > -math.pi) and np.all(wrapped <= math.pi)
    assert np.allclose(np.cos(wrapped), np.cos(angles), atol=1e-12)
    assert np.allclose(np.sin(wrapped), np.sin(angles), atol=1e-12)
    assert wrap_angle(-math.pi) == math.pi


MOVING_CASES = [
    ("step", StepReference()),
    ("first_order", FirstOrderReference(4.0)),
    ("second_order", SecondOrderReference(0.8, 0.9)),
    ("second_order_limited", SecondOrderReference(0.8, 0.9, max_rate=1.0, max_acceleration=0.5)),
]


@pytest.mark.parametrize("name,model", MOVING_CASES, ids=[c[0] for c in MOVING_CASES])
def test_a_target_moving_at_a_known_rate_is_followed_without_lag(name, model):
    """Feed-forward of the target's rate (a tracked line's moving point, 0.4 m/s): once the
    start-up transient has died out (60 s = 48 / omega_n, 15 T) the reference sits on the target
    and moves at its rate (1e-6); without feed-forward the closed forms give the lags
    2 zeta r' / omega_n = 0.9 m (second order) and r' T = 1.6 m (first order)."""
    dt_s, speed = 0.05, 0.4
    model.reset(0.0, 0.0)
    target = 2.0
    for _ in range(round(60.0 / dt_s)):
        target += speed * dt_s
        state = model.step(target, dt_s, speed)
    assert state.value == pytest.approx(target, abs=1e-6)
    assert state.rate == pytest.approx(speed, abs=1e-6)


@pytest.mark.parametrize("model,lag", [(FirstOrderReference(4.0), 0.4 * 4.0),
                                       (SecondOrderReference(0.8, 0.9), 2 * 0.9 * 0.4 / 0.8)])
def test_without_the_rate_a_moving_target_is_followed_with_the_closed_form_lag(model, lag):
    """The same ramp with the rate left out (the models as filters): the steady lag is r' T and
    2 zeta r' / omega_n, to the zero-order hold's half period (0.5 r' dt = 0.01 m)."""
    dt_s, speed = 0.05, 0.4
    model.reset(0.0, 0.0)
    target = 0.0
    for _ in range(round(60.0 / dt_s)):
        target += speed * dt_s
        state = model.step(target, dt_s)
    assert target - state.value == pytest.approx(lag, abs=0.5 * speed * dt_s + 1e-6)
