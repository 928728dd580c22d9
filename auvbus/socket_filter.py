"""Kernel socket filters for a process's LCM socket: it is woken only for the channels it reads.

Every process on an LCM UDP multicast bus receives every datagram of the group, and LCM drops
those of channels nobody subscribed to only after its receive thread has woken and read them: in
a lockstep run each process used to wake for every message of every tick. A classic BPF program
attached to the process's receive socket (SO_ATTACH_FILTER) drops those datagrams in the kernel
instead. The bus is unchanged (every process still sends to the one group, the logger still
receives everything); only what a process does not read never reaches it.

The program reads the LCM datagram header (LCM's UDP multicast protocol: a short message is the
magic "LC02", a 32-bit sequence number, the channel name and a NUL, then the message) and passes
a datagram whose channel is one of `channels`, or that is not a short LCM message at all (a
fragment of a large message, "LC03", or anything else: LCM itself deals with those). With
`clock`, a SIM_CLOCK of this run is passed only when the participant answers it (`ClockGate`:
its seq is the last ack's, or at or past next_seq, or it is the final tick, or the plant does not
honour next_seq); a clock of another run id always passes, so the participant still counts it.

auvbus.udpm.GroupBus keeps the filter of its socket to its subscriptions and a clock gate.
"""
from __future__ import annotations

import ctypes
import os
import re
import socket
import struct
from dataclasses import dataclass
from typing import Iterable, Optional

SO_ATTACH_FILTER = 26  # linux/asm-generic/socket.h (the socket module does not name it)
SO_DETACH_FILTER = 27

# Classic BPF opcodes (linux/bpf_common.h).
LD_W_ABS, LD_H_ABS, LD_B_ABS, LD_W_LEN = 0x20, 0x28, 0x30, 0x80
JEQ_K, JGT_K, JGE_K = 0x15, 0x25, 0x35
RET_K = 0x06
ACCEPT, DROP = 0xFFFFFFFF, 0

UDP_HEADER = 8           # a UDP socket's filter sees the datagram from its UDP header on
LCM_SHORT_MAGIC = 0x4C433032  # "LC02": a message in one datagram
LCM_HEADER = 8           # magic, sequence number; the channel name follows
MAX_INSTRUCTIONS = 4096  # BPF_MAXINSNS
MAX_JUMP = 255           # a conditional jump's offsets are 8 bits

# sim_clock_t as encoded after its 8-byte fingerprint (lcmtypes/sim_clock_t.lcm): utime, seq,
# run_id, control_period_us (int64 each), mode (int8), realtime_factor (double), final_tick,
# honours_next_seq (boolean, one byte each).
CLOCK_SEQ, CLOCK_RUN_ID, CLOCK_FINAL_TICK, CLOCK_HONOURS = 8 + 8, 8 + 16, 8 + 41, 8 + 42
CLOCK_SIZE = 8 + 43


@dataclass(frozen=True)
class ClockGate:
    """Which SIM_CLOCKs of run `run_id` a lockstep participant answers: the one of its last ack
    (`last_ack_seq`: sent again, the ack was lost), those from `next_seq` on, and the final tick."""
    channel: str
    run_id: int
    last_ack_seq: int
    next_seq: int


class _Program:
    """Classic BPF instructions with forward jumps to labels, resolved by `assemble`."""

    def __init__(self) -> None:
        self.code: list[list] = []  # [opcode, jt, jf, k]; jt/jf a label name or an offset
        self.labels: dict[str, int] = {}

    def op(self, opcode: int, k: int = 0, jt: object = 0, jf: object = 0) -> None:
        self.code.append([opcode, jt, jf, k & 0xFFFFFFFF])

    def label(self, name: str) -> None:
        self.labels[name] = len(self.code)

    def assemble(self) -> bytes:
        if len(self.code) > MAX_INSTRUCTIONS:
            raise ValueError(f"socket filter of {len(self.code)} instructions: at most {MAX_INSTRUCTIONS}")
        out = []
        for i, (opcode, jt, jf, k) in enumerate(self.code):
            offsets = []
            for target in (jt, jf):
                if isinstance(target, str):
                    target = self.labels[target] - i - 1
                if not 0 <= target <= MAX_JUMP:
                    raise ValueError(f"socket filter: a jump of {target} instructions")
                offsets.append(target)
            out.append(struct.pack("=HBBI", opcode, offsets[0], offsets[1], k))
        return b"".join(out)


