"""Runs as a whole: determinism, the plant's watchdog, log completeness, no process left behind
after a run or after Ctrl-C."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import time
from pathlib import Path

import lcm
import numpy as np
import pytest

from conftest import PROGRAMS, RUN_TIMEOUT_S, KnownVehicle, ScenarioRunner, process_left, scenario

SWAY_PAIR = {"sway_fore": 0.5, "sway_aft": 0.5}


# ----------------------------------------------------------------------------- determinism

NOISY_SENSORS = {  # noise and quantization on every measured quantity
    "position": {"sample_period_s": 0.05, "delay_s": 0.1, "resolution_m": 0.01, "noise_std_m": 0.05},
    "depth": {"resolution_m": 0.01, "noise_std_m": 0.02},
    "altitude": {"resolution_m": 0.01, "noise_std_m": 0.02},
    "attitude": {"resolution_deg": 0.1, "noise_std_deg": 0.2},
    "heading": {"resolution_deg": 0.6, "noise_std_deg": 0.5},
    "velocity": {"resolution_m_s": 0.001, "noise_std_m_s": 0.01},
    "angular_velocity": {"resolution_deg_s": 0.01, "noise_std_deg_s": 0.05},
}


def test_same_seed_gives_bit_identical_logs_and_another_seed_other_measurements(runner):
    """Two runs of one scenario and seed, side by side (so under load), give byte-identical
    AUV_STATE and AUV_NAV streams; another seed changes AUV_NAV but not the ground truth (open
    loop: the noise never reaches the physics). Also checks that noise and quantization are on."""
    def spec(seed: int) -> dict:
        return scenario("determinism", 5.0, commands={**SWAY_PAIR, "stern": 0.3}, seed=seed, sensors=NOISY_SENSORS)

    paths = [runner.write(spec(7), "seed7_a.yaml"), runner.write(spec(7), "seed7_b.yaml"),
             runner.write(spec(8), "seed8.yaml")]
    a, b, c = runner.run_files(paths)

    assert len(a.raw("AUV_STATE")) == len(a.raw("AUV_NAV")) == 101
    assert a.raw("AUV_STATE") == b.raw("AUV_STATE")
    assert a.raw("AUV_NAV") == b.raw("AUV_NAV")
    nav_a, nav_c = a.raw("AUV_NAV"), c.raw("AUV_NAV")
    assert len(nav_a) == len(nav_c)
    assert sum(x != y for x, y in zip(nav_a, nav_c)) > 0.9 * len(nav_a)
    assert a.raw("AUV_STATE") == c.raw("AUV_STATE")

    # The sensor model is really on: the true depth is constant (neutral, no heave thrust), the
    # measured one is quantized to 1 cm and scattered with std 0.02 m (+ quantization, 20 %).
    truth = {s.utime: s.position_ned[2] for s in a.states}
    assert max(truth.values()) - min(truth.values()) < 1e-9
    depth = np.array([n.depth for n in a.log["AUV_NAV"]])
    assert np.allclose(depth / 0.01, np.round(depth / 0.01), atol=1e-6)
    err = depth - truth[0]
    assert np.std(err) == pytest.approx(math.hypot(0.02, 0.01 / math.sqrt(12)), rel=0.2)


# ----------------------------------------------------------------------------- watchdog

def test_watchdog_zeroes_thrust_when_commands_stop(runner):
    """The commander stops publishing after stop_commands_after_s; once watchdog_timeout_s has
    passed without a command the plant holds every thruster at zero and says so. Before that:
    not tripped, thrust = slope * c exactly (no lag). Allowance: one control period to notice
    plus one to publish."""
    stop_s, timeout_s, dt = 2.0, 0.5, 0.05
    vehicle = KnownVehicle()
    spec = scenario("watchdog", 4.0, vehicle, commands=SWAY_PAIR, control_period_s=dt, watchdog_timeout_s=timeout_s)
    spec["open_loop"]["stop_commands_after_s"] = stop_s
    run = runner.run(spec)

    states = run.log["AUV_THRUSTER_STATE"]
    assert len(states) == round(4.0 / dt) + 1
    index = {n: i for i, n in enumerate(states[0].names)}
    commanded = vehicle.tunnel_slope_n * SWAY_PAIR["sway_fore"]
    before = [s for s in states if s.utime * 1e-6 < stop_s + timeout_s - 1e-9]
    assert not before[0].watchdog_tripped  # t = 0, before the first command: counted from the start
    after = [s for s in states if s.utime * 1e-6 >= stop_s + timeout_s + 2 * dt - 1e-9]
    assert len(before) > 0.5 * (stop_s + timeout_s) / dt and len(after) > 0.5 / dt
    for s in before:
        assert not s.watchdog_tripped, f"tripped at t = {s.utime * 1e-6} s"
        for name in SWAY_PAIR:
            if s.utime > 0:  # the first command acts from the step after tick 0
                assert s.thrust[index[name]] == pytest.approx(commanded, rel=1e-12)
    for s in after:
        assert s.watchdog_tripped, f"not tripped at t = {s.utime * 1e-6} s"
        assert all(t == 0.0 for t in s.thrust) and all(c == 0.0 for c in s.command_applied)
    # The last command accepted is the commander's last one, just before stop_commands_after_s.
    assert stop_s - dt - 1e-9 <= states[-1].last_command_utime * 1e-6 < stop_s


# ----------------------------------------------------------------------------- a finished run

FINISHED_DURATION_S, FINISHED_PERIOD_S = 3.0, 0.01


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """One short open-loop run at 100 Hz control, shared by the tests of a finished run."""
    runner = ScenarioRunner(tmp_path_factory.mktemp("finished"))
    return runner.run(scenario("finished", FINISHED_DURATION_S, commands=SWAY_PAIR,
                               control_period_s=FINISHED_PERIOD_S))


def test_log_holds_every_tick(finished_run):
    """duration / control period + 1 AUV_STATE messages (tick 0 and the final tick included),
    utime steps exactly one control period; the other per-tick channels match."""
    n = round(FINISHED_DURATION_S / FINISHED_PERIOD_S) + 1
    period_us = round(FINISHED_PERIOD_S * 1e6)
    utimes = [s.utime for s in finished_run.states]
    assert len(utimes) == n
    assert utimes[0] == 0 and all(b - a == period_us for a, b in zip(utimes, utimes[1:]))
    for channel in ("AUV_NAV", "AUV_THRUSTER_STATE", "SIM_CLOCK"):
        assert [m.utime for m in finished_run.log[channel]] == utimes, channel
    clock = finished_run.log["SIM_CLOCK"]
    assert [c.seq for c in clock] == list(range(n)) and clock[-1].final_tick


def test_no_process_left_after_a_run(finished_run):
    """metrics.json names every child with its pid; after the launcher exits none is alive."""
    pids = finished_run.child_pids()
    assert set(pids) == {"logger", "open_loop", "plant"}
    left = {name: process_left(pid, PROGRAMS[name]) for name, pid in pids.items()}
    assert not any(left.values()), left


def test_every_process_exits_with_status_0_after_a_run(finished_run):
    """A run that finished: the launcher says ok and each child ended with exit status 0."""
    assert finished_run.metrics["status"] == "ok"
    statuses = {name: p["exit_status"] for name, p in finished_run.metrics["processes"].items()}
    assert statuses == {name: 0 for name in statuses}


# ----------------------------------------------------------------------------- Ctrl-C

@pytest.fixture(scope="module")
def interrupted_run(tmp_path_factory):
    """A long run (30 min of simulated time, far beyond the wait) stopped with SIGINT once the
    plant reports progress."""
    runner = ScenarioRunner(tmp_path_factory.mktemp("interrupted"))
    return runner.interrupt(scenario("interrupted", 1800.0, commands=SWAY_PAIR, control_period_s=0.01))


def test_ctrl_c_stops_the_run_and_leaves_a_readable_log(interrupted_run):
    """SIGINT to the launcher: it exits non-zero within 20 s, metrics.json says failed because
    of the interruption, no child is left, and bus.lcmlog reads to its end with AUV_STATE in it."""
    run, took_s = interrupted_run
    assert run.returncode != 0
    assert took_s < 20.0
    assert run.metrics["status"] == "failed"
    assert "interrupt" in run.metrics["reason"].lower()
    pids = run.child_pids()
    assert set(pids) == {"logger", "open_loop", "plant"}
    left = {name: process_left(pid, PROGRAMS[name]) for name, pid in pids.items()}
    assert not any(left.values()), left
    events = 0
    log = lcm.EventLog(str(run.log_path), "r")
    for _ in log:  # raises on a truncated or corrupt event
        events += 1
    log.close()
    states = run.states
    assert events > 0 and len(states) > 10
    utimes = [s.utime for s in states]
    assert all(b - a == 10_000 for a, b in zip(utimes, utimes[1:])), "a tick is missing from the log"


def test_ctrl_c_ends_the_plant_and_the_logger_cleanly(interrupted_run):
    """After SIGINT the plant publishes its final tick and exits 0 (stopped on request, not a
    fault), and the logger drains its socket and closes the log with exit 0 (not 4, I/O error):
    the log ends with the final tick. The commander may end by the launcher's SIGTERM."""
    run, _ = interrupted_run
    statuses = {name: p["exit_status"] for name, p in run.metrics["processes"].items()}
    assert statuses["plant"] == 0 and statuses["logger"] == 0, statuses
    assert statuses["open_loop"] in (0, -signal.SIGTERM), statuses
    clock = run.log["SIM_CLOCK"]
    assert clock and clock[-1].final_tick


