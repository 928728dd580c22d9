"""Pure core of the thruster serial bridge (no LCM, no serial port): the thesis's servo
convention, the serial line format, the rate limiter and the staleness watchdog.

Servo convention (Helgason 2012, sec. 3.4.2 and 4.2): the autopilot's normalized command
c in [-1, 1] becomes the servo angle

    deg = 90 + 90 c, rounded to an integer in [0, 180]

0 = full backward, 90 = stop, 180 = full forward. Commands outside [-1, 1] are clamped first.
Rounding is half away from 90, so c and -c always give angles symmetric about 90
(c = 0.25 -> 112.5 -> 113, c = -0.25 -> 67.5 -> 67).

Serial line format (ASCII, one line per update, LF terminated, no checksum):

    T <ch>:<deg> <ch>:<deg> ...\\n

- the literal `T`, then one `<ch>:<deg>` pair per mapped channel, separated by single spaces;
- `<ch>` is the channel number from --map (decimal, 0 ... 255), pairs in ascending channel order;
- `<deg>` is the servo angle, decimal integer 0 ... 180 without sign or leading zeros;
- every line carries every mapped channel (the full state), so a lost line is repaired by the
  next one; thrusters a command message does not name keep their last value;
- all-stop is the same line with 90 on every channel.

Example, map `sway_fore=1,sway_aft=2,heave_fore=3,heave_aft=4`, sway_fore at +0.5, the rest at 0:

    T 1:135 2:90 3:90 4:90
"""
from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum

STOP_DEG = 90
MIN_DEG = 0
MAX_DEG = 180
MAX_CHANNEL = 255
LINE_PREFIX = "T"
_TIME_EPSILON_S = 1e-9  # float slack of clock differences (0.05 + 100.0 - 100.0 < 0.05)

_NAME_RE = re.compile(r"[A-Za-z0-9_.\-]+")
_UINT_RE = re.compile(r"0|[1-9][0-9]*")


# ----------------------------------------------------------------------------- conversion

def clamp_command(c: float) -> float:
    """Clamps a finite command to [-1, 1]; NaN/Inf raise ValueError."""
    if not math.isfinite(c):
        raise ValueError(f"command is not finite: {c!r}")
    return min(1.0, max(-1.0, float(c)))


def command_to_degrees(c: float) -> int:
    """Normalized command [-1, 1] -> servo angle 0 ... 180 (90 stop), clamped, rounded half away from 90."""
    c = clamp_command(c)
    offset = math.floor(abs(90.0 * c) + 0.5)
    deg = STOP_DEG + offset if c >= 0.0 else STOP_DEG - offset
    return min(MAX_DEG, max(MIN_DEG, deg))


def degrees_to_command(deg: int) -> float:
    """Servo angle -> normalized command (the inverse of the conversion, up to rounding)."""
    if not MIN_DEG <= deg <= MAX_DEG:
        raise ValueError(f"servo angle {deg} outside [{MIN_DEG}, {MAX_DEG}]")
    return (deg - STOP_DEG) / 90.0


# ----------------------------------------------------------------------------- line format

def format_line(angles: Mapping[int, int]) -> str:
    """{channel: degrees} -> 'T <ch>:<deg> ...\\n' in ascending channel order."""
    if not angles:
        raise ValueError("no channels")
    parts = [LINE_PREFIX]
    for ch in sorted(angles):
        deg = angles[ch]
        if not (isinstance(ch, int) and 0 <= ch <= MAX_CHANNEL):
            raise ValueError(f"channel {ch!r} outside [0, {MAX_CHANNEL}]")
        if not (isinstance(deg, int) and MIN_DEG <= deg <= MAX_DEG):
            raise ValueError(f"servo angle {deg!r} outside [{MIN_DEG}, {MAX_DEG}]")
        parts.append(f"{ch}:{deg}")
    return " ".join(parts) + "\n"


def parse_line(line: str | bytes) -> dict[int, int]:
    """'T <ch>:<deg> ...\\n' -> {channel: degrees}; strict (what a receiver should accept), ValueError otherwise."""
    if isinstance(line, bytes):
        try:
            line = line.decode("ascii")
        except UnicodeDecodeError as e:
            raise ValueError("line is not ASCII") from e
    if not line.endswith("\n"):
        raise ValueError("line does not end with LF")
    tokens = line[:-1].split(" ")
    if tokens[0] != LINE_PREFIX or len(tokens) < 2:
        raise ValueError(f"line does not start with '{LINE_PREFIX} ' followed by channels: {line!r}")
    out: dict[int, int] = {}
    previous = -1
    for tok in tokens[1:]:
        ch_s, sep, deg_s = tok.partition(":")
        if not sep or not _UINT_RE.fullmatch(ch_s) or not _UINT_RE.fullmatch(deg_s):
            raise ValueError(f"bad pair {tok!r}")
        ch, deg = int(ch_s), int(deg_s)
        if ch > MAX_CHANNEL or deg > MAX_DEG:
            raise ValueError(f"pair out of range: {tok!r}")
        if ch <= previous:
            raise ValueError(f"channels not strictly ascending at {tok!r}")
        previous = ch
        out[ch] = deg
    return out


