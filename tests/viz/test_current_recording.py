"""The water current in the recording (AUV_STATE.current_ned): its speed hypot(N, E) and the
direction it flows towards atan2(E, N) as time series, an arrow at the CG one hull length per
CURRENT_REFERENCE_M_S; nothing of it for a log whose current is zero everywhere, and the replay's
Current tab only then. Synthetic messages recorded in this process (no process, no bus) and read
back with Rerun's own reader; the values expected are the closed forms of the current given."""
from __future__ import annotations

import math
from pathlib import Path

import lcm
import pytest
import yaml
from rerun.chunk import RrdReader

from viz_fixtures import read_rrd

from auv import vehicle_state_t
from viz import recording as R
from viz.recording import Recorder, VehicleInfo, make_blueprint, open_stream
from viz.replay import build_recording, log_has_current

pytestmark = pytest.mark.unit

HULL_M = 3.5
SPEED_M_S = 0.1
START_US = 10_000_000      # the current starts here: zero before
END_US = 30_000_000
TICK_US = 100_000


def towards_deg(utime: int) -> float:
    """The current's direction: towards 170 deg at START_US, turning through south (180) to 190 deg."""
    return 170.0 + 20.0 * (utime - START_US) / (END_US - START_US)


def state(utime: int, with_current: bool) -> vehicle_state_t:
    s = vehicle_state_t()
    s.utime, s.position_ned, s.rpy = utime, [0.5 * utime / 1e6, 2.0, 3.0], [0.0, 0.0, 0.0]
    s.quat_wxyz_ned_body = [1.0, 0.0, 0.0, 0.0]
    s.velocity_body = s.angular_velocity_body = s.acceleration_body = [0.0, 0.0, 0.0]
    s.angular_acceleration_body = s.velocity_water_body = [0.0, 0.0, 0.0]
    s.submerged_fraction = 1.0
    if with_current and utime >= START_US:
        a = math.radians(towards_deg(utime))
        s.current_ned = [SPEED_M_S * math.cos(a), SPEED_M_S * math.sin(a), 0.0]
    else:
        s.current_ned = [0.0, 0.0, 0.0]
    return s


def states(with_current: bool) -> list[vehicle_state_t]:
    return [state(t, with_current) for t in range(0, END_US + 1, TICK_US)]


def record(tmp: Path, with_current: bool) -> dict:
    v = VehicleInfo(name="case_study", length_m=HULL_M, diameter_m=0.2, known=True)
    out = tmp / f"current_{with_current}.rrd"
    r = Recorder(open_stream(out, blueprint=make_blueprint(None, v)), v, flush_period_s=None, record_period_s=0.0)
    for m in states(with_current):
        r.on_message("AUV_STATE", m)
    r.close()
    return read_rrd(out)


def test_the_current_speed_direction_and_arrow(tmp_path):
    rrd = record(tmp_path, True)
    speed = rrd[R.CURRENT_SPEED_ENTITY]
    # zero from the start until the current began (its first and last zero row), then 0.1 m/s
    assert speed.times_ns[:2] == [0, (START_US - TICK_US) * 1000] and speed.times_ns[2] == START_US * 1000
    values = [row[0] for row in speed.columns["Scalars:scalars"]]
    assert values[:2] == [0.0, 0.0] and values[2:] == pytest.approx([SPEED_M_S] * (len(values) - 2), abs=1e-12)
    # the way it flows, from north clockwise, through 180 deg without a jump of 360
    direction = rrd[R.CURRENT_DIRECTION_ENTITY]
    got = [row[0] for row in direction.columns["Scalars:scalars"]]
    want = [towards_deg(t // 1000) for t in direction.times_ns]
    assert direction.times_ns[0] == START_US * 1000
    assert got == pytest.approx(want, abs=1e-9) and max(got) == pytest.approx(190.0)
    # the arrow: from the CG, (N, E, 0) times a hull length per CURRENT_REFERENCE_M_S (0.1 m/s: half a hull)
    arrows = rrd[R.CURRENT_ENTITY]
    assert "1 hull length = 0.2 m/s" in arrows.static["Arrows3D:labels"][0]
    t0, first = arrows.records[0]
    assert t0 == START_US * 1000
    assert first["Arrows3D:origins"][0] == pytest.approx([0.5 * START_US / 1e6, 2.0, 3.0], abs=1e-5)
    a = math.radians(170.0)
    length_m = HULL_M * SPEED_M_S / R.CURRENT_REFERENCE_M_S
    assert length_m == pytest.approx(1.75)
    assert first["Arrows3D:vectors"][0] == pytest.approx([length_m * math.cos(a), length_m * math.sin(a), 0.0],
                                                         abs=1e-5)


def test_no_current_draws_nothing_of_it(tmp_path):
    rrd = record(tmp_path, False)
    assert not {R.CURRENT_SPEED_ENTITY, R.CURRENT_DIRECTION_ENTITY, R.CURRENT_ENTITY} & set(rrd)
    assert "/auv/body" in rrd   # the rest is there


def _log(run: Path, with_current: bool) -> None:
    run.mkdir()
    log = lcm.EventLog(str(run / "bus.lcmlog"), "w", overwrite=True)
    for i, m in enumerate(states(with_current)):
        log.write_event(i, "AUV_STATE", m.encode())
    log.close()
    (run / "scenario.resolved.yaml").write_text(yaml.safe_dump(
        {"scenario": {"environment": {"seabed_depth_m": 8.0}}, "vehicle": {"name": "v", "hull": {"length_m": HULL_M}}}))


def _tab_names(rrd: Path) -> list[str]:
    reader = RrdReader(rrd)
    names = []
    for chunk in reader.stream(store=reader.blueprints()[0]):
        rb = chunk.to_record_batch()
        if "ContainerBlueprint:display_name" in rb.schema.names:
            names += [n for row in rb.column("ContainerBlueprint:display_name").to_pylist() if row for n in row]
    return names


def test_the_replay_has_a_current_tab_only_for_a_log_with_a_current(tmp_path):
    for with_current in (True, False):
        run = tmp_path / f"run_{with_current}"
        _log(run, with_current)
        events = [("AUV_STATE", m.encode()) for m in states(with_current)]
        assert log_has_current(events) == with_current
        build_recording(run)
        assert ("Current" in _tab_names(run / "recording.rrd")) == with_current
        assert (R.CURRENT_SPEED_ENTITY in read_rrd(run / "recording.rrd")) == with_current
    # a message of another type version (another fingerprint) carries no current to read
    other = bytearray(state(START_US, True).encode())
    other[:8] = bytes(8)
    assert not log_has_current([("AUV_STATE", bytes(other))])


def test_the_current_has_a_colour_of_its_own():
    """Sky blue, apart from what is drawn near it in the 3D view: the thrust arrows, the hull and
    its marker, the tracks and the reference (CIE76 distance at least 40; 2 is just noticeable)."""
    from test_views_data import lab
    for name in ("COLOR_THRUST", "COLOR_HULL", "COLOR_TRUTH", "COLOR_NAV", "COLOR_REFERENCE", "COLOR_PLAN_MAPPING"):
        d = math.dist(lab(R.COLOR_CURRENT), lab(getattr(R, name)[:3]))
        assert d >= 40.0, f"{name}: delta E {d:.0f}"
