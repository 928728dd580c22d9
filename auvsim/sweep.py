"""`auvsim sweep SCENARIO --set ...`: the grid of --set values as variants of one scenario, and
what every sweep's table is made of (a row's metrics columns, sweep.csv, the printed table). A
sweep file and the running of both forms are auvsim/batch/ (docs/sweeps.md).

Each `--set PATH=V1,V2,...` names a field of the scenario file by its dotted path (vehicle
overrides too: `vehicle.overrides.net_buoyancy_n=0,10,20`); the sweep runs every combination
as its own scenario (validated first, all of them, before anything starts: a bad variant is
named by the source scenario and its --set values) and writes `sweep.json` and `sweep.csv`
beside the run folders, in `<runs>/<scenario>-sweep-<timestamp>/` (with `-2`, `-3` ... when
two sweeps start in the same second). The table (`row`, `table`; sweep.csv has the same
headers) names the unit of every number; a mission sweep adds coverage, cross-track, end time
and failed POIs, and a run that failed shows its reason.
"""
from __future__ import annotations

import csv
import itertools
import json
import math
import re
import tempfile
from pathlib import Path
from typing import Callable, Optional

import yaml

from auvsim.schema import (ResolvedScenario, ScenarioError, _size, estimate_run, free_bytes_at,
                           load_scenario, run_size_problem, standalone_mapping, yaml_value)


def parse_set(text: str) -> tuple[str, list]:
    if "=" not in text:
        raise ValueError(f"--set '{text}': expected PATH=V1,V2,...")
    path, values = text.split("=", 1)
    try:
        parsed = [yaml_value(v) for v in values.split(",") if v.strip()]
    except yaml.YAMLError as e:
        raise ValueError(f"--set '{text}': a value is not valid YAML: {e}") from None
    if not path.strip() or not parsed or any(not k for k in path.strip().split(".")):
        raise ValueError(f"--set '{text}': expected PATH=V1,V2,...")
    return path.strip(), parsed


def _set(data: dict, dotted: str, value) -> None:
    """data[k0][k1]... = value; missing sections are made, list entries are named by their index."""
    node = data
    *head, last = dotted.split(".")
    for i, key in enumerate(head + [last]):
        where = ".".join(head[:i]) or "the scenario"
        if isinstance(node, list):
            if not (key.isdigit() and int(key) < len(node)):
                raise ValueError(f"--set {dotted}={value}: '{where}' is a list of {len(node)} entries; expected an "
                                 f"index 0 ... {len(node) - 1}, not '{key}'")
            key = int(key)
        elif not isinstance(node, dict):
            raise ValueError(f"--set {dotted}={value}: '{where}' is not a section (it holds {node!r}), so it has "
                             f"no '{key}'")
        if i == len(head):
            node[key] = value
        else:
            node = node[key] if isinstance(node, list) else node.setdefault(key, {})


def _sets_text(combo: dict) -> str:
    return " ".join(f"--set {k}={v}" for k, v in combo.items())


def variants(scenario: Path, sets: list[tuple[str, list]]) -> list[tuple[dict, dict]]:
    """(the --set values, the variant scenario mapping) per combination; ValueError on a --set
    path the scenario cannot take."""
    base = standalone_mapping(scenario)  # the loader's own reading, with the files it extends
    out = []
    keys = [k for k, _ in sets]
    for i, values in enumerate(itertools.product(*[v for _, v in sets])):
        combo = dict(zip(keys, values))
        data = json.loads(json.dumps(base))
        for k, v in combo.items():
            _set(data, k, v)
        data["name"] = f"{base.get('name', 'sweep')}-{i:02d}"
        # The summary plot's title is the description: say which variant this is.
        data["description"] = f"{base.get('description') or ''} [sweep: {_sets_text(combo).replace('--set ', '')}]".strip()
        out.append((combo, data))
    return out


def _write(variant: dict, out_dir: Path) -> Path:
    path = out_dir / f"{variant['name']}.yaml"
    path.write_text(yaml.safe_dump(variant, sort_keys=False))
    return path


