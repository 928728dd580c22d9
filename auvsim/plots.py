"""Summary plot of a run in the thesis's multi-plot style (fig. 3.19): position or heading per
DOF (with the reference where an autopilot published one), thrust, power, energy."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from auvsim.logs import read_log  # noqa: E402


def summary_plot(log_path: Path, out_png: Path, title: str, channel_prefix: str = "") -> bool:
    """Writes the PNG; returns False when the log holds no vehicle state to plot."""
    msgs = read_log(log_path, ["AUV_STATE", "AUV_NAV", "AUV_THRUSTER_STATE", "AUV_AUTOPILOT_STATUS"], channel_prefix)
    states = msgs.get("AUV_STATE", [])
    if not states:
        return False
    t = np.array([s.utime for s in states]) * 1e-6
    pos = np.array([s.position_ned for s in states])
    rpy = np.array([s.rpy for s in states])
    vel = np.array([s.velocity_body for s in states])
    nav = msgs.get("AUV_NAV", [])
    thr = msgs.get("AUV_THRUSTER_STATE", [])
    status = msgs.get("AUV_AUTOPILOT_STATUS", [])

    fig, axes = plt.subplots(3, 2, figsize=(13, 10), sharex=True)
    fig.suptitle(title)
    panels = [("North [m]", pos[:, 0], 0), ("East [m]", pos[:, 1], 1), ("Depth [m]", pos[:, 2], 2),
              ("Heading [deg]", np.degrees(rpy[:, 2]), 5)]
    for ax, (label, y, idx) in zip([axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1]], panels):
        ax.plot(t, y, label="truth", color="C0")
        if nav:
            tn = np.array([n.utime for n in nav]) * 1e-6
            if idx < 3:
                yn = np.array([n.position_ned[idx] for n in nav])
            else:
                yn = np.degrees(np.array([n.rpy[2] for n in nav]))
            ax.plot(tn, yn, label="measured", color="C1", lw=0.8, alpha=0.8)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    if status:
        ts = np.array([m.utime for m in status]) * 1e-6
        ref = np.array([m.reference for m in status])
        names = list(status[-1].dof_names)
        if "yaw" in names:
            axes[1, 1].plot(ts, np.degrees(ref[:, names.index("yaw")]), "--", color="C3", label="reference")
            axes[1, 1].legend(loc="best", fontsize=8)
    if thr:
        tt = np.array([m.utime for m in thr]) * 1e-6
        thrust = np.array([m.thrust for m in thr])
        power = np.array([m.power for m in thr])
        for i, name in enumerate(thr[-1].names):
            axes[2, 0].plot(tt, thrust[:, i], label=name)
            axes[2, 1].plot(tt, power[:, i], label=name)
        axes[2, 0].set_ylabel("Thrust [N]")
        axes[2, 1].set_ylabel("Electrical power [W]")
        axes[2, 1].set_title(f"energy {thr[-1].energy_total:.1f} J", fontsize=9)
        for ax in axes[2]:
            ax.legend(loc="best", fontsize=8)
            ax.grid(True, alpha=0.3)
    speed = np.linalg.norm(vel, axis=1)
    axes[1, 0].set_title(f"max speed {speed.max():.2f} m/s", fontsize=9)
    for ax in axes[2]:
        ax.set_xlabel("Simulation time [s]")
    fig.tight_layout()
    fig.savefig(out_png, dpi=90)
    plt.close(fig)
    return True
