"""Pure core of the thruster serial bridge (links.servo): conversion, line format, channel map,
rate limiter, staleness and the bridge core with a fake clock."""
from __future__ import annotations

import math

import pytest

from links.servo import (RateLimiter, ServoBridgeCore, Staleness, Verdict, all_stop, command_to_degrees,
                         degrees_to_command, format_line, parse_channel_map, parse_line, parse_name_list)

pytestmark = pytest.mark.unit  # a pure core: no process, no bus


class FakeClock:
    def __init__(self, t: float = 100.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:
        self.t += dt


# ----------------------------------------------------------------------------- conversion

@pytest.mark.parametrize("c, deg", [(-1.0, 0), (0.0, 90), (1.0, 180), (-0.0, 90), (0.5, 135), (-0.5, 45),
                                    (0.2, 108), (-0.2, 72), (1 / 90, 91), (-1 / 90, 89)])
def test_convention_edges(c, deg):
    assert command_to_degrees(c) == deg


@pytest.mark.parametrize("c, deg", [(1.5, 180), (-7.0, 0), (1e300, 180), (-1e300, 0), (1.0000001, 180)])
def test_out_of_range_is_clamped(c, deg):
    assert command_to_degrees(c) == deg


def test_rounding_half_away_from_stop_is_symmetric():
    # 90 * 0.25 = 22.5 exactly: rounds away from 90 on both sides
    assert command_to_degrees(0.25) == 113
    assert command_to_degrees(-0.25) == 67
    assert command_to_degrees(0.005) == 90   # 90.45
    assert command_to_degrees(-0.005) == 90
    assert command_to_degrees(0.006) == 91   # 90.54
    for k in range(-1000, 1001):
        c = k / 1000
        assert command_to_degrees(c) - 90 == -(command_to_degrees(-c) - 90)
        assert 0 <= command_to_degrees(c) <= 180
        assert isinstance(command_to_degrees(c), int)
        assert abs(command_to_degrees(c) - (90 + 90 * c)) <= 0.5 + 1e-9


def test_monotonic():
    angles = [command_to_degrees(k / 500 - 1) for k in range(1001)]
    assert angles == sorted(angles)
    assert set(angles) == set(range(181))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_raises(bad):
    with pytest.raises(ValueError):
        command_to_degrees(bad)


def test_degrees_to_command_inverts():
    for deg in range(181):
        assert command_to_degrees(degrees_to_command(deg)) == deg
    with pytest.raises(ValueError):
        degrees_to_command(181)


# ----------------------------------------------------------------------------- line format

def test_format_line_exact():
    assert format_line({2: 135, 0: 180, 1: 0}) == "T 0:180 1:0 2:135\n"
    assert format_line(all_stop([4, 3])) == "T 3:90 4:90\n"
    assert format_line({0: 90}) == "T 0:90\n"


@pytest.mark.parametrize("angles", [{0: 90}, {0: 0, 1: 180, 255: 45}, {k: (k * 7) % 181 for k in range(20)}])
def test_format_parse_round_trip(angles):
    line = format_line(angles)
    assert parse_line(line) == angles
    assert parse_line(line.encode("ascii")) == angles
    assert format_line(parse_line(line)) == line


@pytest.mark.parametrize("bad", [{}, {0: 181}, {0: -1}, {256: 90}, {-1: 90}, {0: 90.0}])
def test_format_rejects(bad):
    with pytest.raises(ValueError):
        format_line(bad)


@pytest.mark.parametrize("bad", ["T 0:90", "T\n", "X 0:90\n", "T 0:90  1:90\n", "T 0:090\n", "T 00:90\n",
                                 "T 0:181\n", "T 256:90\n", "T 1:90 0:90\n", "T 0:90 0:90\n", "T 0:+9\n",
                                 "T 0-90\n", "T 0:90 \n", " T 0:90\n", "T 0:90\r\n", b"T 0:\xb090\n", "T 0:9a\n"])
def test_parse_rejects_malformed(bad):
    with pytest.raises(ValueError):
        parse_line(bad)


# ----------------------------------------------------------------------------- channel map

def test_channel_map():
    assert parse_channel_map("stern=0,sway_fore=1, sway_aft = 2") == {"stern": 0, "sway_fore": 1, "sway_aft": 2}
    for bad in ["", "stern", "stern=", "stern=x", "stern=-1", "stern=256", "a=1,a=2", "a=1,b=1", "a b=1", "=1"]:
        with pytest.raises(ValueError):
            parse_channel_map(bad)
    assert parse_name_list("stern, x") == ["stern", "x"]
    assert parse_name_list("") == []
    with pytest.raises(ValueError):
        parse_name_list("a,a")


# ----------------------------------------------------------------------------- timing

def test_rate_limiter():
    r = RateLimiter(20.0)
    assert r.ready(0.0)
    r.mark(0.0)
    assert not r.ready(0.049)
    assert r.ready(0.05)
    assert r.next_allowed() == pytest.approx(0.05)
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError):
            RateLimiter(bad)


def test_staleness():
    s = Staleness(0.5)
    assert s.is_stale(0.0)  # nothing yet
    s.refresh(10.0)
    assert not s.is_stale(10.5)
    assert s.is_stale(10.5001)
    with pytest.raises(ValueError):
        Staleness(0.0)


# ----------------------------------------------------------------------------- the core

def core(clock, **kw) -> ServoBridgeCore:
    kw.setdefault("rate_hz", 20.0)
    kw.setdefault("stale_s", 0.5)
    return ServoBridgeCore({"stern": 0, "sway_fore": 1, "sway_aft": 2}, clock=clock, **kw)


