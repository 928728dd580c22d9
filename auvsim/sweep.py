"""`auvsim sweep`: run one scenario over a grid of parameter values and tabulate the results.

Each `--set PATH=V1,V2,...` names a field of the scenario file by its dotted path (vehicle
overrides too: `vehicle.overrides.net_buoyancy_n=0,10,20`); the sweep runs every combination
as its own scenario (validated first, all of them, before anything starts) and writes
`sweep.json` and `sweep.csv` beside the run folders.
"""
from __future__ import annotations

import csv
import itertools
import json
import sys
from datetime import datetime
from pathlib import Path

import yaml

from auvsim.schema import ScenarioError, load_scenario


def parse_set(text: str) -> tuple[str, list]:
    if "=" not in text:
        raise ValueError(f"--set '{text}': expected PATH=V1,V2,...")
    path, values = text.split("=", 1)
    parsed = [yaml.safe_load(v) for v in values.split(",") if v.strip()]
    if not path or not parsed:
        raise ValueError(f"--set '{text}': expected PATH=V1,V2,...")
    return path.strip(), parsed


def _set(data: dict, dotted: str, value) -> None:
    node = data
    *head, last = dotted.split(".")
    for key in head:
        node = node.setdefault(key, {})
        if not isinstance(node, dict):
            raise ValueError(f"--set {dotted}: '{key}' is not a section")
    node[last] = value


def _label(combo: dict) -> str:
    return "__".join(f"{k.split('.')[-1]}={v}" for k, v in combo.items())


def make_variants(scenario: Path, sets: list[tuple[str, list]], out_dir: Path) -> list[tuple[dict, Path]]:
    base = yaml.safe_load(scenario.read_text())
    if isinstance(base.get("vehicle"), dict) and "file" in base["vehicle"]:
        base["vehicle"]["file"] = str((scenario.parent / base["vehicle"]["file"]).resolve())
    variants = []
    keys = [k for k, _ in sets]
    for i, values in enumerate(itertools.product(*[v for _, v in sets])):
        combo = dict(zip(keys, values))
        data = json.loads(json.dumps(base))
        for k, v in combo.items():
            _set(data, k, v)
        data["name"] = f"{base.get('name', 'sweep')}-{i:02d}"
        path = out_dir / f"{data['name']}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        variants.append((combo, path))
    return variants


def row(combo: dict, metrics: dict) -> dict:
    r = {**combo, "status": metrics.get("status"), "reason": metrics.get("reason"),
         "realtime_factor": round(metrics.get("realtime_factor", 0.0), 1),
         "energy_J": round(metrics.get("energy_J", {}).get("total", 0.0), 2),
         "average_power_W": round(metrics.get("average_power_W", {}).get("total", 0.0), 3)}
    for dof, t in metrics.get("tracking", {}).items():
        r[f"{dof}_rms"] = round(t["rms"], 4)
    for dof, s in metrics.get("step_response", {}).items():
        for key in ("overshoot", "settling_time_s", "steady_state_error"):
            if s.get(key) is not None:
                r[f"{dof}_{key}"] = round(s[key], 4)
    return r


def run_sweep(scenario: Path, sets: list[tuple[str, list]], runs_dir: Path, quiet: bool) -> int:
    from auvsim.launcher import Launcher, RunOptions
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    out_dir = runs_dir / f"{scenario.stem}-sweep-{stamp}"
    out_dir.mkdir(parents=True)
    variants = make_variants(scenario, sets, out_dir)
    resolved = []
    for combo, path in variants:
        try:
            resolved.append((combo, load_scenario(path)))
        except ScenarioError as e:
            print(f"auvsim sweep: variant {_label(combo)} is invalid:\n{e}\nauvsim: nothing was started",
                  file=sys.stderr)
            return 2
    rows = []
    for i, (combo, r) in enumerate(resolved, 1):
        print(f"auvsim sweep: [{i}/{len(resolved)}] {_label(combo)}", file=sys.stderr)
        result = Launcher(r, RunOptions(runs_dir=out_dir, quiet=quiet)).run()
        rows.append(row(combo, result.metrics) | {"run_dir": str(result.run_dir)})
    (out_dir / "sweep.json").write_text(json.dumps(rows, indent=2))
    columns = list(dict.fromkeys(k for r in rows for k in r))
    with open(out_dir / "sweep.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        w.writerows(rows)
    shown = [c for c in columns if c not in ("reason", "run_dir")]
    print("\t".join(shown))
    for r in rows:
        print("\t".join(str(r.get(c, "")) for c in shown))
    print(f"auvsim sweep: {out_dir / 'sweep.csv'}", file=sys.stderr)
    return 0 if all(r["status"] == "ok" for r in rows) else 1
