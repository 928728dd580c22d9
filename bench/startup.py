"""Start-up and fixed-cost figures, for `make bench` (part 5) and `make bench-startup`.

It prints, with the targets beside them and the load average at the time:

1. Each process's start-up: wall time from its exec to its first AUV_HEARTBEAT (the heartbeat
   whose pid is the process's own), several runs each, all printed with the median. The
   processes are the ones `auvsim run` starts, with the argv, environment and config files it
   gave them: three real 1 s runs (closed loop, open loop, a mission with the live recorder) are
   traced from outside the launcher (a Python audit hook on `subprocess.Popen` in the process
   that runs the `auvsim` command), and each process is started again on its own from that argv,
   in a private network namespace of this script's own (`auvsim.isolation.isolate`), with
   nothing else on the bus, and stopped (SIGTERM, by its pid) once it has been heard.
2. The three biggest imports of each Python process's main module (`python -X importtime`): the
   largest import subtrees beneath it by cumulative time, none inside another, and the module's
   total (with its packages); the same for `auvsim.cli` and `auvsim.launcher`, the command's own.
3. The wall time of a 1 s scenario through `auvsim run`, phase by phase, from outside: the exec
   of the command; the call of `auvsim.cli.main`; the start of the isolation agent (once the
   scenario is valid; it makes the namespace while the launcher is imported), of the bus logger,
   of the first participant (once the logger records) and of the plant (once every participant's
   heartbeat is heard) (the audit hook's times); the end of the run (the plant writes timing.json
   as it ends), of metrics.json and of the last of the files the plot and the recording write
   side by side (summary.png, plan_view.png, recording.rrd: their modification times); the
   command's exit. The same scenario is also run through the plain `auvsim` command, without the
   hook, for its total.
4. The wall time of the same 1 s scenario inside a warm worker, as a sweep runs it: one Python
   process that has imported the launcher and resolved the scenario once runs it again and again
   through `auvsim.run_scenario(resolved, recorder="none", plots=False, quiet=True)` (no plot, no
   recording), after one run to warm up; each run timed from the call to its return, and with
   `auvsim.run_scenario(path, ...)` (the validation of the file included) beside it.

This is a script that prints figures, not a test: it asserts nothing about them.

    python bench/startup.py [--runs N]
"""
from __future__ import annotations

import argparse
import io
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
AUVSIM = REPO / ".venv" / "bin" / "auvsim"
STARTUP_TARGET_S = 0.25   # issue 15: each process's start-up on a quiet 2-core box
SCENARIO_TARGET_S = 1.2   # issue 15: the wall time of a 1 s scenario on a quiet 2-core box
WARM_TARGET_S = 0.5       # issue 16: a 1 s scenario's run inside a sweep (a warm worker), quiet 2-core box
HEARTBEAT_TIMEOUT_S = 30.0
RUN_TIMEOUT_S = 300.0
STOP_GRACE_S = 5.0
IMPORTTIME_RUNS = 3       # the run with the smallest total is shown (the host's load moves them)

# The 1 s scenarios traced for the processes' argv and configs: (file, its recorder, what the 1 s
# variant changes besides duration_s). Together they start every process `auvsim run` has: logger,
# plant, scripted references, autopilot, open-loop commander, mission planner and the live recorder.
CAPTURE_SCENARIOS = (("cs1_sway_100mm.yaml", "none", ""),
                     # its schedule's later steps would come after the end: only the first
                     ("open_loop_surge.yaml", "none", "open_loop:\n  schedule: [{t_s: 0, commands: {stern: 0.3117}}]\n"),
                     ("poi_survey.yaml", "live", ""))
PHASE_SCENARIO = "cs1_sway_100mm.yaml"  # the 1 s scenario whose phases are timed (default recorder: after)


