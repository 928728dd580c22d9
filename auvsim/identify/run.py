"""`auvsim identify LOG... -o overlay.yaml`: the identification from logs to overlay, report and plots.

Steps: find each log (a bus log or a run folder), the starting vehicle (--vehicle, else the
vehicle the first log's run flew) and the signals' delays (--delay, else the run's sensors);
per log the series (`series`); per DOF the logs that excite it (EXCITATION_MIN) and its fit
(`fit`); the thrusters' lag (`lag`); the overlay (`overlay`), checked by merging it over the
starting vehicle and validating the result; the held-out logs (--validate) predicted by the
identified model and by the starting vehicle; the report and the plots.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from auvsim.identify.fit import CORRELATION_LIMIT, LAG, DofFit, fit_dof, lag_thrusters, prediction_error
from auvsim.identify.lag import LagEstimate, fit_lags
from auvsim.identify.logs import (IdentifyError, find_log, read_series, resolved_run, run_delays, run_vehicle,
                                  vehicle_file)
from auvsim.identify.model import DOF_INDEX, FITTED_DOFS, VehicleModel
from auvsim.identify.overlay import added_mass_resolved, overlay_mapping, overlay_yaml
from auvsim.identify.series import LogSeries, NavDelays, excitation

# A log takes part in a DOF's fit when the RMS of the DOF's thruster force in it is at least this
# fraction of the most the thrusters can give the DOF. The shipped excitation logs reach 0.15-0.45
# in their DOF. The tested Gavia's yaw log also gives 0.11 in sway (its pair has unequal forward
# and backward slopes): it takes part, the spinning hull's rigid-body Coriolis load being known.
EXCITATION_MIN = 0.10
DELAY_SIGNALS = ("position", "depth", "heading", "velocity", "angular_velocity")


@dataclass
class Validation:
    source: str
    dof: str
    rms_identified: float
    rms_start: float
    unit: str
    times: object = None
    measured: object = None
    predicted_identified: object = None
    predicted_start: object = None
    noise_std: Optional[float] = None   # the velocity sensor's noise floor in the log's run [unit], None: not known
    velocity_source: str = "measured"   # "measured" (DVL, gyro) or "differentiated" (from positions, heading)


@dataclass
class IdentifyResult:
    vehicle: VehicleModel
    vehicle_source: str
    logs: list[str]
    excitation: dict[str, dict[str, float]]      # log -> DOF -> fraction
    fits: dict[str, DofFit]
    lags: list[LagEstimate]
    notes: list[str]
    overlay: dict
    overlay_notes: dict[str, str]
    overlay_text: str
    validations: list[Validation] = field(default_factory=list)
    wall_s: float = 0.0


def parse_delays(items: list[str]) -> dict[str, float]:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or name not in DELAY_SIGNALS:
            raise IdentifyError(f"--delay {item!r}: expected SIGNAL=SECONDS with SIGNAL one of "
                                f"{', '.join(DELAY_SIGNALS)}")
        try:
            v = float(value)
        except ValueError:
            raise IdentifyError(f"--delay {item!r}: {value!r} is not a number of seconds") from None
        if not math.isfinite(v) or v < 0:
            raise IdentifyError(f"--delay {item!r}: expected a delay of 0 s or more")
        out[name] = v
    return out


def sensor_noise_std(run_folder, dof: str) -> Optional[float]:
    """The noise floor of the sensor that measures the DOF's velocity in the run: its noise std and
    its quantizer's step q (a uniform error of std q / sqrt(12)) added in quadrature, from the
    resolved scenario's sensors.velocity (m/s) or sensors.angular_velocity (deg/s, returned in
    rad/s); None when the log has no run folder."""
    resolved = resolved_run(run_folder)
    if resolved is None:
        return None
    sensors = (resolved.get("scenario") or {}).get("sensors") or {}
    if dof == "yaw":
        s = sensors.get("angular_velocity") or {}
        std, step = (math.radians(float(s.get(k) or 0.0)) for k in ("noise_std_deg_s", "resolution_deg_s"))
    else:
        s = sensors.get("velocity") or {}
        std, step = (float(s.get(k) or 0.0) for k in ("noise_std_m_s", "resolution_m_s"))
    return math.hypot(std, step / math.sqrt(12.0))


def _delays(run_folder, override: dict[str, float]) -> NavDelays:
    """The run's sensor delays (0 for a log off a run folder), each replaced by --delay when given."""
    base = run_delays(run_folder) or NavDelays()
    return NavDelays(**{f"{k}_s": override.get(k, getattr(base, f"{k}_s")) for k in DELAY_SIGNALS})