def test_realtime_mode_is_paced_by_the_wall_clock(runner):
    """Real-time mode at factor 5: every tick is there and the clock says REALTIME, and the run
    cannot be faster than the pacing allows (wall >= sim / 5; a lower bound only, so machine load
    cannot make it fail)."""
    duration_s, factor = 2.0, 5.0
    spec = scenario("realtime_pacing", duration_s, commands={"stern": 0.2}, control_period_s=0.05)
    spec["clock"].update({"mode": "realtime", "realtime_factor": factor})
    run = runner.run(spec)
    assert run.returncode == 0
    clocks = run.log["SIM_CLOCK"]
    assert [c.seq for c in clocks] == list(range(round(duration_s / 0.05) + 1))
    assert all(c.mode == 1 and c.realtime_factor == factor for c in clocks)  # sim_clock_t.MODE_REALTIME
    assert run.metrics["wall_time_s"] >= duration_s / factor
    # The plant's timing report: one period between consecutive ticks, each tick started at or
    # after its instant (the loop sleeps up to it), percentiles in order, and a detail row per
    # missed tick (a period longer than two nominal ones).
    timing = run.metrics["clock_timing"]
    assert timing["mode"] == "realtime" and timing["realtime_factor"] == factor
    assert timing["periods"] == len(clocks) - 1
    assert timing["wall_period_ms"] == pytest.approx(1e3 * 0.05 / factor)
    for key in ("period_deviation_ms", "start_late_ms", "tick_work_ms"):
        assert 0.0 <= timing[key]["p50"] <= timing[key]["p99"] <= timing[key]["max"], (key, timing[key])
    assert len(timing["missed_tick_detail"]) == min(timing["missed_ticks"], 50)
    assert all(m["period_ms"] > 2 * timing["wall_period_ms"] for m in timing["missed_tick_detail"])
    assert 0 <= timing["missed_ticks_with_cpu_steal"] <= timing["missed_ticks"]


