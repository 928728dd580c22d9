"""Summary plot of a run in the thesis's multi-plot style (fig. 3.19): position or heading per
DOF (truth, measured, and the autopilot's reference where there is one), body velocities,
thrust and power per thruster."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from auvbus.contract import (VALID_ANGULAR_VELOCITY, VALID_ATTITUDE, VALID_DEPTH, VALID_POSITION,  # noqa: E402
                             VALID_VELOCITY)
from auvbus.eventlog import read_log  # noqa: E402



def _degrees(series: tuple[np.ndarray, np.ndarray] | None) -> tuple[np.ndarray, np.ndarray] | None:
    return None if series is None else (series[0], np.degrees(series[1]))


def _unwrapped_deg(heading_rad: np.ndarray) -> np.ndarray:
    """A heading without its +-180 deg jumps (gaps, NaN, kept) [deg]."""
    out = np.full(heading_rad.shape, np.nan)
    ok = np.isfinite(heading_rad)
    out[ok] = np.degrees(np.unwrap(heading_rad[ok]))
    return out


def _beside(t_ref: np.ndarray, ref_deg: np.ndarray, t: np.ndarray, deg: np.ndarray) -> np.ndarray:
    """Angles `deg` moved by whole turns to within 180 deg of the (unwrapped) `ref_deg` at the same
    times: a heading and its reference then plot side by side, not a turn apart [deg]."""
    ok = np.isfinite(ref_deg)
    if not ok.any():
        return deg
    near = np.interp(t, t_ref[ok], ref_deg[ok])
    return near + (deg - near + 180.0) % 360.0 - 180.0


def _status_reference(status: list, dof: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(time, reference) of one DOF of the autopilot status while it was enabled."""
    if not status or dof not in status[-1].dof_names:
        return None
    i = list(status[-1].dof_names).index(dof)
    t = np.array([m.utime for m in status]) * 1e-6
    ref = np.array([m.reference[i] if m.enabled[i] else np.nan for m in status])
    return (t, ref) if np.isfinite(ref).any() else None