# ---------------------------------------------------------------------------- traced `auvsim` command
def trace_cli(out: Path, argv: list[str]) -> int:
    """Runs `auvsim ARGV` in this process as the console script does, recording (wall clock) when
    the CLI's main is called, every subprocess the launcher starts (argv, environment) and every
    line it writes to stderr; writes them to `out` as JSON at the end."""
    popens: list[dict] = []
    lines: list[tuple[float, str]] = []

    def hook(event: str, args: tuple) -> None:
        if event == "subprocess.Popen":
            _executable, cmd, _cwd, env = args
            cmd = [cmd] if isinstance(cmd, (str, bytes, os.PathLike)) else list(cmd)
            popens.append({"t": time.time(), "argv": [os.fsdecode(a) for a in cmd],
                           "env": None if env is None else {os.fsdecode(k): os.fsdecode(v) for k, v in env.items()}})

    class Stamped(io.TextIOBase):
        def __init__(self, inner) -> None:
            self.inner = inner

        def write(self, s: str) -> int:
            lines.append((time.time(), s))
            return self.inner.write(s)

        def flush(self) -> None:
            self.inner.flush()

        def isatty(self) -> bool:
            return self.inner.isatty()

        def fileno(self) -> int:
            return self.inner.fileno()

    sys.addaudithook(hook)
    sys.stderr = Stamped(sys.stderr)
    from auvsim.cli import main  # as .venv/bin/auvsim does
    t_main = time.time()
    try:
        rc = main(argv)
    except SystemExit as e:
        rc = e.code if isinstance(e.code, int) else 1
    out.write_text(json.dumps({"t_main": t_main, "t_end": time.time(), "rc": rc, "popens": popens,
                               "stderr": lines}))
    return rc


def traced_run(scenario: Path, runs_dir: Path, *options: str, failed_ok: bool = False) -> tuple[dict, Path, float, float]:
    """`auvsim run SCENARIO` through trace_cli into a fresh `runs_dir`: (trace, run folder, exec
    time, exit time), wall clock. A run that failed (exit 1) is taken too with `failed_ok`: every
    process was started (a mission that cannot end in 1 s fails, and its processes are what is
    wanted)."""
    trace = runs_dir.with_suffix(".trace.json")
    t_exec = time.time()
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--trace", str(trace), "--", "run",
                          str(scenario), "--runs-dir", str(runs_dir), *options],
                         capture_output=True, text=True, timeout=RUN_TIMEOUT_S)
    t_exit = time.time()
    if out.returncode != 0 and not (failed_ok and out.returncode == 1):
        reasons = [json.loads(m.read_text()).get("reason") for m in runs_dir.glob("*/metrics.json")]
        raise SystemExit(f"auvsim run {scenario} failed (exit {out.returncode}): {reasons}\n{out.stderr}")
    (run_dir,) = [p for p in runs_dir.iterdir() if p.is_dir()]
    return json.loads(trace.read_text()), run_dir, t_exec, t_exit


def one_second(tmp: Path, name: str, more: str = "") -> Path:
    """A 1 s variant of a shipped scenario (an overlay: it extends the shipped file), with `more`
    (YAML) besides."""
    path = tmp / f"startup_{Path(name).stem}.yaml"
    path.write_text(f"extends: {REPO / 'scenarios' / name}\nname: startup_{Path(name).stem}\nduration_s: 1.0\n{more}")
    return path


WRAP_UP_CHILD = "python -c (wrap-up)"  # the launcher's plot and recording children: no bus, no heartbeat


def process_name(argv: list[str]) -> str:
    """`python -m MODULE ...` -> MODULE; `python -c ...` (the launcher's wrap-up children) ->
    WRAP_UP_CHILD; a program -> its file name."""
    if "-m" in argv[1:3]:
        return argv[argv.index("-m") + 1]
    if "-c" in argv[1:3]:
        return WRAP_UP_CHILD
    return Path(argv[0]).name


