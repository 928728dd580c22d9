"""The lockstep tick, plant alone against the full closed loop, side by side (issue 16's tick).

Prints, as figures (not a test): the plant-alone tick, the closed loop's tick (plant + logger +
scripted references + autopilot at 100 Hz control, lockstep, as `auvsim run` starts them), their
ratio (target <= 4), each process's CPU time and context switches per tick, and the messages
per tick on the bus by channel (from the run's log), with the load average. The host is shared,
so the configurations run alternately, several times, and the medians are printed. With
`--before TREE` (a checkout of an earlier commit, built: its build/ holds plant_mujoco and
bus_logger, its Python packages their compiled modules) the same two configurations run with
that tree's processes too, in the same rounds, for a before-and-after side by side.

Each run is a child (`--one`) that isolates its bus as a run does (a private network namespace,
auvsim.isolation), runs on one CPU as SCHED_BATCH (`clock.lockstep_cpus: one`, the default, with
`--cpus any` as in `lockstep_cpus: any`), starts the processes with the launcher's arguments and
the configs of a run folder of `scenarios/cs1_sway_100mm.yaml`, and reaps each with wait4 for its
CPU time. The participants' CPU is counted from when all of them have sent their first heartbeat
(their start-up left out); the plant's from its start, less the CPU of a plant run of two ticks
(its start-up).

    python bench/tick.py [--duration-s 30] [--repeats 5] [--cpus one|any] [--before TREE] [--json]
"""
from __future__ import annotations

import argparse
import json
import os
import re
import secrets
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "scenarios" / "cs1_sway_100mm.yaml"  # 100 Hz control, 2 physics steps a tick
PARTICIPANTS = ("logger", "scripted_references", "autopilot")
HEARTBEAT_TIMEOUT_S = 30.0
RUN_TIMEOUT_S = 900.0


def run_folder(tmp: Path) -> Path:
    """A run folder of the closed-loop scenario (1 s, no recording, no plot): its configs."""
    out = subprocess.run([sys.executable, "-m", "auvsim.cli", "run", str(SCENARIO), "--runs-dir", str(tmp / "runs"),
                          "--quiet", "--print-run-dir", "--recorder", "none", "--no-plot"],
                         capture_output=True, text=True, timeout=600, cwd=REPO)
    if out.returncode != 0:
        raise SystemExit(f"bench/tick.py: the run of {SCENARIO} that gives the configs failed:\n{out.stderr}")
    return Path(out.stdout.strip().splitlines()[-1])


def task_cpu_s(pid: int) -> float:
    """CPU time of every thread of a running process so far [s] (schedstat: nanoseconds on a CPU)."""
    total = 0
    for task in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{task}/schedstat") as f:
            total += int(f.read().split()[0])
    return total * 1e-9


def reap(proc: subprocess.Popen, timeout_s: float) -> dict:
    """Waits for `proc` (at most timeout_s) and returns its exit status and resource use."""
    deadline = time.monotonic() + timeout_s
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid == proc.pid:
            proc.returncode = os.waitstatus_to_exitcode(status)
            return {"exit": proc.returncode, "cpu_s": usage.ru_utime + usage.ru_stime,
                    "voluntary_switches": usage.ru_nvcsw, "involuntary_switches": usage.ru_nivcsw}
        if time.monotonic() > deadline:
            proc.kill()
            raise SystemExit(f"bench/tick.py: {proc.args[0]} did not end within {timeout_s:.0f} s")
        time.sleep(0.02)


