"""summary.png: a run's time series in the thesis's multi-plot style (fig. 3.19): position or
heading per DOF (truth, measured, and the autopilot's reference where there is one), body
velocities, yaw rate, thrust and power per thruster.

Drawn honestly (auvsim.plots.series): a panel that moves by less than its floor (the sensor's
resolution, else a floor per unit) is drawn on a fixed range about its mean; headings are
unwrapped and the measured heading and the reference drawn beside the truth, not a turn apart;
the mission's phases are background bands; a quantity has one colour in every panel
(auvsim.plots.style); legends sit above the data; time is in seconds."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from auvbus.contract import (VALID_ANGULAR_VELOCITY, VALID_ATTITUDE, VALID_DEPTH, VALID_POSITION,  # noqa: E402
                             VALID_VELOCITY)
from auvsim.plots import style  # noqa: E402
from auvsim.plots.series import (beside, coinciding, floor_for, honest_limits, on_truth, phase_runs,  # noqa: E402
                                 status_reference_ned, unwrapped_deg, visible_phases)

TIME_LABEL = "t [s]"
# Sensors of plant_config.json (SI: rad for angles) whose resolution is a panel's floor.
SENSOR_OF_PANEL = {"north": "position", "east": "position", "depth": "depth", "heading": "heading",
                   "velocity": "velocity", "yaw_rate": "angular_velocity"}


def sensor_resolutions(run_dir: Path) -> dict[str, float]:
    """{sensor: resolution} in SI units [m, rad, m/s, rad/s] from the run folder's plant_config.json
    (the plant's own config, written by the launcher); empty without one."""
    try:
        sensors = json.loads((run_dir / "plant_config.json").read_text()).get("sensors", {})
    except (OSError, ValueError, AttributeError):
        return {}
    out = {}
    for name, cfg in sensors.items():
        if isinstance(cfg, dict) and isinstance(cfg.get("resolution"), (int, float)):
            out[name] = float(cfg["resolution"])
    return out


def panel_floors(resolutions: dict[str, float]) -> dict[str, float]:
    """Each panel's floor in the unit it is drawn in (angles in degrees)."""
    def res(panel: str, scale: float = 1.0) -> Optional[float]:
        r = resolutions.get(SENSOR_OF_PANEL[panel])
        return None if r is None else r * scale
    return {"north": floor_for("m", res("north")), "east": floor_for("m", res("east")),
            "depth": floor_for("m", res("depth")), "heading": floor_for("deg", res("heading", np.degrees(1.0))),
            "velocity": floor_for("m/s", res("velocity")),
            "yaw_rate": floor_for("deg/s", res("yaw_rate", np.degrees(1.0))),
            "thrust": floor_for("N"), "power": floor_for("W"), "command": floor_for("-")}


def energy_text(energy_j: float) -> str:
    """An energy as people write it: 81.2 J, 23.1 kJ."""
    return f"{energy_j:.1f} J" if abs(energy_j) < 1e3 else f"{energy_j / 1e3:.1f} kJ"


def _degrees(series):
    return None if series is None else (series[0], np.degrees(series[1]))


def _status_reference(status: list, dof: str):
    """(time, reference) of one DOF of the autopilot status while it was enabled."""
    if not status or dof not in status[-1].dof_names:
        return None
    i = list(status[-1].dof_names).index(dof)
    t = np.array([m.utime for m in status]) * 1e-6
    ref = np.array([m.reference[i] if m.enabled[i] else np.nan for m in status])
    return (t, ref) if np.isfinite(ref).any() else None


def _legend_above(ax, extra: list | None = None) -> None:
    """The panel's legend in one row above its data (outside it)."""
    handles, labels = ax.get_legend_handles_labels()
    for h in extra or []:
        handles.append(h)
        labels.append(h.get_label())
    if handles:
        ax.legend(handles, labels, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=min(len(handles), 6),
                  fontsize=7.5, frameon=False, borderaxespad=0.2, handlelength=2.2, columnspacing=1.0)


def _limit(ax, curves, floor: float, unit: str) -> None:
    """A panel that moves by less than `floor` gets the fixed range, and says so."""
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    if not any(np.isfinite(np.asarray(c, dtype=float)).any() for c in curves):
        ax.text(0.5, 0.5, "not in the log", transform=ax.transAxes, ha="center", va="center", color=style.GREY)
        return
    lim = honest_limits(curves, floor)
    if lim is not None:
        ax.set_ylim(*lim)
        ax.text(0.995, 0.03, f"moves by less than {floor:g} {unit}: drawn on a fixed range", transform=ax.transAxes,
                ha="right", va="bottom", fontsize=7, color=style.GREY)


def _phase_bands(axes, runs) -> list:
    """Faint bands per mission phase on every panel; returns the legend patches of the phases whose
    bands can be seen (visible_phases)."""
    for t0, t1, phase in runs:
        for ax in axes:
            ax.axvspan(t0, t1, color=style.phase_colour(phase), alpha=style.PHASE_BAND_ALPHA, lw=0, zorder=0)
    return [Patch(fc=style.phase_colour(p), alpha=style.PHASE_BAND_ALPHA, ec="none", label=style.phase_name(p))
            for p in visible_phases(runs)]  # the key shows the band as drawn


def draw_summary(msgs: dict, out_png: Path, title: str, resolutions: dict[str, float]) -> bool:
    """Writes summary.png from the decoded log; returns False when the log holds neither vehicle
    state nor navigation."""
    fig = summary_figure(msgs, title, resolutions)
    if fig is None:
        return False
    fig.savefig(out_png, dpi=90)
    plt.close(fig)
    return True


def summary_figure(msgs: dict, title: str, resolutions: dict[str, float]):
    """The summary figure (4 x 2 panels: north, east, depth, heading, body velocity, yaw rate,
    thrust, power), or None when the log holds neither vehicle state nor navigation. Without
    AUV_STATE (a real vehicle, a nav-only plant) the measured navigation is plotted alone."""
    states = msgs.get("AUV_STATE", [])
    nav = msgs.get("AUV_NAV", [])
    if not states and not nav:
        return None
    floors = panel_floors(resolutions)
    primary = states or nav  # vehicle_state_t and nav_t share these field names
    t = np.array([s.utime for s in primary]) * 1e-6
    pos = np.array([s.position_ned for s in primary])
    heading_rad = np.array([s.rpy[2] for s in primary])
    vel = np.array([s.velocity_body for s in primary])
    rate_deg = np.degrees(np.array([s.angular_velocity_body[2] for s in primary]))
    if not states:  # navigation: what its validity bits leave out is a gap
        valid = np.array([n.valid for n in nav])
        for bits, values in ((VALID_ATTITUDE, heading_rad[:, None]), (VALID_VELOCITY, vel),
                             (VALID_ANGULAR_VELOCITY, rate_deg[:, None])):
            values[(valid & bits) == 0] = np.nan
    heading_deg = unwrapped_deg(heading_rad)
    thr = msgs.get("AUV_THRUSTER_STATE", [])
    status = msgs.get("AUV_AUTOPILOT_STATUS", [])
    mission = msgs.get("AUV_MISSION_STATUS", [])

    fig, axes = plt.subplots(4, 2, figsize=(13, 13), sharex=True)
    fig.suptitle(title if states else f"{title}\n(no AUV_STATE in the log: measured navigation only)",
                 fontsize=11)
    tn = np.array([n.utime for n in nav]) * 1e-6
    ref_ned = status_reference_ned(status)
    horizontal = ((ref_ned[0], ref_ned[1]), (ref_ned[0], ref_ned[2])) if ref_ned is not None else (None, None)
    panels = [
        (axes[0, 0], "north", "North [m]", pos[:, 0], lambda n: n.position_ned[0], VALID_POSITION, horizontal[0]),
        (axes[0, 1], "east", "East [m]", pos[:, 1], lambda n: n.position_ned[1], VALID_POSITION, horizontal[1]),
        (axes[1, 0], "depth", "Depth [m]", pos[:, 2], lambda n: n.depth, VALID_DEPTH,
         _status_reference(status, "heave")),
        (axes[1, 1], "heading", "Heading [deg]", heading_deg, lambda n: np.degrees(n.rpy[2]), VALID_ATTITUDE,
         _degrees(_status_reference(status, "yaw"))),
    ]
    for ax, key, label, truth, measured, bit, ref in panels:
        angle = key == "heading"  # drawn beside the primary heading, whole turns apart or not
        curves = []
        if states:
            ax.plot(t, truth, label="truth", color=style.TRUTH, lw=1.4, zorder=3)
            curves.append(truth)
        if nav:
            values = np.array([measured(n) if n.valid & bit else np.nan for n in nav], dtype=float)
            values = beside(t, truth, tn, values) if angle else values
            hidden = bool(states) and on_truth(t, truth, tn, values, floors[key] / 10.0)
            # thinner, over the truth, which would hide it where they are a line's width apart; on it
            # (perfect sensors) dashed, and said so
            ax.plot(tn, values, "--" if hidden else "-", label="measured (= truth)" if hidden else "measured",
                    color=style.MEASURED, lw=1.3 if hidden else 0.9, zorder=3.5)
            curves.append(values)
        if ref is not None:
            r = beside(t, truth, ref[0], ref[1]) if angle else ref[1]
            ax.plot(ref[0], r, style.REFERENCE_STYLE, color=style.REFERENCE, lw=1.0, label="reference", zorder=4)
            curves.append(r)
        ax.set_ylabel(label)
        _limit(ax, curves, floors[key], "deg" if angle else "m")
    components = {"u": vel[:, 0], "v": vel[:, 1], "w": vel[:, 2]}
    same = coinciding(components, tolerance=floors["velocity"] / 10.0)  # u and w both 0 in a sway: both shown
    for (dof, curve), name in zip(components.items(), ("u (surge)", "v (sway)", "w (heave)")):
        label = f"{name} (= {same[dof]})" if dof in same else name
        axes[2, 0].plot(t, curve, "--" if dof in same else "-", label=label, color=style.VELOCITY_COLOURS[dof],
                        lw=1.3 if dof in same else 1.1)
    axes[2, 0].set_ylabel("Body velocity [m/s]")
    _limit(axes[2, 0], [vel[:, i] for i in range(3)], floors["velocity"], "m/s")
    axes[2, 1].plot(t, rate_deg, color=style.VELOCITY_COLOURS["r"], label="r (yaw rate)", lw=1.1)
    axes[2, 1].set_ylabel("Yaw rate [deg/s]")
    _limit(axes[2, 1], [rate_deg], floors["yaw_rate"], "deg/s")
    if thr:
        tt = np.array([m.utime for m in thr]) * 1e-6
        names = list(thr[-1].names)
        thrust = np.array([m.thrust for m in thr])
        power = np.array([m.power for m in thr])
        _thrusters(axes[3, 0], tt, names, thrust, floors["thrust"], "N")
        _thrusters(axes[3, 1], tt, names, power, floors["power"], "W")
    axes[3, 0].set_ylabel("Thrust [N]")
    axes[3, 1].set_ylabel("Electrical power [W]" + (f"\n(energy {energy_text(thr[-1].energy_total)})" if thr else ""))
    commands = msgs.get("AUV_THRUSTER_CMD", [])
    if not thr and commands:  # a plant without thruster telemetry: what was commanded
        names = sorted({n for m in commands for n in m.names})
        tc = np.array([m.utime for m in commands]) * 1e-6
        values = np.array([[dict(zip(m.names, m.command)).get(name, np.nan) for name in names] for m in commands])
        _thrusters(axes[3, 0], tc, names, values, floors["command"], "")
        axes[3, 0].set_ylabel("Command [-1, 1]")
        axes[3, 1].text(0.5, 0.5, "no AUV_THRUSTER_STATE in the log", transform=axes[3, 1].transAxes, ha="center",
                        va="center", color=style.GREY)
    elif not thr:
        for ax in axes[3]:
            ax.text(0.5, 0.5, "not in the log", transform=ax.transAxes, ha="center", va="center", color=style.GREY)
    bands = []
    if mission:
        runs = phase_runs(np.array([m.utime for m in mission]) * 1e-6, np.array([m.phase for m in mission]))
        bands = _phase_bands(list(axes.flat), runs)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
        _legend_above(ax)
    for ax in axes[3]:
        ax.set_xlabel(TIME_LABEL)
    if bands:
        fig.legend(handles=bands, loc="lower center", ncol=len(bands), fontsize=8, frameon=False,
                   title="mission phase (background)", title_fontsize=8, bbox_to_anchor=(0.5, 0.0))
    # fixed margins (tight_layout measured every label twice: most of the figure's cost): room for
    # the y labels, the legends above each panel and the phase legend at the bottom
    fig.subplots_adjust(left=0.075, right=0.985, top=0.93, bottom=0.085 if bands else 0.06, hspace=0.32,
                        wspace=0.2)
    return fig


def _thrusters(ax, t: np.ndarray, names: list[str], values: np.ndarray, floor: float, unit: str) -> None:
    """One curve per thruster that did something, in its colour and line style; a curve on top of
    an earlier one (a pair holding depth together) is drawn dashed over it and says so."""
    active = {name: values[:, i] for i, name in enumerate(names) if np.any(values[:, i] != 0.0)}
    same = coinciding(active, tolerance=floor)
    for name, curve in active.items():
        colour, line = style.thruster_style(name, names)
        label = f"{name} (= {same[name]})" if name in same else name
        ax.plot(t, curve, line, color=colour, label=label, lw=1.0 if line == "-" else 1.3)
    _limit(ax, list(active.values()), floor, unit)
