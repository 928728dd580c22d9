"""Run folders and sweep folders as the comparison reads them.

A run folder is known by its `scenario.resolved.yaml` (what the run was given: the scenario with
every default filled in, and the vehicle with the scenario's overrides applied); its
`metrics.json` and `bus.lcmlog` are read when a figure needs them. A sweep folder is known by
its `sweep.json` (its rows name their run folders in `run_dir`) or, without one, by the run
folders inside it.

What differs between the variants is found from the inputs themselves, so it is the same for a
sweep and for run folders of different scenarios: every leaf of the resolved scenario (lists by
index, as `--set` names them: `references.0.pose_ned_m.1`) and of the resolved vehicle
(`vehicle.net_buoyancy_n`, `vehicle.thrusters.sway_fore.model`) whose value is not the same in
every run. The name, the description and the seed are not parameters: runs that differ only in
their seed are replicates of one variant.
"""
from __future__ import annotations

import difflib
import json
import math
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Iterable, Optional

import yaml

RESOLVED_FILE = "scenario.resolved.yaml"
NOT_PARAMETERS = ("name", "description", "seed")  # top-level scenario keys that do not make a variant
MISSING = "-"  # the value of a leaf a run does not have

# Unit suffixes of the project's key names (docs/scenario.md), the longest first.
UNIT_SUFFIXES = (("_n_m_rad", "N m/rad"), ("_n_m", "N m"), ("_m_s2", "m/s^2"), ("_m_s", "m/s"),
                 ("_rad_s", "rad/s"), ("_deg_s", "deg/s"), ("_kg_m3", "kg/m^3"), ("_kgm2", "kg m^2"),
                 ("_deg", "deg"), ("_rad", "rad"), ("_kg", "kg"), ("_hz", "Hz"), ("_w", "W"), ("_j", "J"),
                 ("_n", "N"), ("_m", "m"), ("_s", "s"), ("_frac", ""))
AXIS_NAMES = {"ned": ("north", "east", "down"), "body": ("x", "y", "z"), "rpy": ("roll", "pitch", "yaw")}


class CompareError(ValueError):
    """A folder, a signal, a metric or a parameter the comparison cannot take; the message names
    it and what was expected."""


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """` (did you mean 'energy_J.total'?)` for a name close to a known one, letter case aside
    (the one that differs only in case, else difflib's closest on the lower-cased names); '' when
    none is close."""
    by_lower = {k.lower(): k for k in known}
    close = [name.lower()] if name.lower() in by_lower else \
        difflib.get_close_matches(name.lower(), list(by_lower), n=3, cutoff=0.75)
    return f" (did you mean {' or '.join(repr(by_lower[c]) for c in close)}?)" if close else ""


def unit_of(key: str) -> tuple[str, str]:
    """(the key without its unit suffix, the unit) of a key named the project's way:
    `net_buoyancy_n` -> (`net_buoyancy`, `N`); a key without one -> (key, '')."""
    low = key.lower()
    for suffix, unit in UNIT_SUFFIXES:
        if low.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)], unit
    return key, ""


def flatten(node: Any, prefix: str = "") -> dict[str, Any]:
    """{dotted path: leaf value}: mappings by key, lists by index."""
    out: dict[str, Any] = {}
    if isinstance(node, dict):
        items = ((str(k), v) for k, v in node.items())
    elif isinstance(node, list):
        items = ((str(i), v) for i, v in enumerate(node))
    else:
        return {prefix: node}
    empty = True
    for k, v in items:
        empty = False
        out.update(flatten(v, f"{prefix}.{k}" if prefix else k))
    if empty and prefix:
        out[prefix] = node
    return out


def run_inputs(resolved: dict) -> dict[str, Any]:
    """The run's inputs as dotted paths: the scenario's keys (its `vehicle` reference left out) and
    the resolved vehicle's under `vehicle.`."""
    scenario = dict(resolved.get("scenario") or {})
    scenario.pop("vehicle", None)
    for key in NOT_PARAMETERS:
        scenario.pop(key, None)
    return flatten(scenario) | flatten(resolved.get("vehicle") or {}, "vehicle")