# ---------------------------------------------------------------------------- start-up on a private bus
def measure(spec_path: Path, runs: int) -> int:
    """Starts each process of the spec `runs` times, alone on this process's private bus, and
    prints its seconds from exec to its first heartbeat as JSON {name: [s, ...]}."""
    from auvsim.isolation import isolate  # before anything that could start a thread
    from auvbus.channels import AUV_HEARTBEAT, DEFAULT_LCM_URL
    url, _how = isolate(DEFAULT_LCM_URL)
    import lcm

    from auv import heartbeat_t

    spec = json.loads(spec_path.read_text())
    lc = lcm.LCM(url)
    heard: dict[int, float] = {}

    def on_heartbeat(_channel: str, data: bytes) -> None:
        heard.setdefault(heartbeat_t.decode(data).pid, time.monotonic())

    lc.subscribe(AUV_HEARTBEAT, on_heartbeat)
    results: dict[str, list] = {}
    for name, proc in spec.items():
        results[name] = []
        for _ in range(runs):
            heard.clear()
            t0 = time.monotonic()
            p = subprocess.Popen(proc["argv"], env=proc["env"], cwd=REPO, stdin=subprocess.DEVNULL,
                                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
            try:
                deadline = t0 + HEARTBEAT_TIMEOUT_S
                while p.pid not in heard and p.poll() is None and time.monotonic() < deadline:
                    lc.handle_timeout(20)
                if p.pid in heard:
                    results[name].append(heard[p.pid] - t0)
                else:
                    results[name].append(f"no heartbeat (exit {p.poll()})")
            finally:
                if p.poll() is None:
                    p.terminate()
                    try:
                        p.wait(STOP_GRACE_S)
                    except subprocess.TimeoutExpired:
                        p.kill()
                        p.wait()
                p.stderr.close()
            while lc.handle_timeout(0) > 0:  # what it sent while stopping
                pass
    print(json.dumps(results))
    return 0


# ---------------------------------------------------------------------------- a warm worker
def warm_worker(scenario: Path, runs_dir: Path, runs: int) -> int:
    """Runs `scenario` `runs` + 1 times in this process through auvsim.run_scenario, as a sweep's
    worker does (no plot, no recording, quiet), the first to warm up; prints JSON {"resolved":
    [s, ...], "path": [s, ...]}: each run's wall time from the call to its return, with the
    scenario resolved once beforehand, and with the file validated in the call."""
    import auvsim
    from auvsim.schema import load_scenario
    resolved = load_scenario(str(scenario))
    options = {"recorder": "none", "plots": False, "quiet": True}
    auvsim.run_scenario(resolved, runs_dir / "warm-up", **options)
    out: dict[str, list] = {"resolved": [], "path": []}
    for i in range(runs):
        for how, what in (("resolved", resolved), ("path", scenario)):
            t0 = time.monotonic()
            result = auvsim.run_scenario(what, runs_dir / f"{how}{i}", **options)
            took = time.monotonic() - t0
            out[how].append(took if result.status == "ok" else f"failed: {result.reason}")
    print(json.dumps(out))
    return 0


# ---------------------------------------------------------------------------- python -X importtime
def import_tree(stderr: str) -> list[dict]:
    """`-X importtime` lines as entries {name, self_us, cum_us, depth, parent} (parent: index)."""
    entries = []
    for line in stderr.splitlines():
        if not line.startswith("import time:") or "imported package" in line:
            continue
        self_us, cum_us, name = line[len("import time:"):].split("|", 2)
        depth = (len(name) - len(name.lstrip(" ")) - 1) // 2
        entries.append({"name": name.strip(), "self_us": int(self_us), "cum_us": int(cum_us), "depth": depth,
                        "parent": None})
    # Post-order: an entry's parent is the next entry one level up.
    for i, e in enumerate(entries):
        for j in range(i + 1, len(entries)):
            if entries[j]["depth"] < e["depth"]:
                e["parent"] = j
                break
    return entries


def main_module(module: str) -> str:
    """The module `python -m MODULE` runs: MODULE.__main__ for a package."""
    import importlib.util
    spec = importlib.util.find_spec(module)
    return f"{module}.__main__" if spec is not None and spec.submodule_search_locations is not None else module


def biggest_imports(module: str, n: int = 3) -> tuple[float, list[tuple[str, float]]]:
    """(the seconds importing `module` and its packages take, the `n` largest import subtrees
    beneath them by cumulative seconds, none inside another): the quickest of a few runs."""
    best = None
    for _ in range(IMPORTTIME_RUNS):
        out = subprocess.run([sys.executable, "-X", "importtime", "-c", f"import {module}"], cwd=REPO,
                             capture_output=True, text=True, timeout=120)
        if out.returncode != 0:
            raise SystemExit(f"python -X importtime -c 'import {module}' failed:\n{out.stderr[-2000:]}")
        entries = import_tree(out.stderr)
        own = {module.rsplit(".", k)[0] for k in range(module.count(".") + 1)}  # the module and its packages
        total = sum(e["cum_us"] for e in entries if e["depth"] == 0 and e["name"] in own)
        if best is None or total < best[0]:
            best = (total, entries, own)
    total, entries, own = best
    picked: list[int] = []

    def inside(i: int) -> bool:
        j = entries[i]["parent"]
        while j is not None:
            if j in picked:
                return True
            j = entries[j]["parent"]
        return False

    def root(i: int) -> str:
        while entries[i]["parent"] is not None:
            i = entries[i]["parent"]
        return entries[i]["name"]

    for i in sorted(range(len(entries)), key=lambda i: -entries[i]["cum_us"]):
        # beneath the module and its packages only (not the interpreter's own start-up: site, encodings)
        if entries[i]["name"] in own or root(i) not in own or inside(i):
            continue
        picked.append(i)
        if len(picked) == n:
            break
    return total * 1e-6, [(entries[i]["name"], entries[i]["cum_us"] * 1e-6) for i in picked]


# ---------------------------------------------------------------------------- phases of a 1 s run
def phases(trace: dict, run_dir: Path, t_exec: float, t_exit: float) -> list[tuple[str, float]]:
    """The phases of a traced run, in order, each (what, seconds), from the marks described in
    the module docstring."""
    def popen_t(name: str) -> float:
        return next(p["t"] for p in trace["popens"] if process_name(p["argv"]) == name)

    names = [process_name(p["argv"]) for p in trace["popens"]]
    first_participant = next(p["t"] for p, n in zip(trace["popens"], names)  # started once the logger records
                             if n not in ("auvsim.isolation", "bus_logger", "plant_mujoco", WRAP_UP_CHILD))

    def mtime(f: str) -> float | None:
        p = run_dir / f
        return p.stat().st_mtime if p.exists() else None

    drawn = [m for m in (mtime("summary.png"), mtime("plan_view.png"), mtime("recording.rrd")) if m is not None]
    marks = [("CLI start (interpreter, imports of auvsim.cli)", trace["t_main"]),
             ("validation (scenario and vehicle, run size)", popen_t("auvsim.isolation")),
             # the isolation agent makes the namespace while the launcher is imported and the run checked
             ("launcher import and run checks, isolation agent (alongside), run folder", popen_t("bus_logger")),
             ("bus logger start-up (until it records)", first_participant),
             ("participants' start-up and handshake (until all heartbeats are heard)", popen_t("plant_mujoco")),
             ("the run (plant exec to its timing.json at the end)", mtime("timing.json")),
             ("wind-down and metrics (participants and logger stop; metrics.json)", mtime("metrics.json")),
             ("plot and recording, side by side (the last of summary.png, plan_view.png, recording.rrd)",
              max(drawn) if drawn else None),
             ("exit", t_exit)]
    out, last = [], t_exec
    for what, t in marks:
        if t is None:
            continue
        out.append((what, t - last))
        last = t
    return out


def fmt_s(values: list) -> str:
    return ", ".join(f"{v:.3f}" if isinstance(v, float) else str(v) for v in values)


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} CPUs"