def all_stop(channels: Iterable[int]) -> dict[int, int]:
    return {ch: STOP_DEG for ch in channels}


# ----------------------------------------------------------------------------- channel map

def parse_name_list(text: str) -> list[str]:
    """'stern,foo' -> ['stern', 'foo'] ('' -> [])."""
    names = [n.strip() for n in text.split(",") if n.strip()] if text else []
    for n in names:
        if not _NAME_RE.fullmatch(n):
            raise ValueError(f"bad thruster name {n!r}")
    if len(set(names)) != len(names):
        raise ValueError("a thruster name is listed twice")
    return names


def parse_channel_map(text: str) -> dict[str, int]:
    """'stern=0,sway_fore=1' -> {'stern': 0, 'sway_fore': 1}; names and channels unique."""
    out: dict[str, int] = {}
    if not text or not text.strip():
        raise ValueError("empty map: give NAME=CHANNEL pairs, e.g. sway_fore=1,sway_aft=2")
    for item in text.split(","):
        name, sep, ch_s = item.strip().partition("=")
        name, ch_s = name.strip(), ch_s.strip()
        if not sep or not _NAME_RE.fullmatch(name) or not _UINT_RE.fullmatch(ch_s):
            raise ValueError(f"bad map entry {item!r}: expected NAME=CHANNEL")
        ch = int(ch_s)
        if ch > MAX_CHANNEL:
            raise ValueError(f"channel {ch} of {name!r} outside [0, {MAX_CHANNEL}]")
        if name in out:
            raise ValueError(f"thruster {name!r} mapped twice")
        if ch in out.values():
            raise ValueError(f"channel {ch} mapped twice")
        out[name] = ch
    return out


# ----------------------------------------------------------------------------- timing

class RateLimiter:
    """At most one event per `min_interval_s`: `ready(now)` says whether one may happen now."""

    def __init__(self, rate_hz: float) -> None:
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"rate must be a positive number of Hz, got {rate_hz!r}")
        self.min_interval_s = 1.0 / rate_hz
        self._last: float | None = None

    def ready(self, now: float) -> bool:
        return self._last is None or now - self._last >= self.min_interval_s - _TIME_EPSILON_S

    def mark(self, now: float) -> None:
        self._last = now

    def next_allowed(self) -> float:
        """Earliest time of the next event (-inf if none happened yet)."""
        return -math.inf if self._last is None else self._last + self.min_interval_s


class Staleness:
    """Stale when nothing refreshed it for more than `stale_s` (and before the first refresh)."""

    def __init__(self, stale_s: float) -> None:
        if not (math.isfinite(stale_s) and stale_s > 0):
            raise ValueError(f"staleness limit must be a positive number of seconds, got {stale_s!r}")
        self.stale_s = stale_s
        self._last: float | None = None

    def refresh(self, now: float) -> None:
        self._last = now

    def is_stale(self, now: float) -> bool:
        return self._last is None or now - self._last > self.stale_s

    def expires_at(self) -> float:
        return -math.inf if self._last is None else self._last + self.stale_s


# ----------------------------------------------------------------------------- the bridge core

class Verdict(Enum):
    ACCEPTED = "accepted"
    NOT_FINITE = "not finite"      # a NaN or infinite command
    UNKNOWN_NAME = "unknown name"  # a name neither mapped nor ignored
    MALFORMED = "malformed"        # names and commands differ in length, or a name repeats


@dataclass
class ServoCounters:
    accepted: int = 0
    invalid: int = 0         # messages rejected as a whole (see Verdict)
    clamped: int = 0         # accepted messages with a command outside [-1, 1]
    lines: int = 0           # lines produced (updates + all-stops + keepalives)
    all_stops: int = 0       # all-stop lines (start, staleness, exit)
    stale_events: int = 0    # transitions into staleness after commands had been flowing