def test_core_start_update_and_hold():
    clk = FakeClock()
    b = core(clk)
    assert b.start() == "T 0:90 1:90 2:90\n"
    assert b.poll() == []
    assert b.offer(["sway_fore"], [0.5], utime=7) is Verdict.ACCEPTED
    assert b.poll() == ["T 0:90 1:135 2:90\n"]
    assert b.poll() == []  # one line per update
    clk.advance(0.05)
    b.offer(["sway_aft"], [-1.0])
    assert b.poll() == ["T 0:90 1:135 2:0\n"]  # sway_fore kept its last value
    assert b.last_utime == 7


def test_core_rejects_whole_messages_and_counts():
    clk = FakeClock()
    b = core(clk, ignored=("heave_fore",))
    b.start()
    assert b.offer(["sway_fore", "bogus"], [0.5, 0.5]) is Verdict.UNKNOWN_NAME
    assert b.offer(["sway_fore", "stern"], [0.5, math.nan]) is Verdict.NOT_FINITE
    assert b.offer(["sway_fore"], [math.inf]) is Verdict.NOT_FINITE
    assert b.offer(["sway_fore", "sway_fore"], [0.1, 0.2]) is Verdict.MALFORMED
    assert b.offer(["sway_fore"], [0.1, 0.2]) is Verdict.MALFORMED
    assert b.poll() == []
    assert b.commands == {"stern": 0.0, "sway_fore": 0.0, "sway_aft": 0.0}
    assert b.counters.invalid == 5 and b.counters.accepted == 0
    assert b.stale  # rejected messages do not count as commands
    assert b.offer(["heave_fore", "stern"], [0.9, 3.0]) is Verdict.ACCEPTED  # ignored name accepted, not driven
    assert b.counters.clamped == 1
    assert b.poll() == ["T 0:180 1:90 2:90\n"]


def test_core_rate_limit_latest_wins():
    clk = FakeClock()
    b = core(clk, rate_hz=10.0, stale_s=5.0)
    b.start()
    lines = []
    for k in range(100):  # 1 s of commands at 100 Hz
        b.offer(["stern"], [k / 100])
        lines += [(clk.t, l) for l in b.poll()]
        clk.advance(0.01)
    for _ in range(20):
        lines += [(clk.t, l) for l in b.poll()]
        clk.advance(0.01)
    times = [t for t, _ in lines]
    assert all(b2 - a >= 0.1 - 1e-9 for a, b2 in zip(times, times[1:]))
    assert len(lines) <= 11
    assert lines[-1][1] == f"T 0:{command_to_degrees(0.99)} 1:90 2:90\n"


def test_core_wait_hint():
    clk = FakeClock()
    b = core(clk, rate_hz=10.0, stale_s=0.5)
    b.start()
    assert b.seconds_to_next_event() == math.inf
    b.offer(["stern"], [0.1])
    assert b.seconds_to_next_event() == 0.0
    b.poll()
    assert b.seconds_to_next_event() == pytest.approx(0.5, abs=1e-5)
    clk.advance(0.02)
    b.offer(["stern"], [0.2])
    assert b.seconds_to_next_event() == pytest.approx(0.08)
    clk.advance(0.08)
    assert b.poll() == ["T 0:108 1:90 2:90\n"]


def test_core_staleness_with_fake_clock():
    clk = FakeClock()
    b = core(clk, stale_s=0.5)
    b.start()
    b.offer(["stern", "sway_fore"], [1.0, -1.0])
    assert b.poll() == ["T 0:180 1:0 2:90\n"]
    clk.advance(0.5)
    assert b.poll() == [] and not b.stale  # exactly at the limit: not yet
    clk.advance(0.001)
    assert b.poll() == ["T 0:90 1:90 2:90\n"]
    assert b.stale and b.counters.stale_events == 1
    clk.advance(10.0)
    assert b.poll() == []  # once, not repeated (no keepalive)
    b.offer(["sway_aft"], [0.5])  # commands reset on staleness: the others stay at stop
    assert b.poll() == ["T 0:90 1:90 2:135\n"]
    assert not b.stale


def test_core_staleness_bypasses_rate_limiter():
    clk = FakeClock()
    b = core(clk, rate_hz=1.0, stale_s=0.2)
    b.start()
    b.offer(["stern"], [0.5])
    assert b.poll() == ["T 0:135 1:90 2:90\n"]
    clk.advance(0.1)
    b.offer(["stern"], [0.6])
    clk.advance(0.15)
    assert b.poll() == []
    clk.advance(0.1)  # stale 0.25 s after the last command, before the rate limiter allows a line
    assert b.poll() == ["T 0:90 1:90 2:90\n"]
    clk.advance(5.0)
    assert b.poll() == []  # the held 0.6 was discarded with the staleness


def test_core_keepalive_and_stop():
    clk = FakeClock()
    b = core(clk, keepalive_s=1.0, stale_s=5.0)
    b.start()
    clk.advance(0.99)
    assert b.poll() == []
    clk.advance(0.01)
    assert b.poll() == ["T 0:90 1:90 2:90\n"]
    b.offer(["stern"], [-0.5])
    assert b.poll() == ["T 0:45 1:90 2:90\n"]
    clk.advance(1.0)
    assert b.poll() == ["T 0:45 1:90 2:90\n"]
    assert b.stop() == "T 0:90 1:90 2:90\n"
    assert b.counters.all_stops == 3 and b.counters.lines == 5


def test_core_rejects_bad_config():
    with pytest.raises(ValueError):
        ServoBridgeCore({}, clock=FakeClock())
    with pytest.raises(ValueError):
        ServoBridgeCore({"a": 1}, ignored=("a",), clock=FakeClock())
    with pytest.raises(ValueError):
        ServoBridgeCore({"a": 1}, stale_s=0.0, clock=FakeClock())
