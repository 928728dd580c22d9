"""What the kernel socket filters pass (auvbus/socket_filter.py, and the plant's own), on a private
network namespace; prints JSON.

`python socket_filter_probe.py MODE [ARGS]`, MODE one of:
- program: a UDP socket with the Python filter of channels A, SIM_CLOCK and AUV_AUTOPILOT_STATUS
  and a SIM_CLOCK gate (run 77, last ack 10, next_seq 30); crafted datagrams are sent to it and
  the labels of those it receives are printed.
- participant: a LockstepParticipant reading AUV_NAV gets NAV, NOISE and SIM_CLOCK datagrams
  (its handler answers tick 0 with next_seq 20); prints what it handled and its socket's drop
  count (/proc/net/udp: the kernel's count of datagrams the filter refused).
- plant PLANT_CONFIG: the plant in lockstep with the probe as its only participant; while it
  waits for tick 0's ack, NOISE datagrams are sent; prints the plant socket's drop count, then
  acks every tick to the end and prints the plant's exit and the commands it accepted.
"""
from auvsim.isolation import isolate  # first: before anything starts a thread

URL, HOW = isolate("udpm://239.255.76.67:7667?ttl=0")

import json  # noqa: E402
import os  # noqa: E402
import socket  # noqa: E402
import struct  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import lcm  # noqa: E402

from auv import heartbeat_t, nav_t, sim_ack_t, sim_clock_t, thruster_command_t  # noqa: E402
from auvbus import socket_filter  # noqa: E402
from auvbus.channels import BusConfig  # noqa: E402
from auvbus.participant import LockstepParticipant  # noqa: E402

GROUP, PORT = "239.255.76.67", 7667
NOISE = 50


def short(channel: bytes, data: bytes, magic: bytes = b"LC02") -> bytes:
    """An LCM short-message datagram (LCM's UDP multicast protocol)."""
    return magic + struct.pack(">I", 1) + channel + b"\x00" + data


def clock(seq: int, run_id: int = 77, final: bool = False, honours: bool = True) -> bytes:
    c = sim_clock_t()
    c.utime, c.seq, c.run_id, c.control_period_us, c.mode = seq * 10000, seq, run_id, 10000, sim_clock_t.MODE_LOCKSTEP
    c.realtime_factor, c.final_tick, c.honours_next_seq = 0.0, final, honours
    return c.encode()


def socket_drops(pid: int, fds=None) -> int:
    """Drops of the UDP socket of process `pid` (among `fds`, default all) bound to PORT (its LCM
    receive socket): the kernel counts there what a socket filter refused."""
    inodes = set()
    for fd in fds if fds is not None else os.listdir(f"/proc/{pid}/fd"):
        try:
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    for line in open("/proc/net/udp").read().splitlines()[1:]:
        fields = line.split()
        if fields[9] in inodes and int(fields[1].split(":")[1], 16) == PORT:
            return int(fields[-1])
    raise SystemExit(f"no UDP socket of process {pid} on port {PORT}")


def program_mode() -> dict:
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    port = rx.getsockname()[1]
    gate = socket_filter.ClockGate("SIM_CLOCK", 77, last_ack_seq=10, next_seq=30)
    socket_filter.set_filter(rx.fileno(), socket_filter.program(["A", "AUV_AUTOPILOT_STATUS"], gate))
    cases = {
        "A": short(b"A", b"12345678"),
        "A empty": short(b"A", b""),
        "AB": short(b"AB", b"12345678"),
        "B": short(b"B", b"12345678"),
        "AUV_AUTOPILOT_STATUS": short(b"AUV_AUTOPILOT_STATUS", b"12345678"),
        "AUV_AUTOPILOT_STATU": short(b"AUV_AUTOPILOT_STATU", b"12345678"),
        "AUV_AUTOPILOT_STATUS2": short(b"AUV_AUTOPILOT_STATUS2", b"12345678"),
        "a fragment": short(b"B", b"12345678", magic=b"LC03"),
        "not LCM": b"hello, world",
        "clock 5": short(b"SIM_CLOCK", clock(5)),
        "clock 10 (last ack)": short(b"SIM_CLOCK", clock(10)),
        "clock 11": short(b"SIM_CLOCK", clock(11)),
        "clock 29": short(b"SIM_CLOCK", clock(29)),
        "clock 30 (next_seq)": short(b"SIM_CLOCK", clock(30)),
        "clock 2^32 + 5": short(b"SIM_CLOCK", clock(2**32 + 5)),
        "clock 12 final": short(b"SIM_CLOCK", clock(12, final=True)),
        "clock 12 every tick": short(b"SIM_CLOCK", clock(12, honours=False)),
        "clock 12 of run 78": short(b"SIM_CLOCK", clock(12, run_id=78)),
        "clock 12 of run 77 + 2^32": short(b"SIM_CLOCK", clock(12, run_id=77 + 2**32)),
        "clock too short": short(b"SIM_CLOCK", clock(12)[:-2]),
    }
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    for data in cases.values():
        tx.sendto(data, ("127.0.0.1", port))
    rx.settimeout(0.5)
    received = []
    by_data = {data: label for label, data in cases.items()}
    try:
        while len(received) < len(cases):
            received.append(by_data[rx.recv(65536)])
    except socket.timeout:
        pass
    return {"received": received}