@dataclass
class ServoBridgeCore:
    """Turns thruster commands into serial lines; the caller writes what `start`/`poll`/`stop` return.

    - A message is accepted only as a whole: any NaN/Inf, any name neither mapped nor ignored, or a
      repeated name rejects it (counted, nothing changes). Accepted values are clamped (counted).
    - Thrusters not named keep their last command; `ignored` names are accepted but not driven.
    - Update lines are rate limited: at most one per 1/rate_hz; a command arriving earlier is held
      and the newest one is written as soon as the interval has passed (latest wins).
    - When no accepted command came for more than `stale_s` of the clock, every held command
      resets to 0 and an all-stop line is written at once (not delayed by the rate limiter).
    - `keepalive_s` > 0 repeats the current line when nothing was written for that long.
    `clock` is injectable (seconds, monotonic); the node uses time.monotonic, tests a fake clock.
    """

    channel_map: Mapping[str, int]
    rate_hz: float = 20.0
    stale_s: float = 0.5
    keepalive_s: float = 0.0
    ignored: Sequence[str] = ()
    clock: Callable[[], float] = time.monotonic
    counters: ServoCounters = field(default_factory=ServoCounters)

    def __post_init__(self) -> None:
        if not self.channel_map:
            raise ValueError("no thruster mapped to a channel")
        both = set(self.channel_map) & set(self.ignored)
        if both:
            raise ValueError(f"thrusters both mapped and ignored: {sorted(both)}")
        if not (math.isfinite(self.keepalive_s) and self.keepalive_s >= 0):
            raise ValueError(f"keepalive must be >= 0 s, got {self.keepalive_s!r}")
        self._limiter = RateLimiter(self.rate_hz)
        self._staleness = Staleness(self.stale_s)
        self.commands: dict[str, float] = {name: 0.0 for name in self.channel_map}
        self.stale = True
        self.last_utime = -1
        self._pending = False
        self._last_write: float | None = None

    # -- what the bridge writes
    def angles(self) -> dict[int, int]:
        return {self.channel_map[n]: command_to_degrees(c) for n, c in self.commands.items()}

    def current_line(self) -> str:
        return format_line(self.angles())

    def all_stop_line(self) -> str:
        return format_line(all_stop(self.channel_map.values()))

    def _emit(self, line: str, now: float, *, is_stop: bool, rate_limited: bool) -> str:
        self.counters.lines += 1
        if is_stop:
            self.counters.all_stops += 1
        if rate_limited:
            self._limiter.mark(now)
        self._last_write = now
        return line

    # -- inputs
    def start(self) -> str:
        """The first line: all-stop, so the device starts from a known state."""
        return self._emit(self.all_stop_line(), self.clock(), is_stop=True, rate_limited=False)

    def offer(self, names: Sequence[str], values: Sequence[float], utime: int = -1) -> Verdict:
        """One thruster_command_t's names and commands."""
        verdict = self._check(names, values)
        if verdict is not Verdict.ACCEPTED:
            self.counters.invalid += 1
            return verdict
        now = self.clock()
        clamped = False
        for name, value in zip(names, values):
            c = clamp_command(value)
            clamped = clamped or c != value
            if name in self.commands:
                self.commands[name] = c
        self.counters.accepted += 1
        self.counters.clamped += int(clamped)
        self.last_utime = max(self.last_utime, int(utime))
        self._staleness.refresh(now)
        self.stale = False
        self._pending = True
        return verdict

    def _check(self, names: Sequence[str], values: Sequence[float]) -> Verdict:
        if len(names) != len(values) or len(set(names)) != len(names):
            return Verdict.MALFORMED
        for name in names:
            if name not in self.channel_map and name not in self.ignored:
                return Verdict.UNKNOWN_NAME
        for value in values:
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                return Verdict.NOT_FINITE
        return Verdict.ACCEPTED

    def poll(self) -> list[str]:
        """Lines due now (at most one)."""
        now = self.clock()
        if not self.stale and self._staleness.is_stale(now):
            self.stale = True
            self._pending = False
            self.counters.stale_events += 1
            for name in self.commands:
                self.commands[name] = 0.0
            return [self._emit(self.all_stop_line(), now, is_stop=True, rate_limited=False)]
        if self._pending and self._limiter.ready(now):
            self._pending = False
            return [self._emit(self.current_line(), now, is_stop=False, rate_limited=True)]
        if (self.keepalive_s > 0 and self._last_write is not None and not self._pending
                and now - self._last_write >= self.keepalive_s - _TIME_EPSILON_S):
            return [self._emit(self.current_line(), now, is_stop=self.stale, rate_limited=not self.stale)]
        return []

    def seconds_to_next_event(self) -> float:
        """How long `poll` has nothing to do (for the node's wait); 0 if something is due."""
        now = self.clock()
        due = math.inf
        if not self.stale:
            due = min(due, self._staleness.expires_at() + 1e-6)
        if self._pending:
            due = min(due, self._limiter.next_allowed())
        if self.keepalive_s > 0 and self._last_write is not None:
            due = min(due, self._last_write + self.keepalive_s)
        return max(0.0, due - now)

    def stop(self) -> str:
        """The last line, on exit: all-stop."""
        for name in self.commands:
            self.commands[name] = 0.0
        self._pending = False
        self.stale = True
        return self._emit(self.all_stop_line(), self.clock(), is_stop=True, rate_limited=False)