def identify(log_args: list[str], vehicle_path: Optional[str] = None, validate_args: tuple[str, ...] = (),
             dofs: Optional[list[str]] = None, delay_override: Optional[dict[str, float]] = None,
             channel_prefix: str = "", differentiate: bool = False) -> IdentifyResult:
    """The identification of the logs (no file written). `differentiate`: the velocities from the
    positions and heading even where the logs hold a DVL's and a gyro's."""
    t0 = time.perf_counter()
    delay_override = delay_override or {}
    logs = [find_log(a) for a in log_args]
    if vehicle_path is not None:
        resolved = resolved_run(logs[0].run_folder)
        rho = float(resolved["scenario"]["environment"]["water_density_kg_m3"]) if resolved else 1000.0
        vehicle, raw = vehicle_file(vehicle_path, rho)
        vsource = str(vehicle_path)
    elif logs[0].run_folder is not None:
        vehicle, raw = run_vehicle(logs[0].run_folder)
        vsource = f"the vehicle the run flew ({logs[0].run_folder / 'scenario.resolved.yaml'})"
    else:
        raise IdentifyError(f"{logs[0].path}: not in a run folder (no scenario.resolved.yaml beside it): give the "
                            f"vehicle the log was flown with, --vehicle FILE")
    series = [read_series(lf, vehicle, _delays(lf.run_folder, delay_override), channel_prefix,
                          differentiate=differentiate) for lf in logs]
    exc = {s.source: excitation([s], vehicle) for s in series}
    wanted = list(dofs) if dofs else list(FITTED_DOFS)
    for d in wanted:
        if d not in FITTED_DOFS:
            raise IdentifyError(f"--dofs: {d!r} is not a DOF the identification fits; expected some of "
                                f"{', '.join(FITTED_DOFS)}")
    lags, notes = fit_lags(series, vehicle)
    fit_vehicle = with_lags(vehicle, lags)  # the thrust between samples follows the identified lag
    fits: dict[str, DofFit] = {}
    for d in wanted:
        use = [s for s in series if exc[s.source][d] >= EXCITATION_MIN or (dofs and d in dofs)]
        if not use:
            notes.append(f"{d}: not excited by any log (thruster force RMS below {EXCITATION_MIN:.0%} of the most "
                         f"the thrusters give it): its coefficients are left to the vehicle file")
            continue
        fits[d] = fit_dof(use, d, fit_vehicle)
        lags += lag_from_trajectory(fits[d], use, fit_vehicle)
    notes.append("roll and pitch are not fitted: the thrusters of a torpedo hull hardly excite them, and the "
                 "restoring moment of the centre of buoyancy above the CG governs them (docs/physics.md)")
    overlay, onotes = overlay_mapping(fits, lags, vehicle, raw)
    _check_overlay(raw, overlay, vsource)
    header = [f"Vehicle overlay identified by `auvsim identify` from {len(logs)} log(s):"]
    header += [f"  {lf.path}" for lf in logs]
    header += [f"starting vehicle: {vsource}",
               "Use it as a scenario's vehicle.overrides over that vehicle (docs/identify.md)."]
    text = overlay_yaml(overlay, onotes, header)
    result = IdentifyResult(vehicle=vehicle, vehicle_source=vsource, logs=[str(lf.path) for lf in logs],
                            excitation=exc, fits=fits, lags=lags, notes=notes, overlay=overlay, overlay_notes=onotes,
                            overlay_text=text)
    for a in validate_args:
        lf = find_log(a)
        s = read_series(lf, vehicle, _delays(lf.run_folder, delay_override), channel_prefix,
                        differentiate=differentiate)
        e = excitation([s], vehicle)
        for d, f in fits.items():
            if e[d] < EXCITATION_MIN:
                continue
            identified = {n: est.value for n, est in f.estimates.items()}
            start = vehicle.true_parameters(d)
            rms_i, pred_i = prediction_error([s], d, identified, fit_vehicle)
            rms_s, pred_s = prediction_error([s], d, start, vehicle)
            result.validations.append(Validation(str(lf.path), d, rms_i, rms_s, "rad/s" if d == "yaw" else "m/s",
                                                 s.t_s, s.nu[:, DOF_INDEX[d]], pred_i[0], pred_s[0],
                                                 noise_std=sensor_noise_std(lf.run_folder, d),
                                                 velocity_source=s.velocity_source.get(d, "measured")))
    result.wall_s = time.perf_counter() - t0
    return result