def _status_reference_ned(status: list) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(time, north, east) of the autopilot's horizontal reference while surge or sway was
    enabled: its surge/sway references are on the level axes of the heading it measured (the
    yaw DOF's measured value), and for a DOF it does not control the reference is the measurement."""
    if not status or not {"surge", "sway", "yaw"} <= set(status[-1].dof_names):
        return None
    names = list(status[-1].dof_names)
    i_surge, i_sway, i_yaw = names.index("surge"), names.index("sway"), names.index("yaw")
    rows = [(m.utime * 1e-6, m.reference[i_surge], m.reference[i_sway], m.measured[i_yaw])
            if m.enabled[i_surge] or m.enabled[i_sway] else (m.utime * 1e-6, np.nan, np.nan, 0.0) for m in status]
    t, forward, starboard, heading = (np.array(c) for c in zip(*rows))
    if not np.isfinite(forward).any():
        return None
    c, s = np.cos(heading), np.sin(heading)
    return t, c * forward - s * starboard, s * forward + c * starboard


def summary_plot(log_path: Path, out_png: Path, title: str, channel_prefix: str = "") -> bool:
    """Writes the PNG; returns False when the log holds neither vehicle state nor navigation.
    Without AUV_STATE (a real vehicle, a nav-only plant) the measured navigation is plotted alone."""
    msgs = read_log(log_path, ["AUV_STATE", "AUV_NAV", "AUV_THRUSTER_STATE", "AUV_THRUSTER_CMD", "AUV_AUTOPILOT_STATUS"],
                    channel_prefix)
    states = msgs.get("AUV_STATE", [])
    nav = msgs.get("AUV_NAV", [])
    if not states and not nav:
        return False
    primary = states or nav  # vehicle_state_t and nav_t share these field names
    t = np.array([s.utime for s in primary]) * 1e-6
    pos = np.array([s.position_ned for s in primary])
    heading_rad = np.array([s.rpy[2] for s in primary])
    vel = np.array([s.velocity_body for s in primary])
    rate_deg = np.degrees(np.array([s.angular_velocity_body[2] for s in primary]))
    if not states:  # navigation: what its validity bits leave out is a gap (the position panels
        # draw the measured line alone, masked there)
        valid = np.array([n.valid for n in nav])
        for bits, values in ((VALID_ATTITUDE, heading_rad[:, None]), (VALID_VELOCITY, vel),
                             (VALID_ANGULAR_VELOCITY, rate_deg[:, None])):
            values[(valid & bits) == 0] = np.nan
    heading_deg = _unwrapped_deg(heading_rad)
    thr = msgs.get("AUV_THRUSTER_STATE", [])
    status = msgs.get("AUV_AUTOPILOT_STATUS", [])

    fig, axes = plt.subplots(4, 2, figsize=(13, 12), sharex=True)
    fig.suptitle(title if states else f"{title}\n(no AUV_STATE in the log: measured navigation only)")
    tn = np.array([n.utime for n in nav]) * 1e-6
    ref_ned = _status_reference_ned(status)
    horizontal = ((ref_ned[0], ref_ned[1]), (ref_ned[0], ref_ned[2])) if ref_ned is not None else (None, None)
    panels = [
        (axes[0, 0], "North [m]", pos[:, 0], lambda n: n.position_ned[0], VALID_POSITION, horizontal[0]),
        (axes[0, 1], "East [m]", pos[:, 1], lambda n: n.position_ned[1], VALID_POSITION, horizontal[1]),
        (axes[1, 0], "Depth [m]", pos[:, 2], lambda n: n.depth, VALID_DEPTH, _status_reference(status, "heave")),
        (axes[1, 1], "Heading [deg]", heading_deg, lambda n: np.degrees(n.rpy[2]), VALID_ATTITUDE,
         _degrees(_status_reference(status, "yaw"))),
    ]
    for ax, label, truth, measured, bit, ref in panels:
        angle = ax is axes[1, 1]  # drawn beside the primary heading, whole turns apart or not
        if states:
            ax.plot(t, truth, label="truth", color="C0")
        if nav:
            values = np.array([measured(n) if n.valid & bit else np.nan for n in nav], dtype=float)
            ax.plot(tn, _beside(t, truth, tn, values) if angle else values, label="measured", color="C1",
                    lw=0.8, alpha=0.8)
        if ref is not None:
            ax.plot(ref[0], _beside(t, truth, ref[0], ref[1]) if angle else ref[1], "--", color="C3",
                    label="reference")
        ax.set_ylabel(label)
        ax.legend(loc="best", fontsize=8)
    for i, name in enumerate(("u (surge)", "v (sway)", "w (heave)")):
        axes[2, 0].plot(t, vel[:, i], label=name)
    axes[2, 0].set_ylabel("Body velocity [m/s]")
    axes[2, 0].legend(loc="best", fontsize=8)
    axes[2, 1].plot(t, rate_deg, color="C4", label="r (yaw rate)")
    axes[2, 1].set_ylabel("Yaw rate [deg/s]")
    axes[2, 1].legend(loc="best", fontsize=8)
    if thr:
        tt = np.array([m.utime for m in thr]) * 1e-6
        thrust = np.array([m.thrust for m in thr])
        power = np.array([m.power for m in thr])
        for i, name in enumerate(thr[-1].names):
            if np.any(thrust[:, i] != 0.0):
                axes[3, 0].plot(tt, thrust[:, i], label=name)
                axes[3, 1].plot(tt, power[:, i], label=name)
        axes[3, 1].set_title(f"thruster energy {thr[-1].energy_total:.1f} J", fontsize=9)
        for ax in axes[3]:
            if ax.lines:
                ax.legend(loc="best", fontsize=8)
    axes[3, 0].set_ylabel("Thrust [N]")
    axes[3, 1].set_ylabel("Electrical power [W]")
    commands = msgs.get("AUV_THRUSTER_CMD", [])
    if not thr and commands:  # a plant without thruster telemetry: what was commanded
        names = sorted({n for m in commands for n in m.names})
        tc = np.array([m.utime for m in commands]) * 1e-6
        for name in names:
            axes[3, 0].plot(tc, [dict(zip(m.names, m.command)).get(name, np.nan) for m in commands], label=name)
        axes[3, 0].set_ylabel("Command [-1, 1]")
        axes[3, 0].legend(loc="best", fontsize=8)
        axes[3, 1].set_title("no AUV_THRUSTER_STATE in the log", fontsize=9)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    for ax in axes[3]:
        ax.set_xlabel("Simulation time [s]")
    fig.tight_layout()
    fig.savefig(out_png, dpi=90)
    plt.close(fig)
    return True
