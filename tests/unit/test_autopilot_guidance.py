"""Guidance: frames (NED world, FRD body, heading from north clockwise), errors rotated by the
measured heading, line tracking signs and progress, reference models engaging smoothly."""

import math
from dataclasses import replace

import numpy as np
import pytest

from auvbus.contract import HeadingPolicy, Mode, NavValid
from auvbus.values import Nav, Reference
from autopilot.core.guidance import (
    Guidance,
    GuidanceConfig,
    body_to_ned,
    heading_rate,
    level_to_ned,
    line_position,
    ned_to_level,
)
from autopilot.core.reference_models import ReferenceModelSpec

STEP = ReferenceModelSpec("step")
STEPS = GuidanceConfig(surge=STEP, sway=STEP, heave=STEP, yaw=STEP, surge_speed=STEP)
SURGE, SWAY, HEAVE, YAW = range(4)


def nav(north=0.0, east=0.0, depth=0.0, heading_deg=0.0, t=0.0, **fields) -> Nav:
    return Nav(time_s=t, position_ned_m=(north, east, depth), depth_m=depth,
               rpy_rad=(0.0, 0.0, math.radians(heading_deg)), **fields)


def test_north_is_to_port_when_heading_east():
    """Heading 90 deg (east): a point 1 m north is 1 m to port, i.e. body y = -1."""
    x, y = ned_to_level(1.0, 0.0, math.radians(90.0))
    assert (x, y) == (pytest.approx(0.0, abs=1e-15), pytest.approx(-1.0, abs=1e-15))
    x, y = ned_to_level(0.0, 1.0, math.radians(90.0))  # east is ahead
    assert (x, y) == (pytest.approx(1.0, abs=1e-15), pytest.approx(0.0, abs=1e-15))


def test_level_rotation_is_orthonormal_and_inverted_by_level_to_ned():
    rng = np.random.default_rng(3)
    for north, east, heading in rng.uniform(-10.0, 10.0, (100, 3)):
        x, y = ned_to_level(north, east, heading)
        assert math.hypot(x, y) == pytest.approx(math.hypot(north, east), abs=1e-12)
        assert level_to_ned(x, y, heading) == pytest.approx((north, east), abs=1e-12)


def test_hold_pose_errors_are_the_ned_error_rotated_by_the_measured_heading():
    """Vehicle at (10, 5, 2) heading 30 deg, target (12, 4, 3.5) heading 40 deg: surge/sway
    errors are R(30 deg)^T (2, -1), heave error 1.5 m, yaw error 10 deg (step references)."""
    guidance = Guidance(STEPS)
    reference = Reference(Mode.HOLD_POSE, pose_ned_m=(12.0, 4.0, 3.5),
                          heading_rad=math.radians(40.0))
    out = guidance.update(nav(10.0, 5.0, 2.0, heading_deg=30.0), reference, 0.1)
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    assert out.dofs[SURGE].error == pytest.approx(c * 2.0 + s * -1.0, abs=1e-12)
    assert out.dofs[SWAY].error == pytest.approx(-s * 2.0 + c * -1.0, abs=1e-12)
    assert out.dofs[HEAVE].error == pytest.approx(1.5, abs=1e-12)
    assert out.dofs[YAW].error == pytest.approx(math.radians(10.0), abs=1e-12)
    for dof in out.dofs:
        assert dof.active
        assert dof.error == pytest.approx(dof.reference - dof.measured, abs=1e-12)


def test_yaw_error_is_the_shortest_turn():
    guidance = Guidance(STEPS)
    reference = Reference(Mode.HOLD_POSE, heading_rad=math.radians(-179.0))
    out = guidance.update(nav(heading_deg=179.0), reference, 0.1)
    assert out.dofs[YAW].error == pytest.approx(math.radians(2.0), abs=1e-12)


