"""Run shipped scenarios and compare their metrics.json with an earlier collection.

    python scripts/compare_scenarios.py collect OUT.json [SCENARIO ...]   # default: scenarios/*.yaml
    python scripts/compare_scenarios.py diff BEFORE.json AFTER.json

`collect` runs each scenario with `auvsim run --recorder none --quiet` into a temporary runs folder
and writes {scenario file name: metrics.json} to OUT.json (a run that fails is kept with its status
and reason). `diff` lists every metric that differs, leaving out what measures the host rather
than the simulation: wall times, real-time factors, pids, CPUs, paths and real-time clock
statistics. Lockstep runs are deterministic, so any other difference is a change of behaviour.
Exit 0 when nothing differs, 1 otherwise.
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
AUVSIM = REPO / ".venv" / "bin" / "auvsim"

# Keys whose values depend on the host or the moment, not on the simulation.
HOST_KEYS = {"wall_time_s", "realtime_factor", "pid", "cpus", "run_dir", "run_id", "clock_timing",
             "started_at", "wall_times_s", "phase_wall_s", "planner_max_planning_step_ms", "planner_max_step_ms"}


def collect(out: Path, scenarios: list[Path], wall_timeout_s: float) -> int:
    results: dict[str, object] = {}
    with tempfile.TemporaryDirectory(prefix="auvsim-compare-") as runs:
        for i, scenario in enumerate(scenarios, 1):
            t0 = time.monotonic()
            proc = subprocess.run([str(AUVSIM), "run", str(scenario), "--recorder", "none", "--quiet",
                                   "--print-run-dir", "--runs-dir", runs, "--wall-timeout-s", str(wall_timeout_s)],
                                  capture_output=True, text=True, timeout=wall_timeout_s + 120)
            run_dir = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else ""
            metrics_path = Path(run_dir) / "metrics.json" if run_dir else None
            if metrics_path and metrics_path.is_file():
                results[scenario.name] = json.loads(metrics_path.read_text())
            else:
                results[scenario.name] = {"status": "no metrics", "exit": proc.returncode,
                                          "stderr": proc.stderr[-2000:]}
            status = results[scenario.name].get("status")  # type: ignore[union-attr]
            print(f"[{i}/{len(scenarios)}] {scenario.name}: {status} ({time.monotonic() - t0:.1f} s)",
                  file=sys.stderr)
    out.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
    return 0


def _differences(a: object, b: object, path: str) -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out: list[str] = []
        for key in sorted(set(a) | set(b)):
            if key in HOST_KEYS:
                continue
            if key not in a or key not in b:
                out.append(f"{path}.{key}: {'missing before' if key not in a else 'missing after'}")
                continue
            out += _differences(a[key], b[key], f"{path}.{key}")
        return out
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in _differences(x, y, f"{path}[{i}]")]
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return []
    if path.endswith(".scenario_file") and isinstance(a, str) and isinstance(b, str):
        return [] if Path(a).name == Path(b).name else [f"{path}: {a!r} -> {b!r}"]  # two checkouts: other folders
    return [] if a == b else [f"{path}: {a!r} -> {b!r}"]


def diff(before: Path, after: Path) -> int:
    a, b = json.loads(before.read_text()), json.loads(after.read_text())
    changed = 0
    for name in sorted(set(a) | set(b)):
        if name not in a or name not in b:
            print(f"{name}: only {'after' if name not in a else 'before'}")
            changed += 1
            continue
        lines = _differences(a[name], b[name], "")
        print(f"{name}: {'same' if not lines else f'{len(lines)} differences'}")
        for line in lines:
            print(f"    {line}")
        changed += bool(lines)
    print(f"{changed} of {len(set(a) | set(b))} scenarios differ (host-dependent keys left out: "
          f"{', '.join(sorted(HOST_KEYS))})")
    return 1 if changed else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("collect")
    p.add_argument("out", type=Path)
    p.add_argument("scenarios", nargs="*", type=Path)
    p.add_argument("--wall-timeout-s", type=float, default=600.0)
    p = sub.add_parser("diff")
    p.add_argument("before", type=Path)
    p.add_argument("after", type=Path)
    args = parser.parse_args()
    if args.cmd == "collect":
        scenarios = args.scenarios or sorted((REPO / "scenarios").glob("*.yaml"))
        return collect(args.out, scenarios, args.wall_timeout_s)
    return diff(args.before, args.after)


if __name__ == "__main__":
    sys.exit(main())