def _run_watching(runner, spec: dict, sample, period_s: float) -> tuple[Path, dict]:
    """Runs `spec` (it must succeed) while collecting `sample(launcher pid)` (a dict) every
    period_s: the run folder and everything sampled."""
    proc = subprocess.Popen(runner.argv(runner.write(spec)), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, text=True)
    seen: dict = {}
    deadline = time.monotonic() + RUN_TIMEOUT_S
    try:
        while proc.poll() is None and time.monotonic() < deadline:
            seen.update(sample(proc.pid))
            time.sleep(period_s)
    finally:
        out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    return Path(out.strip().splitlines()[-1]), seen


def _plant_threads(parent_pid: int) -> dict[int, tuple[int, str]]:
    """Thread id -> (scheduling policy, Cpus_allowed_list) of each thread of the plant_mujoco
    child of a process; empty while there is none."""
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            if int(fields[1]) != parent_pid or not (stat.parent / "exe").resolve().name == "plant_mujoco":
                continue
            threads = {}
            for task in (stat.parent / "task").iterdir():
                policy = int((task / "stat").read_text().rsplit(")", 1)[1].split()[38])
                status = (task / "status").read_text()
                cpus = next(line.split()[1] for line in status.splitlines() if line.startswith("Cpus_allowed_list"))
                threads[int(task.name)] = (policy, cpus)
            return threads
        except (OSError, IndexError, ValueError):
            continue  # exited meanwhile
    return {}