@dataclass
class Run:
    """One run folder: its inputs, seed and name, its metrics and (read on demand) its bus log."""
    path: Path
    name: str
    seed: Optional[int]
    inputs: dict[str, Any]
    thrusters: list[dict]
    sweep: Optional[Path] = None  # the sweep folder it came from
    case: Optional[str] = None    # the name of its sweep case (sweep.json's case column), if it had one
    _channels: dict[str, list] = field(default_factory=dict, repr=False)
    skipped: dict[str, dict] = field(default_factory=dict, repr=False)  # read_log's skips, per channel and reason

    @property
    def log_path(self) -> Path:
        """bus.lcmlog, or the thinned bus.thin.lcmlog a sweep that keeps only metrics leaves."""
        full = self.path / "bus.lcmlog"
        thin = self.path / "bus.thin.lcmlog"
        return thin if not full.is_file() and thin.is_file() else full

    @cached_property
    def metrics(self) -> dict:
        path = self.path / "metrics.json"
        if not path.is_file():
            raise CompareError(f"{path}: no such file: a metric needs the run's metrics.json "
                               f"(auvsim finish {self.path} writes it)")
        try:
            return json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise CompareError(f"{path}: not readable as JSON ({e})") from None

    def read_channels(self, channels: Iterable[str]) -> None:
        """Decode these channels of the run's bus log in one pass (auvbus.eventlog.read_log: the
        run's own messages), unless read before."""
        wanted = [c for c in dict.fromkeys(channels) if c not in self._channels]
        if not wanted:
            return
        if not self.log_path.is_file():
            raise CompareError(f"{self.log_path}: no such file: a signal is read from the run's bus log")
        from auvbus.eventlog import read_log  # the lcm bindings: only when a log is read
        try:
            got = read_log(self.log_path, wanted, skipped=self.skipped)
        except (OSError, ValueError) as e:
            raise CompareError(f"{self.log_path}: not an LCM event log ({e})") from None
        for c in wanted:
            self._channels[c] = got.get(c, [])

    def messages(self, channel: str) -> list:
        """The run's decoded messages on one channel, read once."""
        self.read_channels([channel])
        return self._channels[channel]


def read_run(path: Path, sweep: Optional[Path] = None, case: Optional[str] = None) -> Run:
    resolved_path = path / RESOLVED_FILE
    try:
        resolved = yaml.safe_load(resolved_path.read_text())
    except (OSError, yaml.YAMLError) as e:
        raise CompareError(f"{resolved_path}: not readable as YAML ({e})") from None
    if not isinstance(resolved, dict) or not isinstance(resolved.get("scenario"), dict):
        raise CompareError(f"{resolved_path}: expected a resolved scenario (a mapping with a 'scenario' "
                           f"section, as auvsim run writes it)")
    scenario = resolved["scenario"]
    seed = scenario.get("seed")
    return Run(path=path, name=str(scenario.get("name", path.name)), seed=seed if isinstance(seed, int) else None,
               inputs=run_inputs(resolved), thrusters=list(resolved.get("thrusters_resolved") or []), sweep=sweep,
               case=case if isinstance(case, str) and case else None)