def one(which: str, tree: Path, run_dir: Path, duration_s: float, out_dir: Path) -> dict:
    """One run of `which` (plant, closed or startup: the plant alone for two ticks) with the processes
    of the checkout `tree`, in this process's own network namespace; its figures as a dict."""
    from auvsim.isolation import isolate
    url, _ = isolate("udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304")  # before any thread
    os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))  # the children inherit it, as the launcher's do
    import lcm

    from auv import heartbeat_t
    from auvbus.channels import AUV_HEARTBEAT
    from auvbus.runid import RUN_ID_ENV

    run_id = secrets.randbits(63) or 1
    env = {**os.environ, RUN_ID_ENV: str(run_id), "LCM_DEFAULT_URL": url, "PYTHONUNBUFFERED": "1"}
    config = json.loads((run_dir / "plant_config.json").read_text())
    config["duration_s"] = config["clock"]["control_period_s"] if which == "startup" else duration_s
    plant_config = out_dir / "plant_config.json"
    plant_config.write_text(json.dumps(config))
    bus = ["--lcm-url", url, "--channel-prefix", ""]
    log = out_dir / "bus.lcmlog"
    argv = {"logger": [str(tree / "build" / "bus_logger" / "bus_logger"), "--output", str(log), *bus],
            "scripted_references": [sys.executable, "-m", "scripted_references", "--config",
                                    str(run_dir / "references.json"), *bus, "--tick-on", "sim_clock"],
            "autopilot": [sys.executable, "-m", "autopilot", "--config", str(run_dir / "autopilot.json"), *bus,
                          "--tick-on", "sim_clock"]}
    names = list(PARTICIPANTS) if which == "closed" else []
    procs: dict[str, subprocess.Popen] = {}
    result: dict = {"which": which, "processes": {}}
    try:
        for name in names:
            procs[name] = subprocess.Popen(argv[name], cwd=tree, env=env, stdin=subprocess.DEVNULL,
                                           stdout=subprocess.DEVNULL, stderr=open(out_dir / f"{name}.log", "wb"))
        start_cpu: dict[str, float] = {}
        if names:
            lc = lcm.LCM(url)
            heard: set[str] = set()
            sub = lc.subscribe(AUV_HEARTBEAT, lambda _c, data: heard.add(heartbeat_t.decode(data).name))
            deadline = time.monotonic() + HEARTBEAT_TIMEOUT_S
            while not heard.issuperset(names):
                if time.monotonic() > deadline or any(p.poll() is not None for p in procs.values()):
                    raise SystemExit(f"bench/tick.py: no heartbeat from {sorted(set(names) - heard)}")
                lc.handle_timeout(50)
            lc.unsubscribe(sub)
            del lc  # leaves the bus: one more receiver would slow every tick down
            start_cpu = {name: task_cpu_s(p.pid) for name, p in procs.items()}
        plant_argv = [str(tree / "build" / "plant_mujoco" / "plant_mujoco"), "--config", str(plant_config), *bus, "--participants", ",".join(names)]
        with open(out_dir / "plant.log", "wb") as plant_log:
            plant = subprocess.Popen(plant_argv, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=plant_log)
        procs["plant"] = plant
        usage = reap(plant, RUN_TIMEOUT_S)
        stderr = (out_dir / "plant.log").read_text()
        if usage["exit"] != 0:
            raise SystemExit(f"bench/tick.py: the plant failed ({usage['exit']}):\n{stderr}")
        result["processes"]["plant"] = usage
        for name in names[::-1]:  # the logger last: it ends on SIGTERM, once the others have ended
            if name == "logger":
                procs[name].terminate()
            u = reap(procs[name], 30.0)
            u["cpu_s"] -= start_cpu[name]
            result["processes"][name] = u
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
    done = re.search(r"done at t = (\S+) s after (\S+) s wall", stderr)
    sim_s, wall_s = float(done.group(1)), float(done.group(2))
    ticks = round(sim_s / config["clock"]["control_period_s"]) + 1
    result.update(ticks=ticks, wall_s=wall_s, us_per_tick=1e6 * wall_s / ticks)
    if which == "closed":
        result["messages"] = messages_per_tick(log, ticks)
    return result


def messages_per_tick(log: Path, ticks: int) -> dict[str, float]:
    """Messages per tick by channel, from the run's bus log (every message of the run)."""
    import lcm
    counts = Counter(e.channel for e in lcm.EventLog(str(log)))
    return {channel: n / ticks for channel, n in sorted(counts.items())}


def child(which: str, tree: Path, run_dir: Path, duration_s: float, cpus: str) -> dict:
    """`which` run in a child of its own (its own namespace), on one CPU unless cpus is any."""
    with tempfile.TemporaryDirectory(prefix="auvsim-tick-") as out:
        cmd = [sys.executable, __file__, "--one", which, str(tree), str(run_dir), str(duration_s), out]
        if cpus == "one":
            cmd = ["taskset", "-c", str(max(os.sched_getaffinity(0))), *cmd]
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT_S + 60, cwd=REPO)
        if p.returncode != 0:
            raise SystemExit(f"bench/tick.py: the {which} run ({tree}) failed:\n{p.stderr}")
        return json.loads(p.stdout.strip().splitlines()[-1])


def median(values) -> float:
    return statistics.median(list(values))


