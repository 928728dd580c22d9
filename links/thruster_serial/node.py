"""The thruster serial bridge on the bus: AUV_THRUSTER_CMD in, servo lines out on a serial port,
AUV_HEARTBEAT with counters. Runs on the wall clock (a real link, not a lockstep participant).

Run id (docs/bus.md, *Run id*): with `--run-id` (or AUVSIM_RUN_ID), or once it has heard the first
AUVSIM_RUN or SIM_CLOCK, a command of another run id is not driven: it is counted as invalid in
the heartbeat, and the held commands stay."""
from __future__ import annotations

import math
import signal
import sys
import time
from typing import Protocol

import lcm

from auv import heartbeat_t, run_info_t, sim_clock_t, thruster_command_t
from auvbus.channels import AUV_HEARTBEAT, AUV_THRUSTER_CMD, AUVSIM_RUN, SIM_CLOCK, BusConfig
from auvbus.participant import InterruptedWait, heartbeat_msg
from auvbus.runid import run_id_accepted
from links.servo import ServoBridgeCore, Verdict

HEARTBEAT_PERIOD_S = 1.0
MAX_WAIT_S = 0.1  # longest LCM wait, so signals and deadlines are seen promptly


class Port(Protocol):
    def write(self, data: bytes) -> int | None: ...
    def close(self) -> None: ...


class ThrusterSerialNode:
    def __init__(self, name: str, bus: BusConfig, core: ServoBridgeCore, port: Port, port_label: str) -> None:
        self.name = name
        self.bus = bus
        self.core = core
        self.port = port
        self.port_label = port_label
        self.lc = lcm.LCM(bus.lcm_url)
        self.received = 0
        self.dropped = 0      # failed to decode
        self.write_errors = 0
        self.status_text = ""
        self._stop = False
        self._last_heartbeat = -math.inf
        self.run_id = bus.run_id  # 0: adopted from the first AUVSIM_RUN or SIM_CLOCK heard
        self.foreign = 0          # commands of another run id (counted in invalid too)
        self.lc.subscribe(bus.channel(AUV_THRUSTER_CMD), self._on_command)
        if not self.run_id:
            self.lc.subscribe(bus.channel(AUVSIM_RUN), lambda _c, d: self._adopt(run_info_t, d))
            self.lc.subscribe(bus.channel(SIM_CLOCK), lambda _c, d: self._adopt(sim_clock_t, d))

    def _adopt(self, msg_type, data: bytes) -> None:
        if self.run_id:
            return
        try:
            run_id = int(msg_type.decode(data).run_id)
        except Exception:  # noqa: BLE001 - not ours to count: only commands are this link's input
            return
        if run_id > 0:
            self.run_id = run_id

    # -- bus
    def _on_command(self, _ch: str, data: bytes) -> None:
        self.received += 1
        try:
            msg = thruster_command_t.decode(data)
        except Exception:  # noqa: BLE001 - any decode failure is a dropped message
            self.dropped += 1
            return
        if not run_id_accepted(self.run_id, msg.run_id):
            self.foreign += 1
            self.core.counters.invalid += 1
            if self.foreign <= 10:
                print(f"{self.name}: command of run id {msg.run_id} dropped (this run's: {self.run_id})",
                      file=sys.stderr)
            return
        verdict = self.core.offer(list(msg.names), list(msg.command), msg.utime)
        if verdict is not Verdict.ACCEPTED and self.core.counters.invalid <= 10:
            print(f"{self.name}: command dropped ({verdict.value}): names={list(msg.names)} "
                  f"commands={list(msg.command)}", file=sys.stderr)

    def heartbeat(self, state: int) -> None:
        c = self.core.counters
        text = (self.status_text or ("stale: all stop" if self.core.stale else "commanding")) + (
            f"; port={self.port_label} lines={c.lines} accepted={c.accepted} clamped={c.clamped} "
            f"all_stops={c.all_stops} stale_events={c.stale_events} write_errors={self.write_errors} "
            f"foreign={self.foreign}")
        hb = heartbeat_msg(self.name, self.core.last_utime, state, text, self.received, self.dropped, c.invalid)
        self.lc.publish(self.bus.channel(AUV_HEARTBEAT), hb.encode())
        self._last_heartbeat = time.monotonic()

    # -- serial
    def _write(self, line: str) -> None:
        try:
            self.port.write(line.encode("ascii"))
        except Exception:
            self.write_errors += 1
            raise

    def _sleep(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while not self._stop and time.monotonic() < end:
            time.sleep(min(0.05, max(0.0, end - time.monotonic())))

    def run(self, open_delay_s: float = 0.0) -> int:
        """Until SIGTERM/SIGINT (exit 0) or a serial write error (exit 4); all-stop on the way out."""
        def stop(_sig, _frm) -> None:
            self._stop = True
        signal.signal(signal.SIGTERM, stop)
        signal.signal(signal.SIGINT, stop)
        self.heartbeat(heartbeat_t.STATE_STARTING)
        rc = 0
        try:
            self._sleep(open_delay_s)
            self._write(self.core.start())
            self.heartbeat(heartbeat_t.STATE_RUNNING)
            was_stale = True
            wait = InterruptedWait(self.lc)
            while not self._stop:
                wait_s = min(MAX_WAIT_S, self.core.seconds_to_next_event(),
                             max(0.0, self._last_heartbeat + HEARTBEAT_PERIOD_S - time.monotonic()))
                if not wait.handle(max(1, int(math.ceil(wait_s * 1000.0)))):
                    continue
                for line in self.core.poll():
                    self._write(line)
                if self.core.stale != was_stale:
                    was_stale = self.core.stale
                    if was_stale:
                        print(f"{self.name}: no valid command for {self.core.stale_s:g} s: all stop",
                              file=sys.stderr)
                    self.heartbeat(heartbeat_t.STATE_RUNNING)
                elif time.monotonic() - self._last_heartbeat >= HEARTBEAT_PERIOD_S:
                    self.heartbeat(heartbeat_t.STATE_RUNNING)
        except Exception as e:  # noqa: BLE001 - a dead port is a fault, reported on the bus
            self.status_text = f"serial port {self.port_label}: {type(e).__name__}: {e}"
            print(f"{self.name}: {self.status_text}", file=sys.stderr)
            rc = 4
        finally:
            try:
                self._write(self.core.stop())
            except Exception as e:  # noqa: BLE001
                if rc == 0:
                    self.status_text = f"all-stop on exit failed: {type(e).__name__}: {e}"
                    print(f"{self.name}: {self.status_text}", file=sys.stderr)
                    rc = 4
            try:
                self.port.close()
            except Exception:  # noqa: BLE001
                pass
            self.heartbeat(heartbeat_t.STATE_FAULT if rc else heartbeat_t.STATE_DONE)
        return rc
