"""The numbers of a run's `metrics.json` as the comparison names them: dotted paths to numeric
leaves (`energy_J.total`, `average_power_W.per_thruster.sway_fore`,
`step_response.sway.overshoot`), each with its unit (docs/metrics.md); angles are shown in
degrees."""
from __future__ import annotations

import math
from typing import Optional

from auvsim.compare.runs import CompareError, Run, did_you_mean, flatten, unit_of

# Sections that describe how the run was carried out, not what the vehicle did: left out of the
# names a wrong --metric lists (they can still be plotted).
BOOKKEEPING = ("processes", "clock_timing", "bus", "commands", "lockstep_participants", "log_messages_skipped",
               "cpus", "wall_timeout", "success", "skipped", "seed", "run_id", "ticks", "watchdog_tripped_ticks")
UNIT_SECTIONS = {"energy_J": "J", "average_power_W": "W", "peak_thrust_N": "N"}
FRACTIONS = ("overshoot", "coverage", "coverage_min", "coverage_min_mapped", "coverage_planner")


def numeric_leaves(metrics: dict) -> dict[str, float]:
    return {k: float(v) for k, v in flatten(metrics).items()
            if isinstance(v, (int, float)) and not isinstance(v, bool)}


def known_metrics(runs: list[Run]) -> list[str]:
    names: dict[str, None] = {}
    for r in runs:
        names.update(dict.fromkeys(numeric_leaves(r.metrics)))
    return list(names)


def metric_unit(run: Run, name: str) -> str:
    """The unit of a metric: its section's `unit` (step response, tracking), the unit its name or
    section carries (`rise_time_s`, `energy_J`), `fraction` for overshoot and coverage."""
    parts = name.split(".")
    node = run.metrics
    for p in parts[:-1]:
        node = node.get(p, {}) if isinstance(node, dict) else {}
    if isinstance(node, dict) and isinstance(node.get("unit"), str) and parts[-1] in (
            "start", "target", "settling_band", "steady_state_error", "rms", "max"):
        return node["unit"]
    if parts[-1] in FRACTIONS:
        return "fraction"
    if parts[0] in UNIT_SECTIONS:
        return UNIT_SECTIONS[parts[0]]
    for p in reversed(parts):
        _, unit = unit_of(p)
        if unit:
            return unit
    return ""


def check_metric(runs: list[Run], name: str) -> None:
    known = known_metrics(runs)
    if name not in known:
        shown = [k for k in known if k.split(".")[0] not in BOOKKEEPING]
        from auvsim.compare.signals import compact_names
        raise CompareError(f"unknown metric '{name}'{did_you_mean(name, known)}; the numbers these runs' "
                           f"metrics.json hold: {compact_names(shown)}")


def metric_value(run: Run, name: str) -> Optional[float]:
    """The run's value [in the unit `display_unit` gives], or None where its metrics.json has
    none (a step that never settled)."""
    v = numeric_leaves(run.metrics).get(name)
    if v is None or not math.isfinite(v):
        return None
    return math.degrees(v) if metric_unit(run, name) == "rad" else v


def display_unit(run: Run, name: str) -> str:
    unit = metric_unit(run, name)
    return "deg" if unit == "rad" else unit