def report(label: str, plant: list[dict], closed: list[dict], startup_cpu_s: float) -> None:
    """The figures of one tree's runs."""
    p_us = median(r["us_per_tick"] for r in plant)
    c_us = median(r["us_per_tick"] for r in closed)
    ratios = [c["us_per_tick"] / p["us_per_tick"] for p, c in zip(plant, closed)]
    print(f"  {label}:")
    print(f"    plant alone: {ticks_text(plant)} us per tick, median {p_us:.0f}")
    print(f"    plant + logger + scripted references + autopilot: {ticks_text(closed)} us per tick, "
          f"median {c_us:.0f}")
    print(f"    ratio: {c_us / p_us:.2f} of the medians, {median(ratios):.2f} the median of the rounds' ratios "
          f"(target <= 4)")
    cpu_sum = 0.0
    for what, runs in (("plant alone", plant), ("closed loop", closed)):
        for name in runs[0]["processes"]:
            def per_tick(key: str) -> float:
                less = startup_cpu_s if key == "cpu_s" and name == "plant" else 0.0
                return median((r["processes"][name][key] - less) / r["ticks"] for r in runs)
            cpu = 1e6 * per_tick("cpu_s")
            cpu_sum += cpu if what == "closed loop" else 0.0
            switches = per_tick("voluntary_switches") + per_tick("involuntary_switches")
            print(f"    {what:11s} {name:20s} CPU {cpu:6.1f} us, {switches:5.2f} context switches per tick")
    print(f"    closed loop, all processes: CPU {cpu_sum:.1f} us per tick")
    messages = closed[0]["messages"]
    print(f"    messages per tick on the bus: {sum(messages.values()):.2f} "
          f"({', '.join(f'{c} {n:.2f}' for c, n in messages.items() if n >= 0.01)})")


def ticks_text(runs: list[dict]) -> str:
    return ", ".join(f"{r['us_per_tick']:.0f}" for r in runs)


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "--one":
        which, tree, run_dir, duration_s, out = (sys.argv[2], Path(sys.argv[3]), Path(sys.argv[4]),
                                                 float(sys.argv[5]), Path(sys.argv[6]))
        print(json.dumps(one(which, tree, run_dir, duration_s, out)))
        return 0
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=30.0, help="simulated time of each run [s]")
    parser.add_argument("--repeats", type=int, default=5, help="runs of each configuration, alternately")
    parser.add_argument("--cpus", choices=("one", "any"), default="one", help="as clock.lockstep_cpus")
    parser.add_argument("--before", type=Path, help="a built checkout of an earlier commit, run side by side")
    parser.add_argument("--json", action="store_true", help="also print every run's figures as JSON")
    args = parser.parse_args()
    trees = ([("before", args.before.resolve())] if args.before else []) + [("this tree", REPO)]
    for _, tree in trees:
        for binary in ("plant_mujoco/plant_mujoco", "bus_logger/bus_logger"):
            if not (tree / "build" / binary).is_file():
                raise SystemExit(f"bench/tick.py: {tree / 'build' / binary} is missing: build that tree first")
    load_before = os.getloadavg()
    runs: dict[str, dict[str, list[dict]]] = {label: {"plant": [], "closed": []} for label, _ in trees}
    with tempfile.TemporaryDirectory(prefix="auvsim-tick-") as tmp:
        run_dir = run_folder(Path(tmp))
        startup = [child("startup", REPO, run_dir, args.duration_s, args.cpus) for _ in range(3)]
        startup_cpu_s = median(s["processes"]["plant"]["cpu_s"] for s in startup)
        for _ in range(args.repeats):  # one round: every configuration once, in turn
            for label, tree in trees:
                for which in ("plant", "closed"):
                    runs[label][which].append(child(which, tree, run_dir, args.duration_s, args.cpus))
    load_after = os.getloadavg()
    print(f"== lockstep tick, 100 Hz control, {args.duration_s:.0f} s runs, processes on "
          f"{'one CPU' if args.cpus == 'one' else 'any CPU'}, {args.repeats} rounds ==")
    print(f"  load average {load_before[0]:.1f} before, {load_after[0]:.1f} after (2 = both CPUs busy); "
          f"CPU per tick: the plant less its start-up, {1e3 * startup_cpu_s:.0f} ms")
    for label, tree in trees:
        report(f"{label} ({tree})" if label == "before" else label, runs[label]["plant"], runs[label]["closed"],
               startup_cpu_s)
    if args.json:
        print(json.dumps(runs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
