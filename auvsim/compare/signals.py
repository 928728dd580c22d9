"""The signals of a run's bus log, named by quantity, frame and unit.

| name | channel | what |
|---|---|---|
| `position_ned_m.north`, `.east`, `.down` | AUV_STATE | true CG position in NED (down is depth) [m] |
| `attitude_ned_deg.roll`, `.pitch`, `.yaw` | AUV_STATE | ZYX Euler angles against NED; yaw unwrapped [deg] |
| `velocity_body_m_s.surge`, `.sway`, `.heave` | AUV_STATE | u, v, w over ground, body frame [m/s] |
| `angular_velocity_body_deg_s.roll`, `.pitch`, `.yaw` | AUV_STATE | p, q, r, body frame [deg/s] |
| `nav.` + any of the four above | AUV_NAV | the same as the vehicle measured it (delayed, quantized); a gap where its valid bit is clear |
| `thrust_n.<thruster>` | AUV_THRUSTER_STATE | delivered thrust [N] |
| `command.<thruster>` | AUV_THRUSTER_STATE | command applied [-1, 1] |
| `power_w.<thruster>`, `power_w.total` | AUV_THRUSTER_STATE | electrical power [W] |
| `energy_j.<thruster>`, `energy_j.total` | AUV_THRUSTER_STATE | electrical energy since the start [J] |
| `force_body_n.surge`, `.sway`, `.heave` | AUV_THRUSTER_STATE | the thrusters' force on the hull, body frame [N] |
| `moment_body_n_m.roll`, `.pitch`, `.yaw` | AUV_THRUSTER_STATE | their moment about the CG, body frame [N m] (from each thruster's site in the resolved vehicle) |
| `autopilot.error_m.surge`, `.sway`, `.heave`, `autopilot.error_deg.yaw` | AUV_AUTOPILOT_STATUS | reference-model output minus measured, body frame [m, deg]; a gap while the DOF is not controlled |
| `autopilot.reference_m.*`, `autopilot.reference_deg.yaw` | AUV_AUTOPILOT_STATUS | the reference-model output [m, deg] |
| `autopilot.demand_n.surge`, `.sway`, `.heave`, `autopilot.demand_n_m.yaw` | AUV_AUTOPILOT_STATUS | demanded force [N] or moment [N m] |

(surge's error and reference are in m/s while the autopilot follows a surge-speed reference.)
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from auvbus.contract import VALID_ANGULAR_VELOCITY, VALID_ATTITUDE, VALID_DEPTH, VALID_POSITION, VALID_VELOCITY
from auvsim.compare.runs import CompareError, Run, did_you_mean

Series = tuple[np.ndarray, np.ndarray]  # (time [s], values)


@dataclass(frozen=True)
class Signal:
    name: str
    label: str   # axis label with its unit
    channel: str
    read: Callable[[Run], Series]


def _time(msgs: list) -> np.ndarray:
    return np.array([m.utime for m in msgs], dtype=float) * 1e-6


def _unwrap_deg(rad: np.ndarray) -> np.ndarray:
    out = np.full(rad.shape, np.nan)
    ok = np.isfinite(rad)
    out[ok] = np.degrees(np.unwrap(rad[ok]))
    return out


# (name, field, axis names, scale, unit, title, nav valid bit per axis)
_MOTION = (
    ("position_ned_m", "position_ned", ("north", "east", "down"), 1.0, "m", "{axis} position (NED)",
     (VALID_POSITION, VALID_POSITION, VALID_DEPTH)),
    ("attitude_ned_deg", "rpy", ("roll", "pitch", "yaw"), None, "deg", "{axis} (NED)", (VALID_ATTITUDE,) * 3),
    ("velocity_body_m_s", "velocity_body", ("surge", "sway", "heave"), 1.0, "m/s", "{axis} velocity (body)",
     (VALID_VELOCITY,) * 3),
    ("angular_velocity_body_deg_s", "angular_velocity_body", ("roll", "pitch", "yaw"), float(np.degrees(1.0)),
     "deg/s", "{axis} rate (body)", (VALID_ANGULAR_VELOCITY,) * 3),
)


def _motion_reader(channel: str, fieldname: str, i: int, scale, bit: int) -> Callable[[Run], Series]:
    def read(run: Run) -> Series:
        msgs = run.messages(channel)
        t = _time(msgs)
        v = np.array([getattr(m, fieldname)[i] for m in msgs], dtype=float)
        if channel == "AUV_NAV":
            v[np.array([(m.valid & bit) == 0 for m in msgs], dtype=bool)] = np.nan
        if scale is None:  # an angle: degrees, yaw unwrapped
            return t, _unwrap_deg(v) if i == 2 else np.degrees(v)
        return t, v * scale
    return read


def _thruster_names(run: Run) -> list[str]:
    names = [str(t["name"]) for t in run.thrusters if "name" in t]
    if names:
        return names
    msgs = run.messages("AUV_THRUSTER_STATE")
    return list(msgs[-1].names) if msgs else []


def _thruster_reader(fieldname: str, name: str) -> Callable[[Run], Series]:
    def read(run: Run) -> Series:
        msgs = run.messages("AUV_THRUSTER_STATE")
        if not msgs:
            return np.zeros(0), np.zeros(0)
        names = list(msgs[-1].names)
        if name == "total":
            return _time(msgs), np.array([sum(getattr(m, fieldname)) for m in msgs], dtype=float)
        if name not in names:
            raise CompareError(f"{run.log_path}: its thruster telemetry has no thruster '{name}' "
                               f"(it has {', '.join(names)})")
        i = names.index(name)
        return _time(msgs), np.array([getattr(m, fieldname)[i] for m in msgs], dtype=float)
    return read


def _wrench_reader(moment: bool, i: int) -> Callable[[Run], Series]:
    def read(run: Run) -> Series:
        msgs = run.messages("AUV_THRUSTER_STATE")
        if not msgs:
            return np.zeros(0), np.zeros(0)
        sites = {str(t["name"]): (np.array(t["position_body_m"], dtype=float), np.array(t["direction_body"], dtype=float))
                 for t in run.thrusters}
        names = list(msgs[-1].names)
        unknown = [n for n in names if n not in sites]
        if unknown:
            raise CompareError(f"{run.path}: the resolved vehicle gives no site for thruster '{unknown[0]}', so its "
                               f"force and moment on the hull are not known")
        thrust = np.array([m.thrust for m in msgs], dtype=float)             # (ticks, thrusters) [N]
        arms = np.array([np.cross(sites[n][0], sites[n][1]) if moment else sites[n][1] for n in names])
        return _time(msgs), thrust @ arms[:, i]
    return read


_AUTOPILOT_DOFS = ("surge", "sway", "heave", "yaw")


def _status_reader(fieldname: str, dof: str) -> Callable[[Run], Series]:
    def read(run: Run) -> Series:
        msgs = run.messages("AUV_AUTOPILOT_STATUS")
        if not msgs:
            return np.zeros(0), np.zeros(0)
        dofs = list(msgs[-1].dof_names)
        if dof not in dofs:
            raise CompareError(f"{run.log_path}: the autopilot's status has no DOF '{dof}' (it has {', '.join(dofs)})")
        i = dofs.index(dof)
        v = np.array([getattr(m, fieldname)[i] if m.enabled[i] else np.nan for m in msgs], dtype=float)
        if dof == "yaw" and fieldname != "demand":
            v = _unwrap_deg(v) if fieldname == "reference" else np.degrees(v)
        return _time(msgs), v
    return read


def known_signals(run: Run) -> dict[str, Signal]:
    """Every signal the run can give, by name (the thruster names are the run's)."""
    out: dict[str, Signal] = {}
    for channel, prefix, who in (("AUV_STATE", "", "true"), ("AUV_NAV", "nav.", "measured")):
        for name, fieldname, axes, scale, unit, title, bits in _MOTION:
            for i, axis in enumerate(axes):
                full = f"{prefix}{name}.{axis}"
                text = "depth (NED down)" if full.endswith("position_ned_m.down") else title.format(axis=axis)
                out[full] = Signal(full, f"{who} {text} [{unit}]", channel,
                                   _motion_reader(channel, fieldname, i, scale, bits[i]))
    thrusters = _thruster_names(run)
    for name, fieldname, unit, title in (("thrust_n", "thrust", "N", "thrust"),
                                         ("command", "command_applied", "-1 .. 1", "command"),
                                         ("power_w", "power", "W", "power"), ("energy_j", "energy", "J", "energy")):
        for thruster in thrusters + (["total"] if name in ("power_w", "energy_j") else []):
            full = f"{name}.{thruster}"
            who = "all thrusters'" if thruster == "total" else thruster
            out[full] = Signal(full, f"{who} {title} [{unit}]", "AUV_THRUSTER_STATE", _thruster_reader(fieldname, thruster))
    if run.thrusters:
        for i, axis in enumerate(("surge", "sway", "heave")):
            out[f"force_body_n.{axis}"] = Signal(f"force_body_n.{axis}", f"thrusters' {axis} force (body) [N]",
                                                 "AUV_THRUSTER_STATE", _wrench_reader(False, i))
        for i, axis in enumerate(("roll", "pitch", "yaw")):
            out[f"moment_body_n_m.{axis}"] = Signal(f"moment_body_n_m.{axis}", f"thrusters' {axis} moment (body) [N m]",
                                                    "AUV_THRUSTER_STATE", _wrench_reader(True, i))
    for fieldname, title in (("error", "error"), ("reference", "reference"), ("demand", "demand")):
        for dof in _AUTOPILOT_DOFS:
            if fieldname == "demand":
                unit_key, unit = ("n_m", "N m") if dof == "yaw" else ("n", "N")
            else:
                unit_key, unit = ("deg", "deg") if dof == "yaw" else ("m", "m")
            full = f"autopilot.{fieldname}_{unit_key}.{dof}"
            out[full] = Signal(full, f"autopilot {dof} {title} [{unit}]", "AUV_AUTOPILOT_STATUS",
                               _status_reader(fieldname, dof))
    return out


def compact_names(names: list[str]) -> str:
    """`position_ned_m.{north, east, down}, ...`: names grouped by what comes before their last dot."""
    groups: dict[str, list[str]] = {}
    for n in names:
        head, _, tail = n.rpartition(".")
        groups.setdefault(head, []).append(tail)
    return ", ".join(f"{h}.{{{', '.join(t)}}}" if h and len(t) > 1 else (f"{h}.{t[0]}" if h else t[0])
                     for h, t in groups.items())


def read_signal(run: Run, sig: Signal) -> Series:
    """(time [s], values) of the signal; CompareError when the log has no message it is read from
    (naming the channel and why its messages were left out, if they were)."""
    t, y = sig.read(run)
    if t.size == 0:
        why = run.skipped.get(sig.channel)
        detail = (" (its " + ", ".join(f"{n} {reason}" for reason, n in why.items()) + ")") if why else ""
        raise CompareError(f"{run.log_path}: no {sig.channel} message to draw {sig.name} from{detail}")
    return t, y


def signal(run: Run, name: str) -> Series:
    """(time [s], values) of one signal of the run; CompareError naming the known ones for an
    unknown name."""
    known = known_signals(run)
    if name not in known:
        raise CompareError(f"unknown signal '{name}'{did_you_mean(name, list(known))}; known signals of {run.path}: "
                           f"{compact_names(list(known))}")
    return read_signal(run, known[name])