def lag_from_trajectory(f: DofFit, series: list[LogSeries], vehicle: VehicleModel) -> list[LagEstimate]:
    """A first-order lag the DOF's trajectory fit took on (logs without measured thrust) as a lag estimate."""
    e = f.estimates.get(LAG)
    if e is None:
        return []
    idx = lag_thrusters(series, f.dof, vehicle)
    t = vehicle.thrusters[idx[0]]
    return [LagEstimate(t.model or t.name, [vehicle.thrusters[k].name for k in idx], "first_order",
                        {"time_constant_s": e.value}, {"time_constant_s": e.ci95},
                        {"time_constant_s": t.time_constant_s}, math.nan,
                        note=f"from the {f.dof} trajectory (no measured thrust)")]


def with_lags(vehicle: VehicleModel, lags: list[LagEstimate]) -> VehicleModel:
    """The vehicle with the identified first-order lags' time constants."""
    from dataclasses import replace
    tau = {n: g.values["time_constant_s"] for g in lags if g.lag_type == "first_order" and g.identified()
           for n in g.thrusters}
    return replace(vehicle, thrusters=tuple(replace(t, time_constant_s=tau[t.name]) if t.name in tau else t
                                            for t in vehicle.thrusters))


def _check_overlay(raw: dict, overlay: dict, vsource: str) -> None:
    """The overlay merged over the starting vehicle must be a valid vehicle (what vehicle.overrides does)."""
    from pydantic import ValidationError

    from auvsim.schema import Vehicle
    from auvsim.schema.yaml_files import deep_merge
    try:
        Vehicle.model_validate(deep_merge(raw, overlay))
    except ValidationError as e:  # a defect of the identification, not of the input
        raise RuntimeError(f"the identified overlay does not validate over {vsource}: {e}") from None


# ----------------------------------------------------------------------------- report

def _status(e) -> str:
    if e.fixed:
        return "held"
    if e.conditional:
        return "not separated"
    return "identified" if e.identified else "not identified"


# The report's table: effective values are those of the equation of motion (docs/identify.md); the
# vehicle file's quadratic damping is the effective one over the DOF's tuner.
TABLE_HEAD = (f"  {'parameter':16s} {'effective':>11s} {'+- 95 %':>9s} {'in the vehicle file':>22s} "
              f"{'start (EOM)':>12s} {'start vehicle':>13s}  {'unit':9s} status")


def _row(name: str, value: float, ci: float, in_file: str, start: float, vehicle: float, unit: str,
         status: str) -> str:
    ci_text = "-" if not math.isfinite(ci) else f"{ci:.3g}"
    return (f"  {name:16s} {value:11.5g} {ci_text:>9s} {in_file:>22s} {start:12.5g} {vehicle:13.5g}  "
            f"{unit or '-':9s} {status}")