def participant_mode() -> dict:
    handled = {"nav": 0, "ticks": []}

    def on_tick(c: sim_clock_t) -> None:
        handled["ticks"].append(c.seq)
        if c.seq == 0:
            p.answer_next(20)
    acks = []
    tx = lcm.LCM(URL)
    listener = lcm.LCM(URL)  # before the participant: its LCM self-test is not the participant's to drop
    listener.subscribe("SIM_ACK", lambda _c, d: acks.append(sim_ack_t.decode(d).seq))
    p = LockstepParticipant("probe", BusConfig(URL, run_id=77), on_tick)
    p.subscribe("AUV_NAV", nav_t, lambda _m: handled.__setitem__("nav", handled["nav"] + 1))
    nav = nav_t()
    nav.utime = 1
    for _ in range(NOISE):
        tx.publish("NOISE", b"12345678")
    for _ in range(5):
        tx.publish("AUV_NAV", nav.encode())
    # Tick 0 is acked with next_seq 20, so ticks 1 ... 19 are not answered; tick 0 comes again
    # (its ack was lost: it is answered again), then 20 ... 23, 23 the final tick.
    for seq in [0, *range(1, 20), 0, 20, 21, 22, 23]:
        tx.publish("SIM_CLOCK", clock(seq, final=seq == 23))
        if seq == 0:
            time.sleep(0.1)
            while p.lc.handle_timeout(50) > 0:
                pass
    deadline = time.monotonic() + 1.0
    while time.monotonic() < deadline:
        p.lc.handle_timeout(20)
        listener.handle_timeout(0)
    return {"handled": handled, "acks": acks, "drops": socket_drops(os.getpid(), [p.lc.fileno()])}


def plant_mode(config: str) -> dict:
    from auvsim.launcher import plant_binary
    lc = lcm.LCM(URL)
    clocks, state = [], {}
    lc.subscribe("SIM_CLOCK", lambda _c, d: clocks.append(sim_clock_t.decode(d)))
    env = {**os.environ, "AUVSIM_RUN_ID": "77"}
    plant = subprocess.Popen([str(plant_binary()), "--config", config, "--lcm-url", URL, "--participants", "probe"],
                             env=env, stderr=subprocess.PIPE, text=True)
    hb = heartbeat_t()
    hb.utime, hb.name, hb.pid, hb.state, hb.status_text = -1, "probe", os.getpid(), heartbeat_t.STATE_RUNNING, ""
    deadline = time.monotonic() + 20
    while not clocks and time.monotonic() < deadline:
        lc.publish("AUV_HEARTBEAT", hb.encode())
        lc.handle_timeout(100)
    before = socket_drops(plant.pid)
    for _ in range(NOISE):
        lc.publish("NOISE", b"12345678")
    time.sleep(0.2)
    state["drops"] = socket_drops(plant.pid) - before
    answered = -1
    while plant.poll() is None and time.monotonic() < deadline:
        for c in [c for c in clocks if c.seq > answered]:
            cmd = thruster_command_t()
            cmd.utime, cmd.seq, cmd.run_id, cmd.num_thrusters, cmd.names, cmd.command = \
                c.utime, c.seq, 77, 1, ["sway_fore"], [0.1]
            lc.publish("AUV_THRUSTER_CMD", cmd.encode())
            a = sim_ack_t()
            a.utime, a.seq, a.participant, a.run_id, a.next_seq, a.end_run = c.utime, c.seq, "probe", 77, 0, False
            lc.publish("SIM_ACK", a.encode())
            answered = c.seq
        lc.handle_timeout(20)
    stderr = plant.communicate(timeout=10)[1]
    state.update(exit=plant.returncode, ticks=answered + 1, stderr=stderr[-2000:])
    return state


def main() -> int:
    if "namespace" not in HOW:
        raise SystemExit(f"cannot isolate the bus here: {HOW}")
    mode = sys.argv[1]
    result = {"program": program_mode, "participant": participant_mode}.get(mode)
    print(json.dumps(result() if result else plant_mode(sys.argv[2])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
