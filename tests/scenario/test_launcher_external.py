"""An external plant (a process of one's own, docs/external.md) judged by the launcher:
one that ends before duration_s fails the run, naming it; one that ignores end_run does not keep
the run going past the mission's end, and the outcome says so.

The plant is this file run as a script (below): written from docs/external.md, docs/bus.md and the message types,
it learns the run id and the lockstep participants from AUVSIM_RUN, waits for their heartbeats,
then ticks a vehicle that does not move. It starts `auvsim run --lcm-url` beside itself in a
network namespace of its own."""
from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

HERE = Path(__file__).resolve().parent


def _probe(scenario: Path, runs_dir: Path, out: Path, *extra: str, timeout_s: float = 180.0) -> dict:
    p = subprocess.run([sys.executable, str(Path(__file__)), str(scenario), str(runs_dir), str(out), *extra],
                       capture_output=True, text=True, timeout=timeout_s, stdin=subprocess.DEVNULL)
    assert p.returncode == 0 and out.exists(), f"probe exited {p.returncode}\n{p.stdout}\n{p.stderr}"
    result = json.loads(out.read_text())
    result["metrics"] = json.loads((Path(result["run_dir"]) / "metrics.json").read_text())
    return result


def _external(spec: dict) -> dict:
    spec = copy.deepcopy(spec)
    spec.setdefault("processes", {})["plant"] = "external"
    return spec


def test_an_external_plant_that_ends_early_fails_the_run(tmp_path):
    """Final tick at 3 s of a 9 s scenario: failed, naming the external plant, the time it ended
    and the end expected; the same plant running to duration_s (final tick at utime = duration_s)
    completes."""
    from conftest import scenario
    path = tmp_path / "early.yaml"
    path.write_text(yaml.safe_dump(_external(scenario("early", 9.0, commands={"stern": 0.2})), sort_keys=False))
    early = _probe(path, tmp_path / "runs", tmp_path / "early.json", "--end-at-s", "3")
    assert early["launcher_exit"] == 1
    m = early["metrics"]
    assert m["status"] == "failed"
    assert m["reason"].startswith("the external plant ended at t = 3 s, before the expected end at duration_s = 9 s")
    full = _probe(path, tmp_path / "runs", tmp_path / "full.json")
    assert full["launcher_exit"] == 0, full["metrics"]["reason"]
    assert full["metrics"]["status"] == "ok" and full["metrics"]["sim_time_s"] == pytest.approx(9.0)
    assert full["run_id"] == full["metrics"]["run_id"]  # the plant took the run id from AUVSIM_RUN


def test_an_external_plant_that_ignores_end_run_ends_at_the_mission_end(tmp_path):
    """A mission whose dive cannot make its 2 s leg timeout (the plant's vehicle does not move)
    fails at about 2 s, and the mission planner's ack carries end_run. A plant that ticks on regardless:
    the launcher stops its processes at the mission's end (the log ends within a few ticks of it,
    not at duration_s = 120 s), and the outcome says the plant did not honour end_run. The same
    plant honouring end_run: the mission's own failure, without that remark."""
    from conftest import shipped
    spec = _external(shipped("poi_survey_known"))
    spec["name"], spec["duration_s"] = "ignores_end_run", 120
    spec["mission"]["leg_timeout"] = {"fixed_s": 2.0, "scale": 0.0}
    spec.pop("success", None)
    path = tmp_path / "mission.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    started = time.monotonic()
    ignored = _probe(path, tmp_path / "runs", tmp_path / "ignored.json", "--ignore-end-run")
    m = ignored["metrics"]
    assert ignored["launcher_exit"] == 1
    assert m["status"] == "failed" and m["reason"].startswith("the external plant did not honour end_run"), m["reason"]
    end_s = ignored["mission_end_s"]
    assert end_s is not None and end_s < 10.0
    # The log ends at the mission's end: the launcher's processes answered at most the tick after
    # end_run and one more before they were stopped (0.05 s ticks; 1 s of margin for the ticks the
    # plant sent before the launcher saw the late one).
    assert m["sim_time_s"] <= end_s + 1.0, (m["sim_time_s"], end_s)
    assert ignored["last_seq_sent"] * 0.05 < 60.0  # the plant did not get to run its course
    assert time.monotonic() - started < 120.0
    honoured = _probe(path, tmp_path / "runs", tmp_path / "honoured.json")
    assert honoured["launcher_exit"] == 1
    assert honoured["metrics"]["reason"].startswith("mission failed: dive:"), honoured["metrics"]["reason"]
    assert "end_run" not in honoured["metrics"]["reason"]


