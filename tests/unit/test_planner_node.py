"""The planner node's message conversions and done file, without a bus: plan rectangles go out
with their long side as poi_length, the status reason carries each failed POI's reason, the
done file appears whole."""

import json
import math

from auv import nav_t
from auvbus.values import Nav
from mission_planner.core import MissionPlanner, Rectangle
from mission_planner.core.state_machine import Plan
from mission_planner.node import nav_from_msg, outcome, plan_msg, status_msg, status_reason, write_atomically
from auvsim.schema import Mission
from auvsim.launcher.configs import mission_section_json
from mission_planner.config import from_json


def test_plan_message_gives_the_long_side_along_poi_heading():
    wide = Rectangle((1.0, 2.0, 8.0), 4.0, 20.0, 0.0)  # the 20 m side points east
    plan = Plan(((0.0, 0.0, 1.0), (1.0, 2.0, 3.0)), (-1, 3), (None, None), (3,), (wide,), ())
    m = plan_msg(plan, 5)
    assert m.num_waypoints == 2 and m.leg_poi == [-1, 3] and m.poi_id == [3]
    assert (m.poi_length, m.poi_width) == ([20.0], [4.0])
    assert math.isclose(m.poi_heading[0], math.pi / 2)
    assert m.poi_center_ned == [[1.0, 2.0, 8.0]]


def test_nav_conversion_keeps_validity_and_altitude():
    m = nav_t()
    m.position_ned, m.depth, m.altitude, m.rpy, m.valid = [1.0, 2.0, 3.0], 3.0, 5.0, [0.0, 0.0, 0.5], 2 | 8 | 64
    nav = nav_from_msg(m)
    assert nav.position_ned_m == (1.0, 2.0, 3.0) and nav.heading_rad == 0.5 and nav.altitude_m == 5.0
    assert nav.valid == 2 | 8  # unknown bits dropped


def _mission(**changes) -> Mission:
    spec = {"transit": {"depth_m": 2.0, "speed_m_s": 1.0},
            "pois": [{"id": 0, "position_ne_m": [10.0, 0.0]}],
            "camera": {"fov_along_deg": 50.0, "fov_across_deg": 65.0, "altitude_m": 2.5},
            "leg_timeout": {"fixed_s": 1.0, "scale": 0.0}}
    spec.update(changes)
    return Mission.model_validate(spec)


def test_status_reason_and_done_file(tmp_path):
    planner = MissionPlanner(from_json(mission_section_json(_mission(), seabed_depth_m=8.0)))
    nav = Nav(0.0, (0.0, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0), altitude_m=8.0)
    out = planner.step(0.0, nav)
    t = 0.0
    while not out.done:  # the vehicle never moves: the dive times out, the mission fails
        t += 0.5
        out = planner.step(t, nav)
    assert out.failed and status_reason(out).startswith("dive:")
    s = status_msg(out, 42)
    assert s.done and s.failed and s.phase == 7 and s.num_pois == 1 and s.reason == status_reason(out)
    path = tmp_path / "mission_done.json"
    write_atomically(path, outcome(out, 42, {"max_step_ms": 1.0}))
    done = json.loads(path.read_text())
    assert done["failed"] and done["phase"] == "FAILED" and done["pois"][0]["id"] == 0
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left