@pytest.mark.parametrize("keep_awake", [True, False])
def test_realtime_mode_keeps_the_loop_cpu_awake(runner, keep_awake, own_claims):
    """clock.keep_cpu_awake (the default): the plant's tick loop is pinned to its highest allowed
    CPU with a SCHED_IDLE thread there that keeps it from halting (seen in /proc while it runs),
    and timing.json names that CPU; without it, no thread is pinned and none is SCHED_IDLE."""
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one CPU only: every thread is on it")
    spec = scenario(f"keep_awake_{keep_awake}", 3.0, commands={"stern": 0.2}, control_period_s=0.01)
    spec["clock"].update({"mode": "realtime", "realtime_factor": 1.0, "keep_cpu_awake": keep_awake})
    run_dir, seen = _run_watching(runner, spec, _plant_threads, 0.05)
    timing = json.loads((run_dir / "timing.json").read_text())
    assert timing["keep_cpu_awake"] is keep_awake
    # what the plant was granted: as root, SCHED_FIFO and locked memory
    assert {timing["sched_fifo"], timing["memory_locked"]} <= {True, False}
    if os.geteuid() == 0:
        assert timing["sched_fifo"] and timing["memory_locked"]
    idle = [cpus for policy, cpus in seen.values() if policy == os.SCHED_IDLE]
    allowed = sorted(os.sched_getaffinity(0))
    if keep_awake:
        assert timing["loop_cpu"] == allowed[-1]
        assert idle == [str(allowed[-1])], seen
        # and the tick loop (SCHED_FIFO where permitted) with it, alone among the other threads
        pinned = [policy for policy, cpus in seen.values() if policy != os.SCHED_IDLE and cpus == str(allowed[-1])]
        assert len(pinned) == 1, seen
    else:
        assert seen, "the plant's threads were never seen"
        assert timing["loop_cpu"] is None
        assert idle == [], seen
        assert all(_cpu_set(cpus) == set(allowed) for _, cpus in seen.values()), seen  # none pinned


def test_summary_plot_is_written_and_not_blank(runner):
    """Every run leaves summary.png (thesis fig. 3.19 style): a real PNG with drawn content, not a
    blank canvas (many distinct colours, and a spread of pixel values)."""
    import matplotlib.image as mpimg

    run = runner.run(scenario("summary_plot", 2.0, commands={"sway_fore": 0.5, "sway_aft": 0.5}))
    png = run.run_dir / "summary.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = mpimg.imread(png)
    assert image.shape[0] > 500 and image.shape[1] > 500
    pixels = image[..., :3].reshape(-1, 3)
    assert len(np.unique(np.round(pixels * 255).astype(int), axis=0)) > 50
    assert pixels.std() > 0.05


def _children_cpus(parent_pid: int) -> dict[str, tuple[str, int]]:
    """Name (argv[0] or the -m module) -> (Cpus_allowed_list, scheduling policy) of the running
    children of a process."""
    found = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            if int(fields[1]) != parent_pid:  # fields[1] is the parent pid
                continue
            argv = (stat.parent / "cmdline").read_bytes().split(b"\0")
            status = (stat.parent / "status").read_text()
        except (OSError, IndexError, ValueError):
            continue  # exited meanwhile
        name = argv[2].decode() if len(argv) > 2 and argv[1] == b"-m" else Path(argv[0].decode()).name
        cpus = next(line.split()[1] for line in status.splitlines() if line.startswith("Cpus_allowed_list"))
        found[name] = (cpus, int(fields[38]))  # /proc/<pid>/stat field 41 is the policy
    return found


@pytest.mark.parametrize("setting", ["one", "any"])
def test_lockstep_processes_run_on_one_cpu(runner, setting, own_claims):
    """clock.lockstep_cpus 'one' (the default) confines every process of a lockstep run to the
    launcher's highest-numbered CPU, as seen in /proc while they run; 'any' leaves them where the
    scheduler puts them. metrics.json records which. Either way they run SCHED_BATCH."""
    allowed = sorted(os.sched_getaffinity(0))
    if setting == "one" and len(allowed) < 2:
        pytest.skip("one CPU only: nothing to confine")
    spec = scenario(f"cpus_{setting}", 30.0, commands={"stern": 0.1}, control_period_s=0.005)
    spec["clock"]["lockstep_cpus"] = setting
    run_dir, seen = _run_watching(runner, spec, _children_cpus, 0.01)
    # Only the run's programs: a child caught between fork and exec still shows the launcher's
    # command line and affinity.
    policies = {name: policy for name, (_, policy) in seen.items()}
    seen = {name: cpus for name, (cpus, _) in seen.items() if name in ("plant_mujoco", "bus_logger", "open_loop")}
    assert len(seen) == 3, seen
    assert all(policies[name] == os.SCHED_BATCH for name in seen), policies
    cpus = json.loads((run_dir / "metrics.json").read_text())["cpus"]
    if setting == "one":
        assert set(seen.values()) == {str(allowed[-1])}, seen
        assert cpus == [allowed[-1]]
    else:
        assert all(_cpu_set(v) == set(allowed) for v in seen.values()), seen
        assert cpus == "any"


