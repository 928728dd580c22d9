"""Drives `python -m links.thruster_serial` through a pseudo-terminal on a private network namespace.

Run as `python serial_probe.py CASE OUT_JSON` (root, or with user namespaces). It isolates itself
(auvsim.isolation: the bus stays on loopback), opens a pty, starts the bridge on the slave path,
publishes thruster commands on LCM, reads every byte the bridge writes from the master, and
writes what it saw as JSON for test_links_thruster_serial.py to check. Every wait is bounded.

Cases:
- convention: the line for each of a sequence of commands (valid, another run's, untagged, clamped,
  NaN, unknown name, undecodable, Inf, partial), then staleness (all-stop), a resumed command, and SIGTERM;
- rate: commands at ~200 Hz for 1 s into a bridge limited to 20 Hz, then SIGINT.
"""
from __future__ import annotations

import json
import math
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
import tty
from pathlib import Path

import lcm

from auv import heartbeat_t, thruster_command_t

RUN_ID = 0x5E41A1  # the run the bridge drives (--run-id): commands of any other run id are dropped
from auvbus.channels import DEFAULT_LCM_URL
from auvsim.isolation import isolate

REPO = Path(__file__).resolve().parents[2]
MAP = "stern=0,sway_fore=1,sway_aft=2"
START_TIMEOUT_S = 30.0
LINE_TIMEOUT_S = 5.0
EXIT_TIMEOUT_S = 10.0


class PtyReader(threading.Thread):
    """Reads the master side into (monotonic time, bytes) chunks until told to stop."""

    def __init__(self, fd: int) -> None:
        super().__init__(daemon=True)
        self.fd = fd
        self.chunks: list[tuple[float, bytes]] = []
        self.lock = threading.Lock()
        self.done = threading.Event()

    def run(self) -> None:
        while not self.done.is_set():
            r, _, _ = select.select([self.fd], [], [], 0.05)
            if not r:
                continue
            try:
                data = os.read(self.fd, 4096)
            except OSError:
                return
            if data:
                with self.lock:
                    self.chunks.append((time.monotonic(), data))

    def stream(self) -> bytes:
        with self.lock:
            return b"".join(c for _, c in self.chunks)

    def lines(self) -> list[tuple[float, str]]:
        """Complete lines with the time their last byte was read."""
        out, buf = [], b""
        with self.lock:
            chunks = list(self.chunks)
        for t, data in chunks:
            buf += data
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                out.append((t, line.decode("latin-1") + "\n"))
        return out


