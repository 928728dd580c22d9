"""Drives `python -m links.nav_udp` with a loopback UDP sender on a private network namespace.

Run as `python udp_probe.py OUT_JSON` (root, or with user namespaces). It isolates itself
(auvsim.isolation: the bus stays on loopback), starts the bridge with its default --listen
(127.0.0.1:9870) and --origin ORIGIN, sends the datagrams in DATAGRAMS from 127.0.0.1, collects AUV_NAV and
AUV_HEARTBEAT, stops the bridge with SIGTERM and writes what it saw as JSON for
test_links_nav_udp.py to check. Every wait is bounded.
"""
from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import lcm

from auv import heartbeat_t, nav_t
from auvbus.channels import DEFAULT_LCM_URL
from auvsim.isolation import isolate

REPO = Path(__file__).resolve().parents[2]
LISTEN = ("127.0.0.1", 9870)
START_TIMEOUT_S = 30.0
EXIT_TIMEOUT_S = 10.0

# (datagram, accepted?) in sending order
DATAGRAMS: list[tuple[bytes, bool]] = [
    (b"NAV,1.5,10.0,-2.5,3.25,270,4.5,0.1,-0.2,0.05,1.0,-2.0,0.5,-0.5,10\n", True),  # every field
    (b"NAV,2.0,,,1.0,45", True),                   # thesis Gavia link: depth and heading only
    (b"garbage", False),                            # malformed: no tag
    (b"NAV,abc,1,2", False),                        # malformed: time not a number
    (b"NAV,3.0,1.0", False),                        # malformed: north without east
    (b"NAV,3.0,\xff,1", False),                     # malformed: not ASCII
    (b"NAV,3.0,nan,1,1,1", False),                  # invalid: NaN
    (b"NAV,1.0,5,5", False),                        # invalid: older than the last accepted
    (b"NAV,4.0,7.5,-1.25\r\n", True),               # position only
    (b"NAVLL,4.5,95.0,-21.9426,1.0", False),        # invalid: latitude beyond the pole
    (f"NAVLL,5.0,{64.1466 + 1e-4!r},{-21.9426 + 1e-4!r},2.0,90".encode(), True),  # 1e-4 deg north-east of ORIGIN
]
EXPECTED_MALFORMED = 4
EXPECTED_INVALID = 3
ORIGIN = "64.1466,-21.9426"   # latitude, longitude [deg]: the demo's mission.origin (scenarios/poi_survey.yaml)


def main() -> int:
    out_json = Path(sys.argv[1])
    url, how = isolate(DEFAULT_LCM_URL)
    if "namespace" not in how:
        raise SystemExit(f"cannot isolate the bus here: {how}")
    lc = lcm.LCM(url)
    navs: list[dict] = []
    heartbeats: list[dict] = []

    def on_nav(_ch: str, data: bytes) -> None:
        m = nav_t.decode(data)
        navs.append({"utime": m.utime, "valid": m.valid, "position_ned": list(m.position_ned), "depth": m.depth,
                     "altitude": m.altitude, "rpy": list(m.rpy), "velocity_body": list(m.velocity_body),
                     "angular_velocity_body": list(m.angular_velocity_body)})

    def on_heartbeat(_ch: str, data: bytes) -> None:
        hb = heartbeat_t.decode(data)
        if hb.name == "nav_udp":
            heartbeats.append({"state": hb.state, "utime": hb.utime, "received": hb.messages_received,
                               "dropped": hb.messages_dropped, "invalid": hb.messages_invalid,
                               "status_text": hb.status_text})

    lc.subscribe("AUV_NAV", on_nav)
    lc.subscribe("AUV_HEARTBEAT", on_heartbeat)
    stderr = tempfile.TemporaryFile(mode="w+")
    bridge = subprocess.Popen([sys.executable, "-m", "links.nav_udp", "--lcm-url", url, "--origin", ORIGIN], cwd=REPO,
                              stderr=stderr, stdout=subprocess.DEVNULL)

    def spin_until(cond, timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and not cond():
            lc.handle_timeout(10)
        return cond()

    # The first heartbeat comes after the socket is bound.
    started = spin_until(lambda: heartbeats or bridge.poll() is not None, START_TIMEOUT_S) and bridge.poll() is None
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sender.bind(("127.0.0.1", 0))
    n_accepted = 0
    if started:
        for data, accepted in DATAGRAMS:
            sender.sendto(data, LISTEN)
            if accepted:
                n_accepted += 1
                spin_until(lambda: len(navs) >= n_accepted, 5.0)
            else:
                spin_until(lambda: False, 0.05)
    sender.close()
    spin_until(lambda: False, 0.2)
    if bridge.poll() is None:
        bridge.send_signal(signal.SIGTERM)
    spin_until(lambda: bridge.poll() is not None, EXIT_TIMEOUT_S)
    if bridge.poll() is None:  # only the process we started
        bridge.kill()
        bridge.wait(5)
    spin_until(lambda: any(h["state"] == heartbeat_t.STATE_DONE for h in heartbeats), 2.0)
    stderr.seek(0)
    out_json.write_text(json.dumps({
        "isolation": how, "started": started, "rc": bridge.returncode, "stderr": stderr.read()[-4000:],
        "navs": navs, "heartbeats": heartbeats, "sent": len(DATAGRAMS),
        "expected_accepted": sum(a for _, a in DATAGRAMS), "expected_malformed": EXPECTED_MALFORMED,
        "expected_invalid": EXPECTED_INVALID}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
