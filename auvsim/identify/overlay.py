"""The identified coefficients as a vehicle overlay: the keys of a vehicle file (docs/vehicles.md)
that `vehicle.overrides` merges over the starting vehicle (pure: estimates in, text out).

Only identified values are written (a parameter held at the starting vehicle's value or with a
95 % interval wider than fit.RELATIVE_CI_LIMIT of its value is left to the vehicle file and named
in a comment). The added mass is written as `added_mass.table`: a vehicle whose added mass comes
from a formula (ellipse, strip) gets a table with the formula's values in the DOFs not identified,
so nothing else changes. The quadratic damping is written as `quadratic` (the fit's effective value
over the vehicle's tuner), replacing a drag coefficient.
"""
from __future__ import annotations

import math
from typing import Optional

from auvsim.identify.fit import RELATIVE_CI_LIMIT, DofFit
from auvsim.identify.lag import LagEstimate
from auvsim.identify.model import DOF_INDEX, DOF_NAMES, VehicleModel


def _num(v: float) -> str:
    return f"{v:.6g}"


def overlay_mapping(fits: dict[str, DofFit], lags: list[LagEstimate], vehicle: VehicleModel,
                    vehicle_raw: dict) -> tuple[dict, dict[str, str]]:
    """(the overlay as a mapping, a comment per dotted key: the estimate's interval or why it was left out)."""
    out: dict = {}
    notes: dict[str, str] = {}
    table = list(vehicle.added_mass)
    table_changed = False
    for dof, f in fits.items():
        i = DOF_INDEX[dof]
        e = f.estimates["inertia"]
        rigid = vehicle.rigid_inertia(dof)
        added = e.value - rigid
        if added_mass_resolved(e, rigid):
            notes[f"added_mass.table.{dof}"] = (f"+- {e.ci95:.2g} (95 %), from the inertia {e.value:.5g} "
                                                f"{e.unit} minus the rigid {rigid:.5g}")
            table[i] = added
            table_changed = True
        elif e.identified:
            notes[f"added_mass.{dof}"] = (f"not identified: the inertia m + m_a = {e.value:.5g} +- {e.ci95:.2g} "
                                          f"{e.unit} is, but its added part {added:.3g} is not resolved from the "
                                          f"rigid {rigid:.5g} within a tenth: left to the vehicle file")
        else:
            notes[f"added_mass.{dof}"] = f"not identified ({_why(e)}): left to the vehicle file"
        d = {}
        tuner = vehicle.tuner[i]
        for key in ("linear", "quadratic"):
            e = f.estimates[key]
            if e.identified:
                value = e.value if key == "linear" else (e.value / tuner if tuner > 0 else e.value)
                d[key] = value
                notes[f"damping.{dof}.{key}"] = f"+- {e.ci95 / (tuner if key == 'quadratic' and tuner > 0 else 1):.2g} (95 %)"
            else:
                notes[f"damping.{dof}.{key}"] = f"not identified ({_why(e)}): left to the vehicle file"
        if "quadratic" in d:
            if tuner <= 0:
                d["tuner"] = 1.0
            raw_dof = (vehicle_raw.get("damping") or {}).get(dof) or {}
            if raw_dof.get("drag_coefficient") is not None:
                d["drag_coefficient"] = None
        if d:
            out.setdefault("damping", {})[dof] = d
        if dof == "heave":
            e = f.estimates["net_buoyancy_n"]
            if e.identified:
                out["net_buoyancy_n"] = e.value
                notes["net_buoyancy_n"] = f"+- {e.ci95:.2g} N (95 %)"
            else:
                notes["net_buoyancy_n"] = f"not identified ({_why(e)}): left to the vehicle file"
    if table_changed:
        out["added_mass"] = {"method": "table", "table": {d: table[DOF_INDEX[d]] for d in DOF_NAMES}}
    for lag in lags:
        if not lag.identified():
            notes[f"lag.{lag.group}"] = f"not identified (95 % interval {lag.ci95}): left to the vehicle file"
            continue
        spec = {"type": lag.lag_type, **lag.values}
        models = (vehicle_raw.get("thruster_models") or {})
        if lag.group in models:
            out.setdefault("thruster_models", {})[lag.group] = {"lag": spec}
        else:
            for name in lag.thrusters:
                out.setdefault("thrusters", {})[name] = {"lag": spec}
        notes[f"lag.{lag.group}"] = ", ".join(f"{k} +- {v:.2g}" for k, v in lag.ci95.items()) + " (95 %)"
    return out, notes


def added_mass_resolved(inertia, rigid: float) -> bool:
    """Whether the added part of an identified inertia is known within RELATIVE_CI_LIMIT of itself."""
    added = inertia.value - rigid
    return inertia.identified and added > 0.0 and inertia.ci95 <= RELATIVE_CI_LIMIT * added


def _why(e) -> str:
    if e.fixed:
        return "held at the starting vehicle's value"
    if not math.isfinite(e.ci95):
        return "no interval"
    return f"95 % interval +- {e.ci95:.3g} {e.unit} on {e.value:.4g}"


def overlay_yaml(overlay: dict, notes: dict[str, str], header: list[str]) -> str:
    """The overlay as YAML with a comment on each value (its interval) and the notes of what was left out."""
    lines = [f"# {h}" for h in header]
    left = [f"#   {k}: {v}" for k, v in notes.items() if "not identified" in v]
    if left:
        lines.append("# Left out or clipped:")
        lines.extend(left)

    def emit(node: dict, indent: int, path: str) -> None:
        for k, v in node.items():
            key = f"{path}.{k}" if path else k
            pad = "  " * indent
            if isinstance(v, dict):
                lines.append(f"{pad}{k}:")
                emit(v, indent + 1, key)
            else:
                text = "null" if v is None else (v if isinstance(v, str) else _num(v) if isinstance(v, float) else str(v))
                note = notes.get(key) or notes.get(_lag_key(key))
                lines.append(f"{pad}{k}: {text}" + (f"  # {note}" if note and "not identified" not in note else ""))
    emit(overlay, 0, "")
    return "\n".join(lines) + "\n"


def _lag_key(key: str) -> Optional[str]:
    parts = key.split(".")
    if len(parts) == 4 and parts[0] in ("thruster_models", "thrusters") and parts[2:] == ["lag", "type"]:
        return f"lag.{parts[1]}"
    return None