class Probe:
    def __init__(self, url: str, extra_args: list[str]) -> None:
        self.url = url
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)
        self.reader = PtyReader(self.master)
        self.reader.start()
        self.lc = lcm.LCM(url)
        self.heartbeats: list[dict] = []
        self.lc.subscribe("AUV_HEARTBEAT", self._on_heartbeat)
        self.stderr = tempfile.TemporaryFile(mode="w+")
        self.bridge = subprocess.Popen(
            [sys.executable, "-m", "links.thruster_serial", "--port", self.path, "--baud", "115200", "--map", MAP,
             "--lcm-url", url, "--run-id", str(RUN_ID), *extra_args], cwd=REPO, stderr=self.stderr,
            stdout=subprocess.DEVNULL)

    def _on_heartbeat(self, _ch: str, data: bytes) -> None:
        hb = heartbeat_t.decode(data)
        if hb.name == "thruster_serial":
            self.heartbeats.append({"state": hb.state, "utime": hb.utime, "received": hb.messages_received,
                                    "dropped": hb.messages_dropped, "invalid": hb.messages_invalid,
                                    "status_text": hb.status_text, "t": time.monotonic()})

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.lc.handle_timeout(max(1, int((end - time.monotonic()) * 1000)))

    def wait_lines(self, n: int, timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if len(self.reader.lines()) >= n:
                return True
            if self.bridge.poll() is not None:
                self.spin(0.1)
                return len(self.reader.lines()) >= n
            self.lc.handle_timeout(5)
        return len(self.reader.lines()) >= n

    def publish(self, names: list[str], values: list[float], utime: int = 0, run_id: int = RUN_ID) -> float:
        m = thruster_command_t()
        m.utime, m.seq, m.run_id = utime, -1, run_id
        m.num_thrusters = len(names)
        m.names, m.command = names, values
        self.lc.publish("AUV_THRUSTER_CMD", m.encode())
        return time.monotonic()

    def publish_raw(self, data: bytes) -> float:
        self.lc.publish("AUV_THRUSTER_CMD", data)
        return time.monotonic()

    def finish(self, sig: int) -> dict:
        """Signals the bridge, waits (bounded) for it to exit and for its last bytes and heartbeat."""
        t_signal = time.monotonic()
        if self.bridge.poll() is None:
            self.bridge.send_signal(sig)
        end = time.monotonic() + EXIT_TIMEOUT_S
        while self.bridge.poll() is None and time.monotonic() < end:
            self.lc.handle_timeout(20)
        if self.bridge.poll() is None:  # only the process we started
            self.bridge.kill()
            self.bridge.wait(5)
        self.spin(0.3)
        self.reader.done.set()
        self.reader.join(2)
        self.stderr.seek(0)
        lines = self.reader.lines()
        return {"rc": self.bridge.returncode, "stderr": self.stderr.read()[-4000:], "t_signal": t_signal,
                "stream": self.reader.stream().decode("latin-1"), "lines": [l for _, l in lines],
                "line_times": [t for t, _ in lines], "heartbeats": self.heartbeats}


def case_convention(url: str) -> dict:
    stale_s = 0.5
    p = Probe(url, ["--rate-hz", "50", "--stale-s", str(stale_s)])
    events: dict = {"stale_s": stale_s}
    ok = p.wait_lines(1, START_TIMEOUT_S)
    events["started"] = ok
    steps = [  # (what, names, values) ; None names = raw bytes
        ("stern full forward", ["stern"], [1.0]),
        ("sway pair", ["sway_fore", "sway_aft"], [-1.0, 0.5]),
        ("another run", ["stern"], [0.5]),  # between valid ones: the bad ones together stay under stale_s
        ("untagged", ["stern"], [0.5]),
        ("quarters", ["stern", "sway_fore"], [0.25, -0.25]),
        ("clamped", ["stern"], [2.0]),
        ("nan", ["sway_aft"], [math.nan]),
        ("unknown", ["bogus", "sway_aft"], [0.1, 0.1]),
        ("undecodable", None, b"\x00\x01not an lcm message"),
        ("inf", ["stern"], [-math.inf]),
        ("after bad ones", ["sway_aft"], [0.0]),
    ]
    expected = 1
    t_last_valid = None
    for what, names, values in steps if ok else []:
        bad = what in ("nan", "unknown", "undecodable", "inf", "another run", "untagged")
        run_id = {"another run": RUN_ID + 1, "untagged": 0}.get(what, RUN_ID)
        if names is None:
            p.publish_raw(values)
        else:
            t = p.publish(names, values, utime=1000 * expected, run_id=run_id)
            if not bad:
                t_last_valid = t
        if not bad:
            expected += 1
            if not p.wait_lines(expected, LINE_TIMEOUT_S):
                events["failed_at"] = what
                break
        else:
            p.spin(0.1)  # give a wrong line a chance to appear
    # staleness: nothing more is published; all-stop must follow after stale_s
    events["t_last_valid"] = t_last_valid
    expected += 1
    events["stale_line_seen"] = p.wait_lines(expected, stale_s + LINE_TIMEOUT_S)
    p.spin(0.3)  # nothing else should come while stale
    events["lines_while_stale"] = len(p.reader.lines())
    events["t_resume"] = p.publish(["sway_fore"], [0.5], utime=99_000)
    expected += 1
    events["resume_line_seen"] = p.wait_lines(expected, LINE_TIMEOUT_S)
    p.spin(0.1)
    out = p.finish(signal.SIGTERM)
    out.update(events)
    return out


def case_rate(url: str) -> dict:
    rate_hz, n, period_s = 20.0, 200, 0.005
    p = Probe(url, ["--rate-hz", str(rate_hz), "--stale-s", "2.0"])
    events: dict = {"rate_hz": rate_hz, "started": p.wait_lines(1, START_TIMEOUT_S)}
    p.spin(0.2)
    t0 = time.monotonic()
    events["t_first_publish"] = t0
    for k in range(1, n + 1):
        events["t_last_publish"] = p.publish(["stern"], [k / n], utime=k)
        while time.monotonic() < t0 + k * period_s:
            p.lc.handle_timeout(1)
    events["last_command"] = 1.0
    p.spin(0.5)  # the held newest command goes out within one interval
    out = p.finish(signal.SIGINT)
    out.update(events)
    return out


def main() -> int:
    case, out_json = sys.argv[1], Path(sys.argv[2])
    url, how = isolate(DEFAULT_LCM_URL)
    if "namespace" not in how:
        raise SystemExit(f"cannot isolate the bus here: {how}")
    result = {"convention": case_convention, "rate": case_rate}[case](url)
    result["isolation"] = how
    out_json.write_text(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
