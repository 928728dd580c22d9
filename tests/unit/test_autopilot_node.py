"""The autopilot's conversions between LCM messages and its core (autopilot/node.py)."""

import math

from auv import autopilot_reference_t, nav_t

from autopilot.core.autopilot import Autopilot
from auvbus.contract import HeadingPolicy, Mode
from auvbus.values import Nav
from autopilot.core.guidance import DOF_NAMES
from autopilot.node import nav_from_msg, reference_from_msg, status_msg
from test_autopilot_control import FAR, config, gavia_thrusters


def nav_message(**fields) -> nav_t:
    m = nav_t()
    m.utime = 2_500_000
    m.position_ned, m.depth, m.rpy = (1.0, 2.0, 3.0), 3.0, (0.1, -0.1, 1.5)
    m.velocity_body, m.angular_velocity_body = (0.5, 0.0, 0.0), (0.0, 0.0, 0.02)
    m.valid = 255
    for name, value in fields.items():
        setattr(m, name, value)
    return m


def test_a_nav_message_becomes_the_cores_nav_with_seconds_and_known_valid_bits():
    nav = nav_from_msg(nav_message())
    assert nav.time_s == 2.5 and nav.position_ned_m == (1.0, 2.0, 3.0) and nav.rpy_rad == (0.1, -0.1, 1.5)
    assert nav.valid == 63  # bits beyond nav_t's VALID_* are dropped


def test_a_nav_message_with_a_value_that_is_not_finite_is_refused():
    assert nav_from_msg(nav_message(rpy=(0.0, math.nan, 0.0))) is None
    assert nav_from_msg(nav_message(depth=math.inf)) is None


def test_a_hand_made_reference_with_integers_for_flags_and_numbers_is_taken():
    """Decoded messages carry bools and floats; one built by hand in Python may carry 1 and 0."""
    m = autopilot_reference_t()
    m.mode, m.heading_policy = 2, 1
    m.pose_ned, m.heading, m.line_start_ned, m.line_end_ned, m.speed = [1, 2, 3], 0, [0, 0, 1], [10, 0, 1], 1
    m.enable_surge, m.enable_sway, m.enable_heave, m.enable_yaw = 1, 1, 0, 1
    r = reference_from_msg(m)
    assert r.mode == Mode.TRACK_LINE and r.heading_policy == HeadingPolicy.ALONG_LINE
    assert r.pose_ned_m == (1.0, 2.0, 3.0) and r.speed_m_s == 1.0 and r.enables == (True, True, False, True)


def test_a_reference_with_an_unknown_mode_or_a_value_that_is_not_finite_is_refused():
    m = autopilot_reference_t()
    m.mode = 9
    assert reference_from_msg(m) is None
    m.mode, m.speed = 1, math.nan
    assert reference_from_msg(m) is None


def test_the_status_arrays_follow_the_dof_order():
    out = Autopilot(config(), gavia_thrusters()).step(0.0, Nav(time_s=0.0), FAR)
    s = status_msg(7, out)
    assert s.utime == 7 and s.num_dofs == 4 and s.dof_names == list(DOF_NAMES)
    for k, dof in enumerate(out.dofs):
        assert (s.enabled[k], s.reference[k], s.measured[k], s.error[k], s.demand[k], s.saturated[k]) == (
            dof.enabled, dof.reference, dof.measured, dof.error, dof.demand, dof.saturated)
    assert s.demand[3] != 0.0  # FAR asks for a turn: the arrays are not just their defaults
