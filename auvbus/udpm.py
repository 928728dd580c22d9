"""`GroupBus`: a participant's LCM udpm:// bus read in its own thread, for what `lcm.LCM` is used
for here (publish, subscribe, handle_timeout).

LCM's udpm provider reads the socket in a thread of its own and hands each message to the
caller's thread through a pipe and a lock: per burst of messages two wake-ups, pipe reads and
writes and lock hand-overs, in a process that has a few tens of microseconds of work a tick. Here
the participant joins the group with a socket of its own, as LCM joins it (bound to the group's
address and port, SO_REUSEADDR, the URL's recv_buf_size), filtered in the kernel to what it reads
(auvbus.socket_filter), and reads it where it waits: one wake-up per burst. Publishing goes
through `lcm.LCM`, which starts no receive thread as long as nothing subscribes through it, so
what goes on the bus is LCM's own encoding of it.

A datagram is an LCM message per LCM's UDP multicast protocol: a short message ("LC02", sequence
number, channel, NUL, data) or a fragment of a large one ("LC03", sequence number, message size,
fragment offset, fragment number, fragment count; the first fragment carries the channel),
reassembled per sender and sequence number. A subscription is a channel name, or a pattern as
LCM takes it (a regular expression matching the whole name), which turns the filter off.
Unhandled messages wait in the kernel's receive buffer (LCM kept them in its own queue).
"""
from __future__ import annotations

import re
import select
import socket
import struct
from typing import Callable, Optional

import lcm

from . import socket_filter

SHORT_MAGIC, LONG_MAGIC = b"LC02", b"LC03"
LONG_HEADER = struct.Struct(">4sIIIHH")  # magic, sequence number, size, fragment offset, number, count
MAX_DATAGRAM = 65536
MAX_PARTIALS = 64
BATCH = 256  # datagrams handled per handle_timeout at most, so the caller's timers keep running


def parse_udpm(url: str) -> Optional[tuple[str, int, int]]:
    """(group address, port, recv_buf_size or 0) of a udpm:// URL; None for another provider."""
    m = re.fullmatch(r"udpm://([^:?]*)(?::(\d+))?(?:\?(.*))?", url)
    if not m:
        return None
    options = dict(item.split("=", 1) for item in (m.group(3) or "").split("&") if "=" in item)
    try:
        buf = int(options.get("recv_buf_size", "0"), 0)
    except ValueError:
        buf = 0
    return m.group(1) or "239.255.76.67", int(m.group(2) or 7667), buf


class Subscription:
    """What `subscribe` returns, as LCM's does (its queue is the kernel's buffer here)."""

    def __init__(self, channel: str, handler: Callable[[str, bytes], None]) -> None:
        self.channel = channel
        self.handler = handler
        self.pattern = None if socket_filter.plain(channel) else re.compile(channel)

    def matches(self, channel: str) -> bool:
        return channel == self.channel if self.pattern is None else bool(self.pattern.fullmatch(channel))

    def set_queue_capacity(self, _n: int) -> None:
        pass


