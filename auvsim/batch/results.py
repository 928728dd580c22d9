"""A sweep's results: one row per run (auvsim.sweep.row's metrics with the sweep's own columns),
pass/fail over the criteria, and per point over its replicates the mean, standard deviation and
5/50/95th percentiles of every numeric column (docs/sweeps.md, *Results*)."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Optional

import numpy as np

from auvsim.sweep import columns, row

# Columns that say which run a row is, or where and how long it ran: never summarised.
NOT_SUMMARISED = {"variant", "point", "replicate", "seed", "wall_s", "cpu_wait_s", "realtime_x", "pass"}
STATS = ("mean", "std", "p5", "p50", "p95")


def metric_value(metrics: dict, dotted: str):
    """metrics.json's value at a dotted path (list entries by index), or None where there is none."""
    node = metrics
    for key in dotted.split("."):
        if isinstance(node, dict) and key in node:
            node = node[key]
        elif isinstance(node, list) and key.isdigit() and int(key) < len(node):
            node = node[int(key)]
        else:
            return None
    return node


def judge(metrics: dict, criteria: list) -> tuple[Optional[bool], str]:
    """(pass, what was not met): a run passes when it ended ok and every criterion holds; None
    without criteria. A criterion's metric that the run does not have is not met."""
    if not criteria:
        return None, ""
    unmet = [] if metrics.get("status") == "ok" else [f"status {metrics.get('status')}"]
    for c in criteria:
        v = metric_value(metrics, c.metric)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            unmet.append(f"{c.metric}: no number in metrics.json")
        elif c.min is not None and v < c.min:
            unmet.append(f"{c.metric} {v:.6g} < min {c.min:g}")
        elif c.max is not None and v > c.max:
            unmet.append(f"{c.metric} {v:.6g} > max {c.max:g}")
    return not unmet, "; ".join(unmet)


def sweep_row(variant, metrics: dict, criteria: list, mission: bool, extra: dict,
              parameters: Optional[list[str]] = None) -> dict:
    """One run's row: its `case` and the values it set, one column per parameter of the sweep (as
    `auvsim sweep --set` rows begin; null where this variant sets none), its variant, point,
    replicate and seed, then auvsim.sweep.row's status and metrics with `pass` after the status;
    `extra` (wall_s, host, unmet, run_dir, log) at the end. `parameters`: the sweep's
    (SweepPlan.parameters); default the values this variant sets."""
    head = variant.columns(parameters) if parameters is not None else dict(variant.values)
    base = row(head, metrics, mission)
    passed, unmet = judge(metrics, criteria)
    ids = {"variant": variant.index, "point": variant.point, "replicate": variant.replicate,
           "seed": metrics.get("seed", variant.seed)}
    out = {k: base[k] for k in head} | ids
    for k, v in base.items():
        if k not in out:
            out[k] = v
            if k == "status":
                out["pass"] = passed
    if criteria:
        extra = {"unmet": unmet or None} | extra
    return out | extra


def failed_row(variant, reason: str, criteria: list, mission: bool, extra: dict,
               parameters: Optional[list[str]] = None) -> dict:
    """The row of a run that gave no metrics.json (refused, killed, timed out outside its launcher)."""
    return sweep_row(variant, {"status": "failed", "reason": reason, "seed": variant.seed}, criteria, mission, extra,
                     parameters)


def _numeric(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def summary(rows: list[dict], parameters: list[str]) -> list[dict]:
    """Per point (its swept values first): runs, runs ok, the fraction that passed (when there
    are criteria), and for every numeric column of the ok runs mean, std (sample, n - 1; 0 for one
    run), p5, p50, p95 (numpy's linear percentiles); columns <name>_<stat>."""
    by_point: dict[int, list[dict]] = {}
    for r in rows:
        by_point.setdefault(r["point"], []).append(r)
    metric_cols = [c for c in columns(rows) if c not in NOT_SUMMARISED and c not in parameters
                   and any(_numeric(r.get(c)) for r in rows)]
    out = []
    for point in sorted(by_point):
        runs = by_point[point]
        ok = [r for r in runs if r.get("status") == "ok"]
        s = {p: runs[0].get(p) for p in parameters} | {"point": point, "runs": len(runs), "runs_ok": len(ok)}
        if any(r.get("pass") is not None for r in runs):
            s["pass_frac"] = round(sum(bool(r.get("pass")) for r in runs) / len(runs), 4)
        for c in metric_cols:
            values = np.array([r[c] for r in ok if _numeric(r.get(c))], dtype=float)
            for stat in STATS:
                key = f"{c}_{stat}"
                if not len(values):
                    s[key] = None
                elif stat == "mean":
                    s[key] = float(np.mean(values))
                elif stat == "std":
                    s[key] = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
                else:
                    s[key] = float(np.percentile(values, float(stat[1:])))
        out.append({k: (round(v, 6) if isinstance(v, float) else v) for k, v in s.items()})
    return out


def write_rows(rows: list[dict], csv_path: Path, json_path: Path) -> None:
    """The same rows as CSV (every row's columns, an empty cell where a row has none) and JSON (a list)."""
    keys = columns(rows)
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    tmp = json_path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(rows, indent=2))
    tmp.replace(json_path)