def _cpu_set(cpus_allowed_list: str) -> set[int]:
    """'0-1,3' -> {0, 1, 3}"""
    out: set[int] = set()
    for part in cpus_allowed_list.split(","):
        low, _, high = part.partition("-")
        out.update(range(int(low), int(high or low) + 1))
    return out


@pytest.fixture
def own_claims(tmp_path, monkeypatch) -> None:
    """CPU claims of this test alone: a private XDG_RUNTIME_DIR (the launcher it starts inherits
    it), so runs of other tests on the machine neither take nor hold the CPUs it claims."""
    xdg = tmp_path / "xdg"
    xdg.mkdir(mode=0o700)
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(xdg))


def test_runs_side_by_side_take_different_cpus(runner, own_claims):
    """A lockstep run takes the highest CPU no other run has claimed: with the highest held (as
    by a run beside it), a run goes to the next one."""
    import fcntl

    from auvsim.launcher import open_cpu_claim

    allowed = sorted(os.sched_getaffinity(0))
    if len(allowed) < 2:
        pytest.skip("one CPU only: nothing to confine")
    with open_cpu_claim(allowed[-1]) as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        run = runner.run(scenario("cpu_taken", 0.5, commands={"stern": 0.1}))
    assert run.metrics["cpus"] == [allowed[-2]]