def test_a_run_ticked_on_navigation_ends_at_duration_s(tmp_path):
    """A vehicle without a clock (tick_on: nav) whose time runs 2x the wall clock and whose
    heartbeat comes every 2 s of wall time, one of them just before duration_s: the run ends on
    the navigation stamped duration_s, not at the next heartbeat 4 s of its time later. Allowance:
    the launcher stops its processes within 0.5 s of wall time (1 s of the vehicle's time)."""
    from conftest import scenario
    spec = _external(scenario("nav_ticked", 10.0, commands={"stern": 0.2}))
    spec["clock"]["mode"] = "realtime"
    spec["processes"].update({"tick_on": "nav", "external_timeout_s": 10.0})
    path = tmp_path / "nav.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    r = _probe(path, tmp_path / "runs", tmp_path / "nav.json", "--nav-only")
    assert r["launcher_exit"] == 0, r["metrics"]["reason"]
    from auvbus.eventlog import read_log
    log = read_log(Path(r["run_dir"]) / "bus.lcmlog", ["AUV_THRUSTER_CMD"], run_id=0)
    last = max(c.utime for c in log["AUV_THRUSTER_CMD"]) * 1e-6
    assert 10.0 - 0.05 <= last <= 10.0 + 1.0, last


# --------------------------------------------------------------------------------- the plant

