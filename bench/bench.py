"""Benchmarks (issue targets), printed as figures. Run with `make bench`.

1. Plant step cost: bare MuJoCo step vs the step with our hydrodynamics, same model, RK4 and Euler.
2. Open-loop scenario of 600 s through the launcher in lockstep: wall time, real-time factor,
   at the scenario's 10 Hz control and at 100 Hz.
3. The plant's peak resident memory over a 600 s lockstep run.
4. The lockstep floor: a round trip C++ plant -> Python participant -> plant per tick; the bus
   cost of a Python commander (bench/null_commander.py: takes AUV_NAV, publishes a fixed command
   and status, no control); plant + autopilot at 100 Hz control for 120 s, on one CPU (the
   default) and spread; the plant with the autopilot, and with the commander without control,
   alone on their bus (bench/pair.py: no logger, no references process); and the autopilot's
   control step alone.
5. Start-up and fixed costs (bench/startup.py): each process's start-up from exec to its first
   heartbeat, the biggest imports of each main module, a 1 s scenario's wall time phase by phase.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
AUVSIM = [sys.executable, "-m", "auvsim.cli"]
PLANT = REPO / "build" / "plant_mujoco" / "plant_mujoco"
PAIR_RUNS = 3  # runs of each bench/pair.py configuration: the host's load moves them from run to run


def run_scenario(path: Path, runs: Path) -> dict:
    out = subprocess.run([*AUVSIM, "run", str(path), "--runs-dir", str(runs), "--quiet", "--print-run-dir"],
                         capture_output=True, text=True, timeout=1800)
    if out.returncode != 0:
        raise SystemExit(f"run of {path} failed:\n{out.stderr}")
    run_dir = Path(out.stdout.strip().splitlines()[-1])
    return json.loads((run_dir / "metrics.json").read_text()) | {"run_dir": str(run_dir)}


def variant(src: Path, tmp: Path, name: str, changes: dict) -> Path:
    """A copy of scenario `src` with dotted keys set (a value None removes the key)."""
    data = yaml.safe_load(src.read_text())
    data["vehicle"]["file"] = str((src.parent / data["vehicle"]["file"]).resolve())
    for dotted, value in changes.items():
        node = data
        *head, last = dotted.split(".")
        for k in head:
            node = node.setdefault(k, {})
        if value is None:
            node.pop(last, None)
        else:
            node[last] = value
    data["name"] = name
    out = tmp / f"{name}.yaml"
    out.write_text(yaml.safe_dump(data))
    return out


def null_commander_run(path: Path, runs: Path) -> dict:
    """A run of `path` (commander: external) with bench/null_commander.py as the commander, the two
    on one CPU in a private network namespace of their own."""
    data = yaml.safe_load(path.read_text())
    names = ",".join(yaml.safe_load(Path(data["vehicle"]["file"]).read_text())["thrusters"])
    url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
    cpu = max(os.sched_getaffinity(0))
    shell = (f"ip link set lo up && ip route add 224.0.0.0/4 dev lo && "
             f"{{ {sys.executable} {REPO / 'bench' / 'null_commander.py'} --lcm-url '{url}' --thrusters {names} & }} && "
             f"exec {' '.join(AUVSIM)} run {path} --runs-dir {runs} --quiet --print-run-dir --recorder none "
             f"--lcm-url '{url}'")
    out = subprocess.run(["taskset", "-c", str(cpu), "unshare", "-n", "sh", "-c", shell], capture_output=True,
                         text=True, timeout=600)
    if out.returncode != 0:
        raise SystemExit(f"run of {path} with the null commander failed:\n{out.stderr}")
    run_dir = Path(out.stdout.strip().splitlines()[-1])
    return json.loads((run_dir / "metrics.json").read_text())


def pair_run(run_dir: str, which: str) -> dict:
    """bench/pair.py on a run folder's plant and autopilot (or the null commander), on one CPU
    (pair.py isolates their bus): the plant and that commander, nothing else."""
    cpu = max(os.sched_getaffinity(0))
    out = subprocess.run(["taskset", "-c", str(cpu), sys.executable, str(REPO / "bench" / "pair.py"), run_dir, which],
                         capture_output=True, text=True, timeout=900)
    if out.returncode != 0:
        raise SystemExit(f"bench/pair.py {which} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def autopilot_step_us(run_dir: str) -> float:
    """Microseconds per Autopilot.step, replaying a run's own navigation (AUV_NAV from its
    bus.lcmlog) against its first reference, as the autopilot process converts them."""
    import time

    import lcm

    from auv import nav_t
    from autopilot.config import read
    from autopilot.core.autopilot import Autopilot
    from autopilot.node import nav_from_msg, reference_from_msg
    from pair import first_reference

    config = read(str(Path(run_dir) / "autopilot.json"))
    core = Autopilot(config.core, config.thrusters)
    reference = reference_from_msg(first_reference(Path(run_dir), 1))  # the core does not check the run id
    navs = [nav_from_msg(nav_t.decode(e.data)) for e in lcm.EventLog(str(Path(run_dir) / "bus.lcmlog"))
            if e.channel == "AUV_NAV"]
    start = time.perf_counter()
    for nav in navs:
        core.step(nav.time_s, nav, reference)
    return 1e6 * (time.perf_counter() - start) / len(navs)


def main() -> int:
    tmp = Path(tempfile.mkdtemp(prefix="auvsim-bench-"))
    runs = tmp / "runs"
    print("== 1. plant step cost (same model; best of 5 runs of 200000 steps) ==")
    surge = REPO / "scenarios" / "open_loop_surge.yaml"
    base = run_scenario(variant(surge, tmp, "bench_model", {"duration_s": 1.0,  # only its plant_config.json
                                                            "open_loop.schedule": [{"t_s": 0, "commands": {}}]}), runs)
    cfg = json.loads((Path(base["run_dir"]) / "plant_config.json").read_text())
    for integrator in ("RK4", "Euler"):
        cfg["physics"]["integrator"] = integrator
        p = tmp / f"plant_{integrator}.json"
        p.write_text(json.dumps(cfg))
        bare, hydro = [], []
        for _ in range(5):
            text = subprocess.run([str(PLANT), "--config", str(p), "--bench", "200000"], capture_output=True,
                                  text=True, check=True).stdout
            vals = dict(line.split()[:2] for line in text.splitlines()[1:])
            bare.append(float(vals["bare_mujoco_us_per_step"]))
            hydro.append(float(vals["with_hydrodynamics_us_per_step"]))
        print(f"  {integrator:5s}: bare {min(bare):.2f} us/step, with hydrodynamics {min(hydro):.2f} us/step, "
              f"ratio {min(hydro) / min(bare):.3f} (target <= 1.60)")

    print("== 2. open-loop 600 s scenario through the launcher, lockstep ==")
    for hz, period in ((10, 0.1), (100, 0.01)):
        m = run_scenario(variant(surge, tmp, f"bench_open_loop_{hz}hz", {"clock.control_period_s": period}), runs)
        print(f"  {hz:3d} Hz control: {m['sim_time_s']:.0f} s simulated in {m['wall_time_s']:.2f} s wall, "
              f"{m['realtime_factor']:.0f}x real time, {m['ticks']} ticks (target >= 200x)")

    print("== 3. plant resident memory, 600 s lockstep run without participants ==")
    cfg["physics"]["integrator"] = "RK4"
    cfg["duration_s"] = 600.0
    p = tmp / "plant_mem.json"
    p.write_text(json.dumps(cfg))
    # A fresh interpreter whose only child is the plant, so RUSAGE_CHILDREN is the plant's alone.
    probe = ("import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, stderr=subprocess.DEVNULL); "
             "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    shell = f"ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec {PLANT} --config {p} --run-id random"
    out = subprocess.run([sys.executable, "-c", probe, "unshare", "-n", "sh", "-c", shell], capture_output=True,
                         text=True, check=True).stdout
    rss_mb = int(out.split()[-1]) / 1024.0
    print(f"  peak resident set of the plant: {rss_mb:.1f} MB (target < 50 MB)")

    print("== 4. lockstep with a Python participant ==")
    m = run_scenario(variant(surge, tmp, "bench_floor_100hz", {"clock.control_period_s": 0.01, "duration_s": 60.0,
                                                              "open_loop.schedule": [{"t_s": 0, "commands": {}}]}),
                     runs)
    print(f"  plant + logger + one Python participant doing nothing but ack: "
          f"{1e6 * m['wall_time_s'] / m['ticks']:.0f} us per tick, {m['realtime_factor']:.0f}x real time at 100 Hz")
    cs1 = REPO / "scenarios" / "cs1_sway_100mm.yaml"
    m = null_commander_run(variant(cs1, tmp, "bench_null_commander_100hz", {
        "duration_s": 120.0, "processes": {"commander": "external", "references": "none"}, "references": None,
        "autopilot": None}), runs)
    print(f"  plant + logger + a commander without control (takes AUV_NAV, publishes a fixed command and status): "
          f"{1e6 * m['wall_time_s'] / m['ticks']:.0f} us per tick, {m['realtime_factor']:.0f}x real time at 100 Hz")
    m = run_scenario(variant(cs1, tmp, "bench_autopilot_100hz", {"duration_s": 120.0}), runs)
    print(f"  plant + logger + scripted references + autopilot, 120 s at 100 Hz: {m['wall_time_s']:.2f} s wall, "
          f"{1e6 * m['wall_time_s'] / m['ticks']:.0f} us per tick, {m['realtime_factor']:.0f}x real time "
          f"(processes on CPU {m['cpus']}; the target is for plant + autopilot alone, below)")
    print("  alone on their bus (bench/pair.py: no logger, no references process), 120 s at 100 Hz:")
    for which, what in (("plant", "the plant without participants"), ("ack", "plant + a participant that only acks"),
                        ("null", "plant + the commander without control"), ("autopilot", "plant + autopilot")):
        pairs = sorted((pair_run(m["run_dir"], which) for _ in range(PAIR_RUNS)), key=lambda p: p["us_per_tick"])
        ticks_us = ", ".join(f"{p['us_per_tick']:.0f}" for p in pairs)
        print(f"    {what}: {ticks_us} us per tick in {PAIR_RUNS} runs, median "
              f"{pairs[len(pairs) // 2]['realtime_factor']:.0f}x real time"
              + (" (target >= 100x)" if which == "autopilot" else ""))
    m = run_scenario(variant(cs1, tmp, "bench_autopilot_100hz_spread", {"duration_s": 120.0,
                                                                       "clock.lockstep_cpus": "any"}), runs)
    print(f"  the same spread over the CPUs (clock.lockstep_cpus: any): {m['wall_time_s']:.2f} s wall, "
          f"{m['realtime_factor']:.0f}x real time")
    import autopilot.core

    how = "compiled with mypyc" if autopilot.core.STATE == "compiled" else f"Python sources ({autopilot.core.STATE})"
    print(f"  the autopilot's control step alone ({how}, replaying that run's navigation): "
          f"{autopilot_step_us(m['run_dir']):.1f} us")
    print(f"(run folders under {runs})")
    import startup

    return startup.main()


if __name__ == "__main__":
    sys.exit(main())