def check_mappings(items: list[tuple[str, dict]],
                   check: Optional[Callable[[ResolvedScenario], Optional[str]]] = None) -> list[ResolvedScenario]:
    """Each (how errors name it, scenario mapping) validated as a scenario, before anything starts,
    and passed to `check` (what the launcher would refuse: auvsim.launcher.check_run); ScenarioError
    naming the first bad one. Their resolved scenarios' paths are temporary files' (a sweep writes
    each variant where it runs)."""
    out = []
    with tempfile.TemporaryDirectory(prefix="auvsim-sweep-") as tmp:
        for named, data in items:
            path = _write(data, Path(tmp))
            try:
                resolved = load_scenario(path)
            except ScenarioError as e:
                raise ScenarioError(f"auvsim sweep: {named} is invalid:\n" + str(e).replace(str(path), named)) \
                    from None
            problem = check(resolved) if check is not None else None
            if problem:
                raise ScenarioError(f"auvsim sweep: {problem.replace(str(path), named)}")
            out.append(resolved)
    return out


def set_name(scenario: Path, combo: dict) -> str:
    """How an error names a --set variant: the scenario and its --set values."""
    return f"{scenario} (with {_sets_text(combo)})"


def check_variants(scenario: Path, sets: list[tuple[str, list]],
                   check: Optional[Callable[[ResolvedScenario], Optional[str]]] = None
                   ) -> list[tuple[dict, dict, ResolvedScenario]]:
    """Every --set variant (combo, mapping, resolved scenario), checked by check_mappings;
    ValueError for a --set the scenario cannot take."""
    found = variants(scenario, sets)
    resolved = check_mappings([(set_name(scenario, combo), data) for combo, data in found], check)
    return [(combo, data, r) for (combo, data), r in zip(found, resolved)]


def sweep_size_problem(checked: list[tuple[dict, dict, ResolvedScenario]], runs_dir: Path, long_run: bool,
                       named: Optional[Callable[[int], str]] = None,
                       kept: Optional[Callable[[ResolvedScenario], float]] = None, at_once: int = 0) -> Optional[str]:
    """Why the sweep is refused before its first run, or None: a variant `auvsim run` would refuse
    for its size (auvsim.schema.run_size_problem: beyond the cap without --long-run, or a log larger
    than the free space), or what the runs keep together larger than the free space where the
    sweep's folder goes: the fraction `kept` of each run's log (all of it by default), and the
    whole logs of the `at_once` largest runs going at the same time. `named(i)` names variant i in
    a message (default: by its --set values)."""
    free, where = free_bytes_at(runs_dir)
    total = largest = 0.0
    for i, (combo, _data, resolved) in enumerate(checked):
        estimate = estimate_run(resolved)
        problem = run_size_problem(resolved, estimate, free, where, long_run)
        if problem:
            return problem.replace(str(resolved.path), named(i) if named else f"the variant with {_sets_text(combo)}")
        total += estimate.log_bytes * (kept(resolved) if kept else 1.0)
        largest = max(largest, estimate.log_bytes)
    total += largest * at_once
    if free is not None and total > free:
        return (f"the {len(checked)} runs keep bus logs of about {_size(total)} together, more than the "
                f"{_size(free)} free where the sweep's folder would be ({where}); expected fewer or shorter "
                f"variants, keep: metrics (a sweep file), or --runs-dir on a file system with room for them")
    return None


def _unique_dir(parent: Path, name: str) -> Path:
    """parent/name, or parent/name-2, -3 ... if it exists (two sweeps started in the same second)."""
    parent.mkdir(parents=True, exist_ok=True)
    for n in itertools.count(1):
        path = parent / (name if n == 1 else f"{name}-{n}")
        try:
            path.mkdir()
            return path
        except FileExistsError:
            continue


REASON_WIDTH = 100  # the printed table cuts a failed run's reason here (sweep.csv and sweep.json have it in full)

# A reason's closing pointer to a run's log, "(see logs/plant.log)" or "(exit 5; see logs/plant.log)":
# the part of it a cut keeps, from "see".
_LOG_POINTER_RE = re.compile(r"\(?(?:[^()]*; )?(?P<see>see logs/[^\s()]+)\)$")


