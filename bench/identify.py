"""The identification's figures, for `make bench`: the wall time of `auvsim identify` on the shipped
excitation logs, and its estimates against the coefficients the plant used.

It flies the eight shipped excitation scenarios (scenarios/identify_*.yaml: four DOFs, the tested
Gavia and the case-study vehicle) with `auvsim run --recorder none`, two at a time, into a
temporary folder (or takes the run folders of an earlier call, --runs DIR), then, per vehicle, runs
the identification of its four logs in this process (`auvsim.identify.run.identify`, the command's
core: reading the logs, the fits, the lags, the overlay; no plot) several times and prints its wall
time (median and each), and one table of every estimate, its 95 % interval, the plant's value
(the run folder's coefficients.json) and the error.

This is a script that prints figures, not a test: it asserts nothing about them.

    python bench/identify.py [--runs DIR] [--repeat N]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
VEHICLES = ("gavia", "case_study")
DOFS = ("surge", "sway", "heave", "yaw")
DOF_INDEX = {"surge": 0, "sway": 1, "heave": 2, "yaw": 5}


def _auvsim() -> list[str]:
    script = Path(sys.executable).parent / "auvsim"
    return [str(script)] if script.exists() else [sys.executable, "-m", "auvsim.cli"]


def fly(runs_dir: Path) -> dict[str, Path]:
    """Each shipped excitation scenario's run folder (flown now unless runs_dir holds one)."""
    names = [f"identify_{d}_{v}" for v in VEHICLES for d in DOFS]
    have = {n: sorted(runs_dir.glob(f"{n}-*")) for n in names}
    todo = [n for n in names if not have[n]]

    def run(name: str) -> Path:
        p = subprocess.run([*_auvsim(), "run", str(REPO / "scenarios" / f"{name}.yaml"), "--runs-dir",
                            str(runs_dir), "--quiet", "--print-run-dir", "--recorder", "none"],
                           capture_output=True, text=True, timeout=900, stdin=subprocess.DEVNULL)
        if p.returncode != 0:
            raise SystemExit(f"auvsim run {name} exited {p.returncode}:\n{p.stderr}")
        return Path(p.stdout.strip().splitlines()[-1])
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=2) as pool:
        flown = dict(zip(todo, pool.map(run, todo)))
    if todo:
        print(f"flew {len(todo)} excitation scenarios in {time.perf_counter() - t0:.1f} s (two at a time)")
    return {n: flown.get(n) or have[n][-1] for n in names}


def plant_values(run: Path, dof: str) -> dict[str, float]:
    c = json.loads((run / "coefficients.json").read_text())
    i = DOF_INDEX[dof]
    rigid = c["mass_kg"] if i < 3 else c["inertia_kgm2"][i - 3]
    out = {"inertia": rigid + c["added_mass"][i], "linear": c["linear_damping"][i],
           "quadratic": c["quadratic_damping"][i] * c["quadratic_tuner"][i]}
    if dof == "heave":
        out["net_buoyancy_n"] = c["buoyancy_full_n"] - c["weight_n"]
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", help="folder of run folders to reuse or fly into (default: a temporary one)")
    parser.add_argument("--repeat", type=int, default=3, help="identifications per vehicle (default: %(default)s)")
    args = parser.parse_args()
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    from auvsim.identify.run import identify
    with tempfile.TemporaryDirectory(prefix="bench_identify_") as tmp:
        runs_dir = Path(args.runs) if args.runs else Path(tmp)
        runs_dir.mkdir(parents=True, exist_ok=True)
        runs = fly(runs_dir)
        print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
        rows = []
        for v in VEHICLES:
            logs = [str(runs[f"identify_{d}_{v}"]) for d in DOFS]
            walls, result = [], None
            for _ in range(max(1, args.repeat)):
                t0 = time.perf_counter()
                result = identify(logs)
                walls.append(time.perf_counter() - t0)
            samples = sum(f.n_samples for f in result.fits.values())
            print(f"auvsim identify, {v}: 4 logs, {samples} samples fitted: wall time median "
                  f"{statistics.median(walls):.2f} s ({', '.join(f'{w:.2f}' for w in walls)})")
            for d in DOFS:
                true = plant_values(runs[f"identify_{d}_{v}"], d)
                for name, e in result.fits[d].estimates.items():
                    err = 100.0 * (e.value - true[name]) / true[name] if true[name] else float("nan")
                    rows.append((v, d, name, e.value, e.ci95, true[name], err, e.identified))
            for g in result.lags:
                for k, val in g.values.items():
                    rows.append((v, "lag", f"{g.group}.{k}", val, g.ci95[k], g.vehicle[k],
                                 100.0 * (val - g.vehicle[k]) / g.vehicle[k], g.identified()))
        print()
        print(f"{'vehicle':11s} {'dof':6s} {'parameter':28s} {'estimate':>11s} {'+- 95 %':>9s} {'plant':>10s} "
              f"{'error':>8s}  identified")
        for v, d, name, val, ci, true, err, ok in rows:
            print(f"{v:11s} {d:6s} {name:28s} {val:11.5g} {ci:9.2g} {true:10.5g} "
                  f"{'' if err != err else f'{err:+7.2f}%':>8s}  {'yes' if ok else 'no'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