def main(argv: list[str]) -> int:
    from auvsim.isolation import isolate  # first: the namespace before any thread
    from auvbus.channels import DEFAULT_LCM_URL
    url, _ = isolate(DEFAULT_LCM_URL)
    import lcm
    from auv import heartbeat_t, nav_t, run_info_t, sim_ack_t, sim_clock_t

    scenario, runs_dir, out = argv[0], argv[1], Path(argv[2])
    end_at_s = float(argv[argv.index("--end-at-s") + 1]) if "--end-at-s" in argv else None
    ignore_end_run = "--ignore-end-run" in argv
    lc = lcm.LCM(url)
    info: list = []
    alive: set[str] = set()
    acks: dict[int, set[str]] = {}
    end_requested: list[int] = []

    def on_info(_c, data):
        info.append(run_info_t.decode(data))

    def on_heartbeat(_c, data):
        alive.add(heartbeat_t.decode(data).name)

    def on_ack(_c, data):
        a = sim_ack_t.decode(data)
        if info and a.run_id in (info[-1].run_id, 0):
            acks.setdefault(a.seq, set()).add(a.participant)
            if a.end_run:
                end_requested.append(a.seq)

    lc.subscribe("AUVSIM_RUN", on_info)
    lc.subscribe("AUV_HEARTBEAT", on_heartbeat)
    lc.subscribe("SIM_ACK", on_ack)

    def heartbeat(state: int, utime: int) -> None:
        hb = heartbeat_t()
        hb.utime, hb.name, hb.pid, hb.state, hb.status_text = utime, "plant", os.getpid(), state, "probe"
        lc.publish("AUV_HEARTBEAT", hb.encode())

    launcher = subprocess.Popen([sys.executable, "-m", "auvsim.cli", "run", scenario, "--runs-dir", runs_dir,
                                 "--lcm-url", url, "--quiet", "--print-run-dir", "--recorder", "none"],
                                stdout=subprocess.PIPE, text=True)
    result: dict = {"mission_end_s": None, "last_seq_sent": -1}

    def finish() -> int:
        stdout, _ = launcher.communicate(timeout=90)
        result.update(launcher_exit=launcher.returncode, run_dir=(stdout.strip().splitlines() or [""])[-1],
                      run_id=info[-1].run_id if info else 0)
        out.write_text(json.dumps(result))
        return 0

    deadline = time.monotonic() + 90.0
    last_beat = 0.0
    while not (info and set(info[-1].participants) <= alive):
        if time.monotonic() > deadline or launcher.poll() is not None:
            return finish()
        if time.monotonic() - last_beat > 0.5:
            heartbeat(heartbeat_t.STATE_STARTING, -1)
            last_beat = time.monotonic()
        lc.handle_timeout(50)
    run = info[-1]
    period_us = run.control_period_us
    if "--nav-only" in argv:  # no clock: navigation at 2x the wall clock, until the launcher is done
        start, seq = time.monotonic(), 0
        while launcher.poll() is None and seq * period_us < run.duration_us + 20_000_000:
            nav = nav_t()
            nav.utime, nav.valid = seq * period_us, 63
            nav.position_ned, nav.depth, nav.altitude = [0.0, 0.0, 1.0], 1.0, 19.0
            nav.rpy, nav.velocity_body, nav.angular_velocity_body = [0.0] * 3, [0.0] * 3, [0.0] * 3
            lc.publish("AUV_NAV", nav.encode())
            # A heartbeat every 2 s of wall time, and one just before duration_s.
            if time.monotonic() - last_beat >= 2.0 or nav.utime == run.duration_us - period_us:
                heartbeat(heartbeat_t.STATE_RUNNING, nav.utime)
                last_beat = time.monotonic()
            seq += 1
            while time.monotonic() < start + seq * period_us * 1e-6 / 2.0:
                lc.handle_timeout(1)
        result["last_seq_sent"] = seq - 1
        return finish()
    last_seq = round((min(end_at_s * 1e6, run.duration_us) if end_at_s else run.duration_us) / period_us)
    seq = 0
    while True:
        final = seq == last_seq or (not ignore_end_run and bool(end_requested) and seq == end_requested[0] + 1)
        clock = sim_clock_t()
        clock.utime, clock.seq, clock.run_id, clock.control_period_us = seq * period_us, seq, run.run_id, period_us
        clock.mode, clock.realtime_factor, clock.final_tick = sim_clock_t.MODE_LOCKSTEP, 0.0, final
        nav = nav_t()
        nav.utime, nav.valid = clock.utime, 63
        nav.position_ned, nav.depth, nav.altitude = [0.0, 0.0, 1.0], 1.0, 19.0
        nav.rpy, nav.velocity_body, nav.angular_velocity_body = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        lc.publish("AUV_NAV", nav.encode())
        lc.publish("SIM_CLOCK", clock.encode())
        result["last_seq_sent"] = seq
        if end_requested and result["mission_end_s"] is None:
            result["mission_end_s"] = end_requested[0] * period_us * 1e-6
        resent = time.monotonic()
        while not set(run.participants) <= acks.get(seq, set()):
            if launcher.poll() is not None or time.monotonic() > deadline + 120.0:
                return finish()  # the launcher has ended the run (or stopped its processes)
            if time.monotonic() - last_beat > 0.5:
                heartbeat(heartbeat_t.STATE_RUNNING, clock.utime)
                last_beat = time.monotonic()
            if time.monotonic() - resent > 1.0:
                lc.publish("SIM_CLOCK", clock.encode())
                resent = time.monotonic()
            lc.handle_timeout(20)
        if final:
            heartbeat(heartbeat_t.STATE_DONE, clock.utime)
            return finish()
        seq += 1


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    sys.exit(main(sys.argv[1:]))