def short_reason(text: str, width: int = REASON_WIDTH) -> str:
    """A failed run's reason in at most `width` characters for the printed table: whole if it
    fits; else its start, "...", and its end, which says where to look: "(see logs/NAME.log)"
    when the reason ends so, otherwise the last third of the width (the start cut at a word)."""
    if len(text) <= width:
        return text
    pointer = _LOG_POINTER_RE.search(text)
    if pointer:
        tail = f"({pointer.group('see')})"
    else:
        tail = text[-(width // 3):]
        tail = tail[tail.find(" ") + 1:] if " " in tail[:-1] else tail
    room = width - len(tail) - len(" ... ")
    head = text[:room + 1]
    head = head[:head.rfind(" ")] if " " in head else head[:room]
    return f"{head.rstrip(' ,;:(')} ... {tail}"


def _display(value: float, unit: str) -> tuple[float, str]:
    """(value, header unit) for a metrics.json value in `unit`: rad shown in deg, m/s as mps."""
    if unit == "rad":
        return math.degrees(value), "deg"
    return value, {"m/s": "mps"}.get(unit, unit)


def _rounded(value, digits: int):
    return None if value is None else round(value, digits)


def row(combo: dict, metrics: dict, mission: bool = False) -> dict:
    """One run's row of the sweep table: every numeric header names its unit (angles converted
    from metrics.json's rad to deg); fractions are `_frac`. A mission (processes.references:
    planner) adds its true coverage, mapping-lane cross-track RMS, end time and failed POI ids.
    None where the run has no such value; `reason` last."""
    r = {**combo, "status": metrics.get("status"),
         "realtime_x": round(metrics.get("realtime_factor", 0.0), 1),
         "energy_J": round(metrics.get("energy_J", {}).get("total", 0.0), 2),
         "average_power_W": round(metrics.get("average_power_W", {}).get("total", 0.0), 3)}
    for dof, t in metrics.get("tracking", {}).items():
        value, unit = _display(t["rms"], t.get("unit", "m"))
        r[f"{dof}_rms_{unit}"] = round(value, 4)
    for dof, s in metrics.get("step_response", {}).items():
        if s.get("overshoot") is not None:
            r[f"{dof}_overshoot_frac"] = round(s["overshoot"], 4)
        if s.get("settling_time_s") is not None:
            r[f"{dof}_settling_time_s"] = round(s["settling_time_s"], 2)
        if s.get("steady_state_error") is not None:
            value, unit = _display(s["steady_state_error"], s.get("unit", "m"))
            r[f"{dof}_steady_state_error_{unit}"] = round(value, 4)
    if mission:
        r["coverage_min_frac"] = _rounded(metrics.get("coverage_min"), 3)
        r["cross_track_rms_m"] = _rounded((metrics.get("mapping_cross_track") or {}).get("rms_m"), 3)
        r["mission_end_s"] = _rounded((metrics.get("mission") or {}).get("end_time_s"), 1)
        failed = [str(p["id"]) for p in metrics.get("pois", []) if p.get("failed")]
        r["failed_pois"] = " ".join(failed) or "-"
    r["reason"] = metrics.get("reason")
    return r


LAST = ("unmet", "reason", "run_dir", "log")  # the columns of text and paths, after every number


def columns(rows: list[dict]) -> list[str]:
    """Every row's keys in first-seen order, `unmet`, `reason`, `run_dir` and `log` last."""
    keys = list(dict.fromkeys(k for r in rows for k in r))
    return [k for k in keys if k not in LAST] + [k for k in LAST if k in keys]


def write_csv(rows: list[dict], path: Path) -> None:
    """sweep.csv: the printed table's headers and values (the reason in full, the run folder too);
    an empty cell where a run has no value."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns(rows))
        w.writeheader()
        w.writerows(rows)


def table(rows: list[dict]) -> str:
    """The printed table: sweep.csv's columns but the run folder, aligned; the reason only for a
    run that did not end ok (cut to REASON_WIDTH by short_reason), and only if some run did not."""
    shown = [c for c in columns(rows) if c not in ("run_dir", "log")]
    if all(r.get("status") == "ok" for r in rows):
        shown = [c for c in shown if c != "reason"]

    def cell(r: dict, c: str) -> str:
        v = r.get(c)
        if c == "reason":
            v = "-" if r.get("status") == "ok" else str(v or "")
            return short_reason(v)
        return "-" if v is None else str(v)

    lines = [shown] + [[cell(r, c) for c in shown] for r in rows]
    widths = [max(len(line[i]) for line in lines) for i in range(len(shown))]
    return "\n".join("  ".join(v.ljust(w) for v, w in zip(line, widths)).rstrip() for line in lines)