def test_a_realtime_run_keeps_a_cpu_no_other_run_has_claimed_awake(runner, own_claims):
    """With the highest CPU claimed (as by a run beside it), a real-time run pins its tick loop
    to the next one; with every CPU claimed it pins nothing and keeps nothing awake."""
    import fcntl

    from auvsim.launcher import open_cpu_claim

    allowed = sorted(os.sched_getaffinity(0))
    if len(allowed) < 2:
        pytest.skip("one CPU only: nothing to choose")
    spec = scenario("realtime_cpu_taken", 0.5, commands={"stern": 0.1})
    spec["clock"].update({"mode": "realtime", "realtime_factor": 5.0})
    held = [open_cpu_claim(cpu) for cpu in allowed]
    try:
        fcntl.flock(held[-1], fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert runner.run(spec).metrics["clock_timing"]["loop_cpu"] == allowed[-2]
        for claim in held[:-1]:
            fcntl.flock(claim, fcntl.LOCK_EX | fcntl.LOCK_NB)
        timing = runner.run(spec).metrics["clock_timing"]
        assert timing["loop_cpu"] is None and timing["keep_cpu_awake"] is False
    finally:
        for claim in held:
            claim.close()


def test_without_any_command_the_watchdog_trips_once_the_timeout_has_passed_since_the_start(runner):
    """No commander at all: thrust is zero throughout; the watchdog counts from t = 0, so it is
    not tripped up to watchdog_timeout_s and tripped after it (a thruster state reports the
    decision taken at the start of the period that led to it: one period later)."""
    timeout_s, dt = 0.5, 0.05
    run = runner.run(scenario("no_commander", 1.5, control_period_s=dt, watchdog_timeout_s=timeout_s))
    states = run.log["AUV_THRUSTER_STATE"]
    assert all(t == 0.0 for s in states for t in s.thrust)
    assert [s.watchdog_tripped for s in states] == [s.utime * 1e-6 > timeout_s + dt + 1e-9 for s in states]


# ----------------------------------------------------------------------------- the seabed

def test_a_sinking_hull_lands_on_the_seabed_at_the_closed_form_time_and_rests_on_it(runner):
    """The hull collides with the seabed (MuJoCo contact). 10 N heavier than water, level, from
    rest at 5 m with the seabed at 6 m and a 0.2 m hull (gavia_tested.yaml): heave obeys
    (m + |Z_wdot|) w' = 10 N - 12 N s/m w, so the depth is z0 + v_T (t - tau (1 - exp(-t / tau)))
    with v_T = 10 / 12 m/s and tau = 122.6 / 12 s, and the hull's bottom (z + 0.1 m) reaches 6 m
    when that gain is 0.9 m: metrics.json seabed_contact reports it within one period. Then it
    rests with its CG at 6 - 0.1 m (the soft contact gives way by less than 1 mm), level, still."""
    vehicle = KnownVehicle(net_buoyancy_n=-10.0)
    dt = 0.05
    spec = scenario("sinks_to_seabed", 20.0, vehicle, control_period_s=dt, depth_m=5.0)
    spec["environment"]["seabed_depth_m"] = 6.0
    run = runner.run(spec)
    v_t, tau = 10.0 / 12.0, vehicle.total(2) / 12.0

    def sunk(t: float) -> float:
        return v_t * (t - tau * (1.0 - math.exp(-t / tau)))

    low, high = 0.0, 20.0
    for _ in range(60):
        low, high = ((low + high) / 2, high) if sunk((low + high) / 2) < 0.9 else (low, (low + high) / 2)
    contact = run.metrics["seabed_contact"]
    assert run.metrics["status"] == "ok"
    assert 0.0 <= contact["first_time_s"] - low < dt + 1e-9, (contact, low)
    assert contact["max_penetration_m"] < 0.005
    last = run.states[-1]
    assert last.position_ned[2] == pytest.approx(6.0 - 0.1, abs=1e-3)
    assert abs(last.velocity_body[2]) < 1e-4 and abs(last.rpy[1]) < 1e-4


@pytest.mark.parametrize("stern_thrust_n", [3.0, 20.0])
def test_on_the_seabed_friction_holds_a_push_below_mu_n_and_brakes_one_above_it(runner, stern_thrust_n):
    """Resting on the seabed, 10 N heavier than water, friction 0.5: the seabed carries the 10 N,
    so sliding friction is 5 N. A 3 N push along the hull does not move it (static friction);
    20 N slides it at the speed where 20 - 5 N balances the surge damping 9 N s/m: 15 / 9 m/s
    (time constant (63 + 6.3) / 9 = 7.7 s: 0.3 % short after 45 s of sliding)."""
    vehicle = KnownVehicle(net_buoyancy_n=-10.0)
    spec = scenario("seabed_friction", 45.0, vehicle, control_period_s=0.05, depth_m=5.9,
                    commands={"stern": stern_thrust_n / vehicle.stern_slope_n})
    spec["environment"].update({"seabed_depth_m": 6.0, "seabed_friction": 0.5})
    run = runner.run(spec)
    u = run.states[-1].velocity_body[0]
    if stern_thrust_n < 5.0:
        assert abs(u) < 1e-3 and abs(run.states[-1].position_ned[0]) < 0.01
    else:
        assert u == pytest.approx(15.0 / 9.0, rel=0.02)
        # The friction force itself, from the speed's approach to steady state: at most Coulomb's
        # mu N = 5 N, and MuJoCo's soft contact (its impedance, solimp up to 0.95) may deliver a
        # little less while sliding, not more than 10 % less (measured: 4.7 N).
        tau_s = (vehicle.mass_kg + vehicle.added_mass[0]) / 9.0
        friction_n = 20.0 - 9.0 * u / (1.0 - math.exp(-45.0 / tau_s))
        assert 0.9 * 5.0 <= friction_n <= 5.0 + 1e-6, friction_n


def test_a_vehicle_without_a_dvl_never_reports_velocity_and_everything_else_as_before(runner):
    """sensors.velocity.enabled: false (a vehicle without a DVL): no AUV_NAV of the run has the
    velocity bit, every other bit is as with the DVL, and the other measurements are the same
    bit for bit (the DVL's noise came from the shared generator: here it has none)."""
    from auv import nav_t

    def nav(enabled: bool) -> list:
        spec = scenario(f"dvl_{enabled}", 2.0, commands={"sway_fore": 0.5, "sway_aft": 0.5},
                        sensors={"velocity": {"enabled": enabled}, "position": {"noise_std_m": 0.05}})
        return [nav_t.decode(b) for b in runner.run(spec).raw("AUV_NAV")]

    with_dvl, without = nav(True), nav(False)
    assert len(with_dvl) == len(without) > 0
    velocity_bit = nav_t.VALID_VELOCITY
    assert all(m.valid & velocity_bit for m in with_dvl)
    assert not any(m.valid & velocity_bit for m in without)
    for a, b in zip(with_dvl, without):
        assert a.valid & ~velocity_bit == b.valid
        assert (a.utime, a.position_ned, a.depth, a.rpy, a.angular_velocity_body) == \
               (b.utime, b.position_ned, b.depth, b.rpy, b.angular_velocity_body)