def test_cross_track_is_positive_to_the_right_of_travel():
    """Northbound line: east of it is to the right (+); eastbound line: south is to the right."""
    north = line_position((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (3.0, 2.0, 0.0))
    assert (north.along_track_m, north.cross_track_m) == (pytest.approx(3.0), pytest.approx(2.0))
    west = line_position((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (3.0, -2.0, 0.0))
    assert west.cross_track_m == pytest.approx(-2.0)
    east = line_position((0.0, 0.0, 0.0), (0.0, 10.0, 0.0), (-2.0, 3.0, 0.0))
    assert east.path_angle_rad == pytest.approx(math.pi / 2)
    assert (east.along_track_m, east.cross_track_m) == (pytest.approx(3.0), pytest.approx(2.0))


def test_along_line_heading_corrects_cross_track_by_sway_towards_the_line():
    """Line north-east (45 deg), vehicle on it 2 m to the right, heading along it: the sway
    error is -2 m (move to port), heading reference is 45 deg."""
    start, end = (0.0, 0.0, 1.0), (10.0, 10.0, 1.0)
    right_m = 2.0
    position_n, position_e = level_to_ned(0.0, right_m, math.radians(45.0))
    guidance = Guidance(STEPS)
    reference = Reference(Mode.TRACK_LINE, line_start_ned_m=start, line_end_ned_m=end,
                          speed_m_s=0.5, heading_policy=HeadingPolicy.ALONG_LINE)
    out = guidance.update(nav(position_n, position_e, 1.0, heading_deg=45.0), reference, 0.1)
    assert out.line.cross_track_m == pytest.approx(right_m, abs=1e-12)
    assert out.dofs[SWAY].error == pytest.approx(-right_m, abs=1e-12)
    assert out.dofs[SURGE].error == pytest.approx(0.0, abs=1e-12)  # target starts at the foot
    assert out.dofs[YAW].reference == pytest.approx(math.radians(45.0), abs=1e-12)


def test_line_progress_moves_at_the_commanded_speed_and_stops_at_the_end():
    """Speed 0.5 m/s for 2 s from the start: the target is 1 m along, its depth interpolated
    (1 m -> 3 m over 10 m gives 1.2 m); after 30 s it rests at the 10 m end."""
    start, end = (0.0, 0.0, 1.0), (10.0, 0.0, 3.0)
    guidance = Guidance(STEPS)
    reference = Reference(Mode.TRACK_LINE, line_start_ned_m=start, line_end_ned_m=end,
                          speed_m_s=0.5, heading_policy=HeadingPolicy.ALONG_LINE)
    vehicle = nav(0.0, 0.0, 1.0)
    out = guidance.update(vehicle, reference, 0.1)
    assert out.line_progress_m == pytest.approx(0.0, abs=1e-12)
    for _ in range(20):
        out = guidance.update(vehicle, reference, 0.1)
    assert out.line_progress_m == pytest.approx(1.0, abs=1e-12)
    assert out.dofs[SURGE].error == pytest.approx(1.0, abs=1e-12)
    assert out.dofs[HEAVE].reference == pytest.approx(1.2, abs=1e-12)
    for _ in range(300):
        out = guidance.update(vehicle, reference, 0.1)
    assert out.line_progress_m == pytest.approx(10.0, abs=1e-12)
    assert out.dofs[HEAVE].reference == pytest.approx(3.0, abs=1e-12)


def test_held_heading_across_the_line_moves_along_it_by_sway():
    """Northbound line, heading held east (lanes by sway): progress north is to port (sway
    error -d) and the vehicle 1 m east of the line has it behind (surge error -1 m)."""
    guidance = Guidance(STEPS)
    reference = Reference(Mode.TRACK_LINE, line_start_ned_m=(0.0, 0.0, 0.0),
                          line_end_ned_m=(20.0, 0.0, 0.0), speed_m_s=0.25,
                          heading_rad=math.radians(90.0), heading_policy=HeadingPolicy.HOLD)
    vehicle = nav(0.0, 1.0, heading_deg=90.0)
    for _ in range(41):
        out = guidance.update(vehicle, reference, 0.1)
    assert out.line_progress_m == pytest.approx(1.0, abs=1e-12)
    assert out.dofs[SWAY].error == pytest.approx(-1.0, abs=1e-12)
    assert out.dofs[SURGE].error == pytest.approx(-1.0, abs=1e-12)
    assert out.dofs[YAW].reference == pytest.approx(math.radians(90.0), abs=1e-12)


def test_disabled_dofs_and_idle_get_no_setpoint():
    guidance = Guidance(STEPS)
    reference = Reference(Mode.HOLD_POSE, pose_ned_m=(5.0, 5.0, 5.0),
                          enable_sway=False, enable_heave=False)
    out = guidance.update(nav(), reference, 0.1)
    assert [d.active for d in out.dofs] == [True, False, False, True]
    assert out.dofs[SWAY].error == 0.0 and out.dofs[HEAVE].error == 0.0
    out = guidance.update(nav(), Reference(Mode.IDLE, pose_ned_m=(5.0, 5.0, 5.0)), 0.1)
    assert not any(d.active for d in out.dofs)


def test_invalid_measurements_disable_their_dofs():
    guidance = Guidance(STEPS)
    reference = Reference(Mode.HOLD_POSE, pose_ned_m=(5.0, 5.0, 5.0))
    out = guidance.update(nav(valid=NavValid.ALL & ~NavValid.POSITION), reference, 0.1)
    assert [d.active for d in out.dofs] == [False, False, True, True]
    assert out.unmeasured == (("surge", "position"), ("sway", "position"))
    out = guidance.update(nav(valid=NavValid.ALL & ~NavValid.ATTITUDE), reference, 0.1)
    assert [d.active for d in out.dofs] == [False, False, True, False]
    assert out.unmeasured == (("surge", "attitude"), ("sway", "attitude"), ("yaw", "attitude"))
    out = guidance.update(nav(), reference, 0.1)
    assert out.unmeasured == ()


def test_only_the_dofs_a_reference_asks_for_count_as_unmeasured():
    """No position fix matters for a held pose with sway, not for surge speed (sway unused there)
    nor for a DOF the reference disables; surge speed needs the velocity instead."""
    guidance = Guidance(STEPS)
    no_position = nav(valid=NavValid.ALL & ~NavValid.POSITION)
    speed = Reference(Mode.SURGE_SPEED, pose_ned_m=(0.0, 0.0, 2.0), speed_m_s=1.0)
    assert guidance.update(no_position, speed, 0.1).unmeasured == ()
    no_velocity = nav(valid=NavValid.ALL & ~NavValid.VELOCITY)
    assert guidance.update(no_velocity, speed, 0.1).unmeasured == (("surge", "velocity"),)
    sway_only = Reference(Mode.HOLD_POSE, pose_ned_m=(5.0, 5.0, 5.0), enable_surge=False, enable_heave=False,
                          enable_yaw=False)
    assert guidance.update(nav(valid=NavValid.ALL & ~NavValid.DEPTH), sway_only, 0.1).unmeasured == ()
    assert guidance.update(no_position, sway_only, 0.1).unmeasured == (("sway", "position"),)
    assert guidance.update(no_position, Reference(Mode.IDLE), 0.1).unmeasured == ()


def test_surge_speed_mode_controls_speed_and_leaves_sway_alone():
    guidance = Guidance(STEPS)
    reference = Reference(Mode.SURGE_SPEED, pose_ned_m=(0.0, 0.0, 2.0), speed_m_s=1.2)
    out = guidance.update(nav(velocity_body_m_s=(0.7, 0.1, 0.0)), reference, 0.1)
    assert out.surge_is_speed
    assert out.dofs[SURGE].error == pytest.approx(0.5, abs=1e-12)
    assert out.dofs[SURGE].measured_rate is None  # no accelerometer: the PID differentiates
    assert not out.dofs[SWAY].active
    assert out.dofs[HEAVE].error == pytest.approx(2.0, abs=1e-12)


def test_measured_rates_come_from_the_dvl_and_gyro_in_level_axes():
    """Level vehicle: surge/sway rates are u, v at any heading; pitched 10 deg nose up, forward
    speed u changes depth at -u sin(theta) (climbs); heading rate is
    (q sin(phi) + r cos(phi)) / cos(theta)."""
    guidance = Guidance(STEPS)
    reference = Reference(Mode.HOLD_POSE)
    vehicle = nav(heading_deg=123.0, velocity_body_m_s=(0.4, -0.2, 0.0))
    out = guidance.update(vehicle, reference, 0.1)
    assert out.dofs[SURGE].measured_rate == pytest.approx(0.4, abs=1e-12)
    assert out.dofs[SWAY].measured_rate == pytest.approx(-0.2, abs=1e-12)
    theta = math.radians(10.0)
    down_rate = body_to_ned((0.0, theta, 0.3), (1.0, 0.0, 0.0))[2]
    assert down_rate == pytest.approx(-math.sin(theta), abs=1e-15)
    phi = math.radians(20.0)
    assert heading_rate((phi, theta, 0.0), (0.0, 0.1, 0.2)) == pytest.approx(
        (0.1 * math.sin(phi) + 0.2 * math.cos(phi)) / math.cos(theta), abs=1e-15)


def test_without_dvl_and_gyro_rates_are_backward_differences():
    guidance = Guidance(STEPS)
    reference = Reference(Mode.HOLD_POSE)
    no_rates = NavValid.ALL & ~NavValid.VELOCITY & ~NavValid.ANGULAR_VELOCITY
    guidance.update(nav(0.0, 0.0, 1.0, heading_deg=179.5, valid=no_rates), reference, 0.1)
    out = guidance.update(nav(0.05, 0.0, 1.02, heading_deg=-179.5, valid=no_rates), reference, 0.1)
    heading = math.radians(-179.5)
    assert out.dofs[SURGE].measured_rate == pytest.approx(0.5 * math.cos(heading), abs=1e-12)
    assert out.dofs[HEAVE].measured_rate == pytest.approx(0.2, abs=1e-12)
    assert out.dofs[YAW].measured_rate == pytest.approx(math.radians(1.0) / 0.1, abs=1e-12)


def test_horizontal_reference_models_act_in_the_axes_of_the_heading_target():
    """Heading target 90 deg (east), hold 1 m south = 1 m to starboard: the sway model (first
    order, T = 2 s) moves the reference 63.2 % of the way in T, the surge model (step) keeps its
    axis where it is; measured heading is the target heading, so body errors show the same."""
    config = GuidanceConfig(surge=STEP, sway=ReferenceModelSpec("first_order", time_constant_s=2.0),
                            heave=STEP, yaw=STEP, surge_speed=STEP)
    guidance = Guidance(config)
    reference = Reference(Mode.HOLD_POSE, pose_ned_m=(-1.0, 0.0, 0.0),
                          heading_rad=math.radians(90.0))
    vehicle = nav(heading_deg=90.0)
    guidance.update(vehicle, reference, 0.0)
    for _ in range(20):
        out = guidance.update(vehicle, reference, 0.1)
    assert out.dofs[SWAY].reference == pytest.approx(1.0 - math.exp(-1.0), abs=1e-12)
    assert out.dofs[SURGE].reference == pytest.approx(0.0, abs=1e-12)


def test_second_order_reference_engages_from_the_measured_state():
    """Heave second order (omega_n 0.5, zeta 1) first engaged at depth 2 m, target 5 m: after
    one period dt the reference is 2 + 3 (1 - (1 + w dt) e^(-w dt)), no jump."""
    w, dt_s = 0.5, 0.2
    heave = ReferenceModelSpec(omega_n_rad_s=w, zeta=1.0)
    guidance = Guidance(GuidanceConfig(surge=STEP, sway=STEP, heave=heave, yaw=STEP, surge_speed=STEP))
    reference = Reference(Mode.HOLD_POSE, pose_ned_m=(0.0, 0.0, 5.0))
    out = guidance.update(nav(depth=2.0), reference, dt_s)
    expected = 2.0 + 3.0 * (1.0 - (1.0 + w * dt_s) * math.exp(-w * dt_s))
    assert out.dofs[HEAVE].reference == pytest.approx(expected, abs=1e-12)


def test_message_integers_are_accepted_and_unknown_modes_rejected():
    """nav_t.valid and autopilot_reference_t.mode/heading_policy arrive as plain integers."""
    assert Nav(time_s=0.0, valid=8 | 2).valid == NavValid.ATTITUDE | NavValid.DEPTH
    assert Reference(mode=2, heading_policy=1).mode == Mode.TRACK_LINE
    with pytest.raises(ValueError):
        Reference(mode=7)


def test_the_moving_point_of_a_tracked_line_feeds_its_velocity_forward():
    """line_feedforward: line north-east at 45 deg, 0.5 m/s, heading along it, step reference
    models, the vehicle on the point: the surge reference rate is the point's speed and sway's
    zero, so a D term does not brake against the motion; the depth reference rate is speed x
    slope (2 m over the line's 10 m length: 0.1 m/s). At the end of the line the point stops and
    the rates are zero."""
    leg = 10.0 / math.sqrt(2.0)
    start, end = (0.0, 0.0, 1.0), (leg, leg, 3.0)
    guidance = Guidance(replace(STEPS, line_feedforward=True))
    reference = Reference(Mode.TRACK_LINE, line_start_ned_m=start, line_end_ned_m=end,
                          speed_m_s=0.5, heading_policy=HeadingPolicy.ALONG_LINE)
    out = guidance.update(nav(0.0, 0.0, 1.0, heading_deg=45.0), reference, 0.1)
    for k in range(1, 11):
        d = 0.05 * k
        out = guidance.update(nav(d / math.sqrt(2.0), d / math.sqrt(2.0), 1.0 + 0.2 * d, heading_deg=45.0),
                              reference, 0.1)
    assert out.dofs[SURGE].reference_rate == pytest.approx(0.5, abs=1e-12)
    assert out.dofs[SWAY].reference_rate == pytest.approx(0.0, abs=1e-12)
    assert out.dofs[HEAVE].reference_rate == pytest.approx(0.1, abs=1e-12)
    for _ in range(300):
        out = guidance.update(nav(leg, leg, 3.0, heading_deg=45.0), reference, 0.1)
    assert out.line_progress_m == pytest.approx(10.0, abs=1e-9)
    assert out.dofs[SURGE].reference_rate == 0.0 and out.dofs[HEAVE].reference_rate == 0.0


def test_with_feedforward_the_point_stops_at_the_end_within_the_reference_acceleration_limit():
    """line_feedforward with second-order horizontal models limited to 0.05 m/s^2: the point
    slows as sqrt(2 a d) over the last U^2 / (2 a) = 2.5 m of a 20 m line at 0.5 m/s, so its
    speed never exceeds that profile and it reaches the end, and the reference model, fed its
    rate, catches up with it (from rest, so for a while faster than the point) and stops at the
    end (within 1 cm) without exceeding 0.05 m/s^2; without feed-forward the point runs at
    0.5 m/s to the end."""
    limited = ReferenceModelSpec("second_order", omega_n_rad_s=0.5, zeta=1.0, max_acceleration=0.05)
    config = GuidanceConfig(surge=limited, sway=limited, heave=STEP, yaw=STEP, surge_speed=STEP)
    reference = Reference(Mode.TRACK_LINE, line_start_ned_m=(0.0, 0.0, 1.0), line_end_ned_m=(20.0, 0.0, 1.0),
                          speed_m_s=0.5, heading_policy=HeadingPolicy.ALONG_LINE)
    for feedforward in (True, False):
        guidance = Guidance(replace(config, line_feedforward=feedforward))
        progress = [guidance.update(nav(0.0, 0.0, 1.0), reference, 0.1).line_progress_m]
        for _ in range(600):
            progress.append(guidance.update(nav(0.0, 0.0, 1.0), reference, 0.1).line_progress_m)
        speeds = np.diff(progress) / 0.1
        remaining = 20.0 - np.array(progress[:-1])
        assert progress[-1] == pytest.approx(20.0, abs=1e-9)
        if feedforward:
            assert np.all(speeds <= np.sqrt(2 * 0.05 * remaining) + 1e-12)
            assert speeds.max() == pytest.approx(0.5, abs=1e-12)
            # the limited reference model follows the point and its stop without exceeding its limit
            guidance = Guidance(replace(config, line_feedforward=True))
            outs = [guidance.update(nav(0.0, 0.0, 1.0), reference, 0.1).dofs[SURGE] for _ in range(600)]
            rates = np.array([d.reference_rate for d in outs])
            assert np.abs(np.diff(rates)).max() / 0.1 <= 0.05 * (1 + 1e-9)
            assert abs(outs[-1].reference - 20.0) < 0.01 and abs(rates[-1]) < 0.01
        else:
            running = remaining > 0.5 * 0.1 + 1e-9  # more than one period's run left
            np.testing.assert_allclose(speeds[running], 0.5, atol=1e-9)


def test_with_feedforward_a_settled_second_order_reference_does_not_run_past_the_end():
    """A 30 m line at 0.3 m/s, second-order models (omega_n 0.5 rad/s, zeta 1, 0.1 m/s^2), long
    enough for the model to settle on the point. A point braking at a constant a would leave the
    model a / omega_n^2 = 0.4 m behind its deceleration, and it ran 0.21 m past the end; slowing in
    proportion to the distance left (at omega_n / 2), the point lets it stop at the end. Bound: the
    1 % speed floor near the end, 0.003 m/s, times the model's lag 2 zeta / omega_n = 4 s: 0.012 m."""
    limited = ReferenceModelSpec("second_order", omega_n_rad_s=0.5, zeta=1.0, max_acceleration=0.1)
    config = GuidanceConfig(surge=limited, sway=limited, heave=STEP, yaw=STEP, surge_speed=STEP,
                            line_feedforward=True)
    reference = Reference(Mode.TRACK_LINE, line_start_ned_m=(0.0, 0.0, 1.0), line_end_ned_m=(30.0, 0.0, 1.0),
                          speed_m_s=0.3, heading_policy=HeadingPolicy.HOLD)
    guidance = Guidance(config)
    outs = [guidance.update(nav(0.0, 0.0, 1.0), reference, 0.05) for _ in range(6000)]
    along = np.array([o.dofs[SURGE].reference for o in outs])
    assert along.max() - 30.0 < 0.012
    assert outs[-1].line_progress_m == pytest.approx(30.0, abs=1e-12) and along[-1] == pytest.approx(30.0, abs=1e-6)
