"""Angles in the recording's time series are drawn without wrap jumps (issue 17: a yaw reference
at -180 deg and a measured +180 deg were drawn 360 deg apart with zero error). The true heading is
unwrapped along its own history; the navigation's heading and the autopilot's yaw reference and
measured value are put on the branch nearest the true heading, so curves of one angle that agree
are drawn over each other. Synthetic messages recorded in this process and read back with Rerun's
reader; the expected values are the headings given, continued past +-180 deg."""
from __future__ import annotations

import math

import pytest

from viz_fixtures import read_rrd

from auv import autopilot_status_t, nav_t, vehicle_state_t
from auvbus.contract import VALID_ATTITUDE
from viz.recording import Recorder, VehicleInfo, make_blueprint, open_stream

pytestmark = pytest.mark.unit

TICK_US = 100_000
TICKS = 41


def heading_deg(k: int) -> float:
    """Turning through south: 170 deg at tick 0, 190 deg (= -170 deg) at the last tick."""
    return 170.0 + 20.0 * k / (TICKS - 1)


def wrapped_rad(deg: float) -> float:
    return math.remainder(math.radians(deg), 2 * math.pi)   # as the messages carry it: -pi ... pi


def messages(k: int):
    utime = k * TICK_US
    s = vehicle_state_t()
    s.utime, s.position_ned, s.rpy = utime, [0.0, 0.0, 1.0], [0.0, 0.0, wrapped_rad(heading_deg(k))]
    s.quat_wxyz_ned_body = [1.0, 0.0, 0.0, 0.0]
    s.velocity_body = s.angular_velocity_body = s.acceleration_body = [0.0, 0.0, 0.0]
    s.angular_acceleration_body = s.velocity_water_body = s.current_ned = [0.0, 0.0, 0.0]
    s.submerged_fraction = 1.0
    n = nav_t()
    n.utime, n.valid = utime, VALID_ATTITUDE
    n.position_ned, n.rpy = [0.0, 0.0, 0.0], [0.0, 0.0, wrapped_rad(heading_deg(k) + 0.5)]
    n.velocity_body = n.angular_velocity_body = [0.0, 0.0, 0.0]
    a = autopilot_status_t()
    a.utime, a.num_dofs, a.dof_names, a.enabled = utime, 1, ["yaw"], [True]
    # the reference sits exactly on the other side of the wrap from the measured heading
    a.reference = [-math.pi] if k % 2 else [math.pi]
    a.measured = [wrapped_rad(heading_deg(k))]
    a.error = [math.remainder(a.reference[0] - a.measured[0], 2 * math.pi)]
    a.reference_rate, a.demand, a.saturated = [0.0], [0.0], [False]
    a.fault, a.fault_text = 0, ""
    return [("AUV_STATE", s), ("AUV_NAV", n), ("AUV_AUTOPILOT_STATUS", a)]


def test_headings_are_drawn_without_wrap_jumps(tmp_path):
    v = VehicleInfo(name="v", length_m=3.5, diameter_m=0.2, known=True)
    out = tmp_path / "angles.rrd"
    r = Recorder(open_stream(out, blueprint=make_blueprint(None, v)), v, flush_period_s=None, record_period_s=0.0)
    for k in range(TICKS):
        for channel, m in messages(k):
            r.on_message(channel, m)
    r.close()
    rrd = read_rrd(out)

    def series(path):
        e = rrd[path]
        return [int(t // 1000 // TICK_US) for t in e.times_ns], [row[0] for row in e.columns["Scalars:scalars"]]

    ticks, truth = series("/plots/heading/truth")
    assert truth == pytest.approx([heading_deg(k) for k in ticks], abs=1e-9)   # 170 ... 190, no jump
    ticks, nav = series("/plots/heading/nav")
    assert nav == pytest.approx([heading_deg(k) + 0.5 for k in ticks], abs=1e-9)
    ticks, measured = series("/plots/autopilot/yaw/measured")
    assert measured == pytest.approx([heading_deg(k) for k in ticks], abs=1e-9)
    ticks, reference = series("/plots/autopilot/yaw/reference")
    assert reference == pytest.approx([180.0] * len(ticks), abs=1e-9)   # -180 and +180 are one heading
    _, error = series("/plots/autopilot/yaw/error")
    assert max(abs(e) for e in error) <= 10.0 + 1e-9                      # the wrapped difference