def _sweep_rows(sweep_json: Path) -> list[dict]:
    try:
        data = json.loads(sweep_json.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise CompareError(f"{sweep_json}: not readable as JSON ({e})") from None
    if isinstance(data, dict):
        data = data.get("rows", data.get("runs"))
    if not isinstance(data, list) or not all(isinstance(r, dict) for r in data):
        raise CompareError(f"{sweep_json}: expected a list of rows (or a mapping with 'rows'), each naming its "
                           f"run folder in 'run_dir'")
    return data


def _row_dir(sweep: Path, value: str) -> Path:
    """A row's run folder: as written, else beside the sweep's file (a sweep folder that was moved)."""
    path = Path(value)
    for candidate in (path, sweep / path, sweep / path.name):
        if (candidate / RESOLVED_FILE).is_file():
            return candidate
    return path


def sweep_runs(sweep: Path) -> list[tuple[Path, Optional[str]]]:
    """(run folder, the name of its case or None) of every run of a sweep folder, in its table's order."""
    sweep_json = sweep / "sweep.json"
    if sweep_json.is_file():
        found = [(_row_dir(sweep, str(r["run_dir"])), r.get("case")) for r in _sweep_rows(sweep_json)
                 if r.get("run_dir")]
        missing = [d for d, _ in found if not (d / RESOLVED_FILE).is_file()]
        if missing:
            raise CompareError(f"{sweep_json}: the run folder {missing[0]} of one of its rows has no {RESOLVED_FILE} "
                               f"(expected the folders the sweep wrote, beside sweep.json)")
        return found
    return [(p, None) for p in sorted(p for p in sweep.iterdir() if (p / RESOLVED_FILE).is_file())]


def sweep_run_dirs(sweep: Path) -> list[Path]:
    """The run folders of a sweep folder, in its table's order."""
    return [d for d, _ in sweep_runs(sweep)]


def load_runs(paths: Iterable[Path | str]) -> list[Run]:
    """Every run of the given run folders and sweep folders, in the order given (a sweep's in its
    table's order). CompareError for a path that is neither."""
    runs: list[Run] = []
    for p in map(Path, paths):
        if (p / RESOLVED_FILE).is_file():
            runs.append(read_run(p))
        elif p.is_dir() and ((p / "sweep.json").is_file() or any((c / RESOLVED_FILE).is_file() for c in p.iterdir())):
            found = sweep_runs(p)
            if not found:
                raise CompareError(f"{p}: a sweep folder without runs (its sweep.json lists no run folder)")
            runs.extend(read_run(d, sweep=p, case=case) for d, case in found)
        elif not p.exists():
            raise CompareError(f"{p}: no such folder; expected a run folder or a sweep folder")
        else:
            raise CompareError(f"{p}: neither a run folder (no {RESOLVED_FILE}) nor a sweep folder (no sweep.json, "
                               f"no run folder in it)")
    if not runs:
        raise CompareError("no run folder given; expected run folders or sweep folders")
    return runs


# ----------------------------------------------------------------------------- what differs

def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def varying(runs: list[Run]) -> list[str]:
    """The dotted paths whose value is not the same in every run, in the inputs' order; sibling
    paths that hold equal values in every run (the same model for every thruster of a pair) are
    one parameter, written with their members in braces (`vehicle.thrusters.{sway_fore,sway_aft}.model`)."""
    keys = list(dict.fromkeys(k for r in runs for k in r.inputs))
    differ = [k for k in keys if any(not _same(r.inputs.get(k, MISSING), runs[0].inputs.get(k, MISSING))
                                     for r in runs[1:])]
    groups: dict[tuple, list[str]] = {}
    for k in differ:
        parts = k.split(".")
        if len(parts) >= 3 and not parts[-1].isdigit():
            groups.setdefault((".".join(parts[:-2]), parts[-1]), []).append(k)
    out: list[str] = []
    taken: set[str] = set()
    for k in differ:
        if k in taken:
            continue
        parts = k.split(".")
        head = (".".join(parts[:-2]), parts[-1]) if len(parts) >= 3 else None
        members = groups.get(head, []) if head else []
        if len(members) >= 2 and all(len({json.dumps(r.inputs.get(m, MISSING)) for m in members}) == 1 for r in runs):
            out.append(f"{head[0]}.{{{','.join(m.split('.')[-2] for m in members)}}}.{head[1]}")
            taken.update(members)
        else:
            out.append(k)
            taken.add(k)
    return out


_GROUP = re.compile(r"^(.*)\.\{([^}]*)\}\.([^.]+)$")


def members(path: str) -> list[str]:
    """The paths a parameter stands for: itself, or each member of a `{a,b}` group."""
    m = _GROUP.match(path)
    if not m:
        return [path]
    return [f"{m.group(1)}.{name}.{m.group(3)}" for name in m.group(2).split(",")]


def value(run: Run, path: str) -> Any:
    """The run's value at a dotted path (a group's: its first member's, which all members share)."""
    return run.inputs.get(members(path)[0], MISSING)


def param_title(path: str) -> tuple[str, str]:
    """(a short title, the unit) of a dotted parameter path: `vehicle.net_buoyancy_n` ->
    ('net buoyancy', 'N'); `autopilot.dofs.sway.kp` -> ('sway kp', ''); a vector's element by its
    axis: `references.0.pose_ned_m.1` -> ('pose east', 'm')."""
    group = _GROUP.match(path)
    if group:  # a group of siblings: named by their section (`thrusters model`)
        path = f"{group.group(1)}.{group.group(3)}"
    parts = path.split(".")
    axis = ""
    if parts[-1].isdigit() and len(parts) >= 2:
        index = int(parts[-1])
        parts = parts[:-1]
        names = next((n for tag, n in AXIS_NAMES.items() if tag in parts[-1].lower().split("_")), None)
        axis = names[index] if names and index < len(names) else f"[{index}]"
    base, unit = unit_of(parts[-1])
    words = [w for w in base.split("_") if w not in ("ned", "body")] or [base]
    title = " ".join(words)
    if len(words) == 1 and len(parts) >= 2:  # a one-word key says little alone: its section first
        parent = next((p for p in reversed(parts[:-1]) if not p.isdigit()), "")
        if parent and parent not in ("vehicle",):
            title = f"{' '.join(unit_of(parent)[0].split('_'))} {title}"
    if axis:
        title = f"{title} {axis}"
    return title, unit


def format_value(v: Any, unit: str = "") -> str:
    if isinstance(v, bool) or v is None or isinstance(v, str):
        text = {True: "on", False: "off", None: "none"}.get(v, v) if not isinstance(v, str) else v
        return str(text)
    if isinstance(v, (int, float)):
        text = f"{v:.4g}"
    elif isinstance(v, list):
        text = "[" + ", ".join(f"{x:.4g}" if isinstance(x, (int, float)) else str(x) for x in v) + "]"
    else:
        text = str(v)
    return f"{text} {unit}".strip()


def label(run: Run, params: list[str]) -> str:
    """What sets the run apart, e.g. `net buoyancy 10 N`, or its name when nothing does."""
    if not params:
        return run.name
    out = []
    for p in params:
        title, unit = param_title(p)
        out.append(f"{title} {format_value(value(run, p), unit)}")
    return ", ".join(out)


def case_labels(runs: list[Run], params: list[str]) -> dict[str, str]:
    """{run folder: label} for the runs of a sweep's named cases: the case's name, then the
    parameters that do not go along with the case (a grid crossed with the cases:
    `50 mm pair, P = 70, duration 10 s`). A parameter goes along with the cases when every case's
    runs share one value of it (case study 1's thruster model and gain). Runs without a case are
    left out (label() names them by their parameters)."""
    by_case: dict[str, list[Run]] = {}
    for r in runs:
        if r.case is not None:
            by_case.setdefault(r.case, []).append(r)
    rest = [p for p in params
            if any(len({json.dumps(value(r, p), default=str) for r in group}) > 1 for group in by_case.values())]
    return {str(r.path): ", ".join([name] + ([label(r, rest)] if rest else []))
            for name, group in by_case.items() for r in group}


def resolve_param(runs: list[Run], text: str) -> str:
    """A parameter as the user names it (the --set path, `vehicle.overrides.X` for the vehicle's
    X, or the end of a varying path: `net_buoyancy_n`) -> the dotted path of the inputs."""
    text = text.strip()
    if text.startswith("vehicle.overrides."):
        text = "vehicle." + text[len("vehicle.overrides."):]
    params = varying(runs)
    if text in params or any(text in r.inputs for r in runs):
        return text
    ends = [p for p in params if p.endswith("." + text) or any(m.endswith("." + text) for m in members(p))]
    if len(ends) == 1:
        return ends[0]
    known = ", ".join(params) or "none: every run was given the same inputs"
    what = f"matches {len(ends)} of them" if ends else "is not one of them"
    raise CompareError(f"--against {text}: {what}; the parameters that differ between these runs: {known}")


def variants(runs: list[Run], params: list[str]) -> list[tuple[tuple, list[Run]]]:
    """The runs grouped by their values of `params` (replicates together), in first-seen order."""
    groups: dict[str, tuple[tuple, list[Run]]] = {}
    for r in runs:
        key = tuple(value(r, p) for p in params)
        groups.setdefault(json.dumps(key, default=str), (key, []))[1].append(r)
    return list(groups.values())