def _loads(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, opcode, value) loads covering `data` exactly: 4-byte big-endian words, then a
    2-byte and a 1-byte load for the rest, so nothing past its end is read."""
    out, off = [], 0
    for size, opcode in ((4, LD_W_ABS), (2, LD_H_ABS), (1, LD_B_ABS)):
        while len(data) - off >= size:
            out.append((off, opcode, int.from_bytes(data[off:off + size], "big")))
            off += size
    return out


def program(channels: Iterable[str], clock: Optional[ClockGate] = None) -> bytes:
    """The filter (struct sock_filter array) passing what a process subscribed to `channels` reads."""
    p = _Program()
    names = sorted(set(channels) | ({clock.channel} if clock else set()))
    p.op(LD_W_ABS, UDP_HEADER)                       # the magic
    p.op(JEQ_K, LCM_SHORT_MAGIC, 1, 0)
    p.op(RET_K, ACCEPT)                               # not a short LCM message: LCM's to judge
    for i, name in enumerate(names):
        field = name.encode() + b"\x00"
        skip = f"next{i}"
        p.label(f"channel{i}")
        # Long enough to hold the name and its NUL, else it is not this channel (a load past
        # the end would end the program with a drop).
        p.op(LD_W_LEN)
        p.op(JGE_K, UDP_HEADER + LCM_HEADER + len(field), 0, skip)
        for off, opcode, value in _loads(field):
            p.op(opcode, UDP_HEADER + LCM_HEADER + off)
            p.op(JEQ_K, value, 0, skip)
        if clock is not None and name == clock.channel:
            _clock_rules(p, UDP_HEADER + LCM_HEADER + len(field), clock)
        else:
            p.op(RET_K, ACCEPT)
        p.label(skip)
    p.op(RET_K, DROP)
    return p.assemble()


def _clock_rules(p: _Program, data: int, gate: ClockGate) -> None:
    """After a SIM_CLOCK's channel matched: accept it only when the participant answers it."""
    # Too short to be a sim_clock_t: the participant counts it as undecodable.
    p.op(LD_W_LEN)
    p.op(JGE_K, data + CLOCK_SIZE, 0, "accept")
    p.op(LD_B_ABS, data + CLOCK_FINAL_TICK)
    p.op(JEQ_K, 0, 0, "accept")                       # the final tick: always answered
    p.op(LD_B_ABS, data + CLOCK_HONOURS)
    p.op(JEQ_K, 0, "accept", 0)                       # a plant that waits for every tick
    run_hi, run_lo = (gate.run_id >> 32) & 0xFFFFFFFF, gate.run_id & 0xFFFFFFFF
    p.op(LD_W_ABS, data + CLOCK_RUN_ID)
    p.op(JEQ_K, run_hi, 0, "accept")                  # another run's: the participant counts it
    p.op(LD_W_ABS, data + CLOCK_RUN_ID + 4)
    p.op(JEQ_K, run_lo, 0, "accept")
    ack_hi, ack_lo = (gate.last_ack_seq >> 32) & 0xFFFFFFFF, gate.last_ack_seq & 0xFFFFFFFF
    next_hi, next_lo = (gate.next_seq >> 32) & 0xFFFFFFFF, gate.next_seq & 0xFFFFFFFF
    p.op(LD_W_ABS, data + CLOCK_SEQ)                  # seq, high word (seq is >= 0: unsigned compares hold)
    p.op(JGT_K, next_hi, "accept", 0)
    p.op(JEQ_K, next_hi, 0, "clock_below")
    p.op(LD_W_ABS, data + CLOCK_SEQ + 4)
    p.op(JGE_K, next_lo, "accept", 0)
    p.label("clock_below")                            # before next_seq: only the last ack's tick
    p.op(LD_W_ABS, data + CLOCK_SEQ)
    p.op(JEQ_K, ack_hi, 0, "clock_drop")
    p.op(LD_W_ABS, data + CLOCK_SEQ + 4)
    p.op(JEQ_K, ack_lo, "accept", 0)
    p.label("clock_drop")
    p.op(RET_K, DROP)
    p.label("accept")
    p.op(RET_K, ACCEPT)


# Channel names our programs can match exactly: LCM takes a subscription as a regular expression,
# so one with a metacharacter may match other channels too, and is not filtered.
_PLAIN = re.compile(r"[A-Za-z0-9_\-/]+")


def plain(channel: str) -> bool:
    return bool(_PLAIN.fullmatch(channel))


PASS_ALL = struct.pack("=HBBI", RET_K, 0, 0, ACCEPT)  # a program that passes every datagram


def set_filter(fd: int, code: bytes) -> None:
    """Attaches the program `code` to the socket `fd` (replacing any earlier one)."""
    buf = ctypes.create_string_buffer(code)
    prog = struct.pack("@HP", len(code) // 8, ctypes.addressof(buf))
    s = socket.socket(fileno=os.dup(fd))
    try:
        s.setsockopt(socket.SOL_SOCKET, SO_ATTACH_FILTER, prog)
    finally:
        s.close()