class GroupBus:
    """publish / subscribe / unsubscribe / handle_timeout / fileno as `lcm.LCM`'s, on a udpm group."""

    def __init__(self, url: str) -> None:
        group, port, recv_buf_size = parse_udpm(url) or (None, 0, 0)
        if group is None:
            raise ValueError(f"not a udpm:// URL: {url!r}")
        self.sender = lcm.LCM(url)  # publishes only: no receive thread
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if recv_buf_size > 0:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, recv_buf_size)
            s.bind((group, port))
            s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                         socket.inet_aton(group) + socket.inet_aton("0.0.0.0"))
        except OSError:
            s.close()
            raise
        s.setblocking(False)
        self.sock = s
        self._poll = select.poll()
        self._poll.register(s.fileno(), select.POLLIN)
        self.subscriptions: list[Subscription] = []
        self._partials: dict[tuple, list] = {}
        self.gate: Optional[socket_filter.ClockGate] = None
        self._code: Optional[bytes] = None
        self._changed()  # nothing passes until subscribed

    # -- as lcm.LCM
    def publish(self, channel: str, data: bytes) -> None:
        self.sender.publish(channel, data)

    def subscribe(self, channel: str, handler: Callable[[str, bytes], None]) -> Subscription:
        sub = Subscription(channel, handler)
        self.subscriptions.append(sub)
        self._changed()
        return sub

    def unsubscribe(self, sub: Subscription) -> None:
        self.subscriptions.remove(sub)
        self._changed()

    def _changed(self) -> None:
        exact: dict[bytes, tuple[str, list]] = {}
        for sub in self.subscriptions:
            if sub.pattern is None:
                exact.setdefault(sub.channel.encode(), (sub.channel, []))[1].append(sub.handler)
        self._exact = exact
        self._patterns = any(sub.pattern is not None for sub in self.subscriptions)
        self._refilter()

    def fileno(self) -> int:
        return self.sock.fileno()

    def handle_timeout(self, timeout_ms: int) -> int:
        """Waits up to timeout_ms for a datagram, then handles what has arrived (at most BATCH);
        the number of datagrams read, 0 when none came."""
        if not self._poll.poll(max(0, timeout_ms)):
            return 0
        recvfrom, exact = self.sock.recvfrom, self._exact
        read = 0
        for _ in range(BATCH):
            try:
                data, sender = recvfrom(MAX_DATAGRAM)
            except BlockingIOError:
                break
            read += 1
            end = data.find(b"\x00", 8)
            handlers = exact.get(data[8:end]) if data[:4] == SHORT_MAGIC and end > 0 and not self._patterns else None
            if handlers is not None:  # the common case: a short message on a channel subscribed by name
                channel, payload = handlers[0], data[end + 1:]
                for handler in handlers[1]:
                    handler(channel, payload)
            else:
                self._datagram(data, sender)
        return read

    def handle(self) -> int:
        while not self.handle_timeout(1000):
            pass
        return 0

    # -- the socket filter: the channels subscribed to, exactly, and of SIM_CLOCK what `gate` passes
    def set_clock_gate(self, gate: Optional[socket_filter.ClockGate]) -> bool:
        """From now on the SIM_CLOCKs `gate` passes (None: all); False when a pattern subscription
        keeps the filter off."""
        self.gate = gate
        return self._refilter()

    def _refilter(self) -> bool:
        if any(s.pattern is not None for s in self.subscriptions):
            code = socket_filter.PASS_ALL
        else:
            channels = {s.channel for s in self.subscriptions}
            gate = self.gate if self.gate is not None and self.gate.channel in channels else None
            code = socket_filter.program(channels, gate)
        if code != self._code:
            socket_filter.set_filter(self.sock.fileno(), code)
            self._code = code
        return code != socket_filter.PASS_ALL

    # -- LCM's datagrams
    def _datagram(self, data: bytes, sender) -> int:
        magic = data[:4]
        if magic == SHORT_MAGIC:
            end = data.find(b"\x00", 8)
            if end < 0 or end - 8 > 63:
                return 0
            return self._dispatch(data[8:end].decode("utf-8", "replace"), data[end + 1:])
        if magic != LONG_MAGIC or len(data) < LONG_HEADER.size:
            return 0
        _, seqno, size, offset, number, count = LONG_HEADER.unpack_from(data)
        key = (sender, seqno)
        part = self._partials.get(key)
        if part is not None and len(part[1]) != size:
            part = None
        body = data[LONG_HEADER.size:]
        if number == 0:
            end = body.find(b"\x00")
            if end < 0 or end > 63:
                return 0
            channel, body = body[:end].decode("utf-8", "replace"), body[end + 1:]
        if part is None:
            if len(self._partials) >= MAX_PARTIALS:
                self._partials.pop(next(iter(self._partials)))
            part = self._partials[key] = ["", bytearray(size), count]
        if number == 0:
            part[0] = channel
        if offset + len(body) > size:
            del self._partials[key]
            return 0
        part[1][offset:offset + len(body)] = body
        part[2] -= 1
        if part[2] > 0:
            return 0
        del self._partials[key]
        return self._dispatch(part[0], bytes(part[1])) if part[0] else 0

    def _dispatch(self, channel: str, payload: bytes) -> int:
        handled = 0
        for sub in list(self.subscriptions):
            if sub.matches(channel):
                sub.handler(channel, payload)
                handled = 1
        return handled