def bytecode_note() -> str:
    """What the environment does to Python's bytecode cache, which every figure below depends on:
    with PYTHONDONTWRITEBYTECODE set and no cache written before, each process compiles its modules
    from source at every start (20-65 ms of CPU a process, measured on a 2-core box at load 6-7)."""
    if os.environ.get("PYTHONDONTWRITEBYTECODE"):
        return ("  note: PYTHONDONTWRITEBYTECODE is set, so no bytecode cache is written: each Python process "
                "below compiles the modules it imports at every start")
    return ""


def main(runs: int = 5) -> int:
    tmp = Path(tempfile.mkdtemp(prefix="auvsim-startup-"))
    print(f"== 5. start-up and fixed costs ({load()}; targets for a quiet 2-core box) ==")
    if bytecode_note():
        print(bytecode_note())

    # The processes as the launcher starts them (argv, environment, config files in the run folder).
    spec: dict[str, dict] = {}
    for i, (name, recorder, more) in enumerate(CAPTURE_SCENARIOS):
        trace, _run_dir, _, _ = traced_run(one_second(tmp, name, more), tmp / f"capture{i}", "--recorder", recorder,
                                           "--quiet", failed_ok=True)
        for p in trace["popens"]:
            pname = process_name(p["argv"])
            if pname not in ("auvsim.isolation", WRAP_UP_CHILD):
                spec.setdefault(pname, {"argv": p["argv"], "env": p["env"]})
    spec_path = tmp / "processes.json"
    spec_path.write_text(json.dumps(spec))
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--measure", str(spec_path), str(runs)],
                         capture_output=True, text=True, timeout=len(spec) * runs * (HEARTBEAT_TIMEOUT_S + 15))
    if out.returncode != 0:
        raise SystemExit(f"the start-up measurement failed:\n{out.stderr}")
    startup = json.loads(out.stdout.strip().splitlines()[-1])
    print(f"  start-up, exec to the first AUV_HEARTBEAT, alone on a private bus ({runs} runs each, seconds; "
          f"target <= {STARTUP_TARGET_S:.2f} s for each Python process):")
    python = [n for n in spec if spec[n]["argv"][0] == sys.executable or "-m" in spec[n]["argv"][1:3]]
    for pname in sorted(spec, key=lambda n: (n not in python, n)):
        times = startup[pname]
        ok = [t for t in times if isinstance(t, float)]
        median = f"median {statistics.median(ok):.3f} s" if ok else "no heartbeat"
        what = f"python -m {pname}" if pname in python else f"{pname} (C++, for reference)"
        print(f"    {what:34s} {median}  ({fmt_s(times)})")

    print("  imports of each Python process's main module (python -X importtime, quickest of "
          f"{IMPORTTIME_RUNS}; the three biggest, none inside another):")
    # the processes' main modules, then the command's own (what its first two phases below import)
    for module in [*(main_module(n) for n in sorted(python)), "auvsim.cli", "auvsim.launcher"]:
        total, top = biggest_imports(module)
        print(f"    {module:28s} {total:.3f} s: " + ", ".join(f"{n} {s:.3f} s" for n, s in top))

    print(f"  a 1 s scenario ({PHASE_SCENARIO} for 1 s, default recorder: after), {runs} runs "
          f"({load()}):")
    scenario = one_second(tmp, PHASE_SCENARIO)
    per_phase: dict[str, list[float]] = {}
    totals = []
    for i in range(runs):
        trace, run_dir, t_exec, t_exit = traced_run(scenario, tmp / f"phases{i}")
        for what, s in phases(trace, run_dir, t_exec, t_exit):
            per_phase.setdefault(what, []).append(s)
        totals.append(t_exit - t_exec)
    for what, values in per_phase.items():
        print(f"    {what:70s} median {statistics.median(values):.3f} s  ({fmt_s(values)})")
    print(f"    {'whole command, traced':70s} median {statistics.median(totals):.3f} s  ({fmt_s(totals)})")
    plain = []
    for i in range(runs):
        runs_dir = tmp / f"plain{i}"
        t0 = time.time()
        subprocess.run([str(AUVSIM), "run", str(scenario), "--runs-dir", str(runs_dir), "--quiet"], check=True,
                       capture_output=True, timeout=RUN_TIMEOUT_S)
        plain.append(time.time() - t0)
    print(f"    {'whole command, plain auvsim run':70s} median {statistics.median(plain):.3f} s  ({fmt_s(plain)})"
          f"  (target <= {SCENARIO_TARGET_S:.1f} s)")
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--warm-worker", str(scenario),
                          str(tmp / "warm"), str(runs)], capture_output=True, text=True,
                         timeout=(2 * runs + 1) * RUN_TIMEOUT_S)
    if out.returncode != 0:
        raise SystemExit(f"the warm worker failed:\n{out.stderr}")
    warm = json.loads(out.stdout.strip().splitlines()[-1])
    print(f"  a 1 s scenario inside a warm worker (no plot, no recording; auvsim.run_scenario, {runs} runs after one "
          f"to warm up; {load()}):")
    for how, what in (("resolved", "resolved once, run_scenario(resolved)"),
                      ("path", "run_scenario(path): the file validated in each call")):
        ok = [s for s in warm[how] if isinstance(s, float)]
        median = f"median {statistics.median(ok):.3f} s" if ok else "no run ended ok"
        print(f"    {what:70s} {median}  ({fmt_s(warm[how])})"
              + (f"  (target <= {WARM_TARGET_S:.1f} s)" if how == "resolved" else ""))
    print(f"  ({load()}; run folders under {tmp})")
    return 0


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--trace":
        sys.exit(trace_cli(Path(sys.argv[2]), sys.argv[4:] if sys.argv[3:4] == ["--"] else sys.argv[3:]))
    if len(sys.argv) > 2 and sys.argv[1] == "--measure":
        sys.exit(measure(Path(sys.argv[2]), int(sys.argv[3])))
    if len(sys.argv) > 2 and sys.argv[1] == "--warm-worker":
        sys.exit(warm_worker(Path(sys.argv[2]), Path(sys.argv[3]), int(sys.argv[4])))
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="runs of each measurement (default: %(default)s)")
    sys.exit(main(parser.parse_args().runs))