def in_vehicle_file(name: str, value: float, ci: float, tuner: float) -> str:
    """What the vehicle file (and the overlay) holds for an effective value: the quadratic damping
    over the DOF's tuner, the linear damping and the net buoyancy as they are; '-' for the inertia
    (the file gives the mass and the added mass)."""
    if name == "inertia" or name == LAG:
        return "-"
    scale = tuner if name == "quadratic" and tuner > 0 else 1.0
    ci_text = "" if not math.isfinite(ci) else f" +- {ci / scale:.2g}"
    return f"{value / scale:.6g}{ci_text}"


def _file_value(name: str, value: float, tuner: float) -> Optional[float]:
    """The vehicle file's value of an effective estimate (None for the inertia and a lag)."""
    if name in ("inertia", LAG):
        return None
    return value / tuner if name == "quadratic" and tuner > 0 else value


def noise_verdict(val: Validation) -> str:
    """Whether the identified model's prediction error is within the sensor's noise: its RMS against
    the noise floor of the sensor the velocity came from (a perfect model's RMS against measured
    velocities is that floor; up to 10 % above it counts as within, room for the small model error
    of an estimate inside its interval)."""
    if val.velocity_source != "measured":
        return "velocity differentiated from positions: the sensor's noise std does not bound it"
    if val.noise_std is None:
        return "the sensor's noise is not known (no run folder beside the log)"
    if val.noise_std <= 0.0:
        return "noiseless sensor: all of it is model error"
    ratio = val.rms_identified / val.noise_std
    where = "within the noise" if ratio <= 1.0 + 0.1 else f"{ratio:.2g} times the noise"
    return f"{where} (the sensor's noise floor {val.noise_std:.3g} {val.unit})"


def report_text(r: IdentifyResult) -> str:
    v = r.vehicle
    lines = [f"auvsim identify: {len(r.logs)} log(s), starting vehicle {v.name} ({r.vehicle_source})"]
    for src, exc in r.excitation.items():
        lines.append(f"  {src}: excitation " + ", ".join(f"{d} {exc[d]:.2f}" for d in FITTED_DOFS))
    for d, f in r.fits.items():
        i = DOF_INDEX[d]
        tuner = v.tuner[i]
        lines.append("")
        lines.append(f"{d}: {len(f.sources)} log(s) (velocity {', '.join(sorted(set(f.velocity_sources)))}), "
                     f"{f.n_samples} samples, RMS residual {f.rms_residual:.4g} "
                     f"{'rad/s' if d == 'yaw' else 'm/s'}; condition of the scaled Jacobian {f.condition:.3g}, "
                     f"singular values {', '.join(f'{x:.3g}' for x in f.singular_values)}")
        lines.append(f"  effective, start (EOM), start vehicle: values in the equation of motion; in the vehicle "
                     f"file: what the overlay writes (quadratic = effective / tuner {tuner:g})")
        lines.append(TABLE_HEAD)
        true = v.true_parameters(d)
        for g in r.lags:
            if g.note == f"from the {d} trajectory (no measured thrust)":
                true[LAG] = g.vehicle["time_constant_s"]
        for name, e in f.estimates.items():
            lines.append(_row(name, e.value, e.ci95, in_vehicle_file(name, e.value, e.ci95, tuner), e.start,
                              true.get(name, math.nan), e.unit, _status(e)))
        inertia = f.estimates["inertia"]
        rigid = v.rigid_inertia(d)
        resolved_ = added_mass_resolved(inertia, rigid)
        lines.append(_row("added mass", inertia.value - rigid, inertia.ci95,
                          f"{inertia.value - rigid:.6g} +- {inertia.ci95:.2g}" if resolved_ else "-",
                          inertia.start - rigid, v.added_mass[i], inertia.unit,
                          "identified" if resolved_ else "not resolved (interval wider than a tenth of it)"))
        for a, b, c in f.not_separated:
            lines.append(f"  not separated: {a} and {b} (correlation {c:+.4f}, beyond +-{CORRELATION_LIMIT})")
        for name, e in f.estimates.items():
            if e.note:
                lines.append(f"  {name}: {e.note}")
    if r.lags:
        lines.append("")
        lines.append("thruster lag:")
        for lag in r.lags:
            vals = ", ".join(f"{k} {lag.values[k]:.4g} +- {lag.ci95[k]:.2g} (vehicle {lag.vehicle[k]:.4g})"
                             for k in lag.values)
            how = lag.note or f"RMS {lag.rms_n:.3g} N"
            lines.append(f"  {lag.group} ({', '.join(lag.thrusters)}): {lag.lag_type} {vals}; {how}")
    for n in r.notes:
        lines.append(f"note: {n}")
    if r.validations:
        lines.append("")
        lines.append("validation on logs not fitted: RMS prediction error, identified vs starting vehicle")
        for val in r.validations:
            lines.append(f"  {val.dof} {val.source}: identified {val.rms_identified:.4g} {val.unit}, starting "
                         f"vehicle {val.rms_start:.4g} {val.unit}; {noise_verdict(val)}")
    lines.append(f"wall time {r.wall_s:.2f} s")
    return "\n".join(lines)


