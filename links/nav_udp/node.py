"""The navigation UDP bridge on the bus: UDP datagrams in, AUV_NAV (auv.nav_t) out, plus
AUV_HEARTBEAT with counters. Runs on the wall clock (a real link, not a lockstep participant)."""
from __future__ import annotations

import math
import select
import signal
import socket
import sys
import time
from typing import Optional

import lcm

from auv import heartbeat_t, nav_t
from auvbus.channels import AUV_HEARTBEAT, AUV_NAV, BusConfig
from auvbus.participant import heartbeat_msg
from links.nav_datagram import GeoOrigin, NavBridgeCore, NavFields

HEARTBEAT_PERIOD_S = 1.0
MAX_WAIT_S = 0.2
RECV_BYTES = 65535
LOGGED_REJECTIONS = 10


def nav_msg(f: NavFields) -> nav_t:
    m = nav_t()
    m.utime = f.utime
    m.valid = f.valid
    m.position_ned = list(f.position_ned)
    m.depth = f.depth
    m.altitude = f.altitude
    m.rpy = list(f.rpy)
    m.velocity_body = list(f.velocity_body)
    m.angular_velocity_body = list(f.angular_velocity_body)
    return m


class NavUdpNode:
    def __init__(self, name: str, bus: BusConfig, sock: socket.socket, listen_label: str,
                 origin: Optional[GeoOrigin] = None) -> None:
        """`origin`: where NED (0, 0) is, for latitude/longitude (NAVLL) datagrams."""
        self.name = name
        self.bus = bus
        self.sock = sock
        self.sock.setblocking(False)
        self.listen_label = listen_label
        self.core = NavBridgeCore(origin)
        self.lc = lcm.LCM(bus.lcm_url)
        self._stop = False
        self._last_heartbeat = -math.inf

    def heartbeat(self, state: int) -> None:
        c = self.core.counters
        last = f"; last rejection: {self.core.last_error}" if self.core.last_error else ""
        text = (f"listening on {self.listen_label}; accepted={c.accepted} malformed={c.malformed} "
                f"invalid={c.invalid} out_of_order={c.out_of_order}{last}")
        hb = heartbeat_msg(self.name, self.core.last_utime, state, text, c.received, c.malformed, c.invalid)
        self.lc.publish(self.bus.channel(AUV_HEARTBEAT), hb.encode())
        self._last_heartbeat = time.monotonic()

    def _drain(self) -> None:
        while True:
            try:
                data, sender = self.sock.recvfrom(RECV_BYTES)
            except (BlockingIOError, InterruptedError):
                return
            rejected_before = self.core.counters.malformed + self.core.counters.invalid
            fields = self.core.offer(data)
            if fields is not None:
                self.lc.publish(self.bus.channel(AUV_NAV), nav_msg(fields).encode())
            elif rejected_before < LOGGED_REJECTIONS:
                print(f"{self.name}: dropped datagram from {sender[0]}:{sender[1]}: {self.core.last_error} "
                      f"({data[:80]!r})", file=sys.stderr)

    def run(self) -> int:
        """Until SIGTERM/SIGINT (exit 0)."""
        def stop(_sig, _frm) -> None:
            self._stop = True
        signal.signal(signal.SIGTERM, stop)
        signal.signal(signal.SIGINT, stop)
        self.heartbeat(heartbeat_t.STATE_RUNNING)
        try:
            while not self._stop:
                wait_s = min(MAX_WAIT_S, max(0.0, self._last_heartbeat + HEARTBEAT_PERIOD_S - time.monotonic()))
                try:
                    readable, _, _ = select.select([self.sock], [], [], wait_s)
                except InterruptedError:
                    continue
                if readable:
                    self._drain()
                if time.monotonic() - self._last_heartbeat >= HEARTBEAT_PERIOD_S:
                    self.heartbeat(heartbeat_t.STATE_RUNNING)
        finally:
            self.sock.close()
            self.heartbeat(heartbeat_t.STATE_DONE)
        return 0