def report_json(r: IdentifyResult) -> dict:
    return {
        "vehicle": r.vehicle.name, "vehicle_source": r.vehicle_source, "logs": r.logs, "excitation": r.excitation,
        "dofs": {d: {"estimates": {n: {"value": e.value, "ci95": e.ci95 if math.isfinite(e.ci95) else None,
                                       "start": e.start, "unit": e.unit, "status": _status(e), "note": e.note,
                                       "in_vehicle_file": _file_value(n, e.value, r.vehicle.tuner[DOF_INDEX[d]])}
                                   for n, e in f.estimates.items()},
                     "vehicle": r.vehicle.true_parameters(d), "rigid_inertia": r.vehicle.rigid_inertia(d),
                     "not_separated": [list(p) for p in f.not_separated], "condition": f.condition,
                     "singular_values": [float(x) for x in f.singular_values], "rms_residual": f.rms_residual,
                     "n_samples": f.n_samples, "logs": f.sources}
                 for d, f in r.fits.items()},
        "lags": [{"group": g.group, "thrusters": g.thrusters, "type": g.lag_type, "values": g.values,
                  "ci95": g.ci95, "vehicle": g.vehicle, "rms_n": g.rms_n} for g in r.lags],
        "notes": r.notes, "overlay": r.overlay,
        "validation": [{"log": v.source, "dof": v.dof, "rms_identified": v.rms_identified, "rms_start": v.rms_start,
                        "unit": v.unit, "sensor_noise_std": v.noise_std, "velocity_source": v.velocity_source}
                       for v in r.validations],
        "wall_s": r.wall_s,
    }


def main(args) -> int:
    """The `auvsim identify` subcommand (args from auvsim/cli.py)."""
    try:
        delays = parse_delays(args.delay or [])
        dofs = [d.strip() for d in args.dofs.split(",")] if args.dofs else None
        result = identify(args.logs, args.vehicle, tuple(args.validate or ()), dofs, delays, args.channel_prefix,
                          args.differentiate)
    except IdentifyError as e:
        import sys
        print(f"auvsim identify: {e}", file=sys.stderr)
        return 2
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(result.overlay_text)
    print(report_text(result))
    print(f"overlay: {out}")
    if args.report:
        Path(args.report).write_text(json.dumps(report_json(result), indent=1) + "\n")
        print(f"report: {args.report}")
    if not args.no_plots:
        from auvsim.identify.plots import write_plots
        for p in write_plots(result, out.parent, out.stem):
            print(f"plot: {p}")
    return 0
