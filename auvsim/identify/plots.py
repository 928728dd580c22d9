"""Measured against predicted velocity, one PNG per identified DOF (matplotlib, Agg)."""
from __future__ import annotations

from pathlib import Path

# What each DOF's velocity is called on an axis (body frame).
QUANTITY = {"surge": "surge velocity", "sway": "sway velocity", "heave": "heave velocity", "roll": "roll rate",
            "pitch": "pitch rate", "yaw": "yaw rate"}


def y_label(dof: str) -> str:
    """`sway velocity [m/s]`, `yaw rate [rad/s]`."""
    return f"{QUANTITY[dof]} [{'rad/s' if dof in ('roll', 'pitch', 'yaw') else 'm/s'}]"


def _legend(ax) -> None:
    """Beside the axes, off the data (the figure's constrained layout makes room)."""
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def figure(result, dof: str):
    """The DOF's figure: a panel per fitted log (measured, the fitted model's, the residual) and per
    held-out log (measured, the identified model's, the starting vehicle's)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    f = result.fits[dof]
    vals = [v for v in result.validations if v.dof == dof]
    rows = len(f.sources) + len(vals)
    fig, axes = plt.subplots(rows, 1, figsize=(11, 2.6 * rows), squeeze=False, layout="constrained")
    for ax, t, m, p, src in zip(axes[:, 0], f.times, f.measured, f.predicted, f.sources):
        ax.plot(t, m, lw=0.6, color="0.4", label="measured")
        ax.plot(t, p, lw=1.2, color="C0", label="identified model (fitted)")
        ax.plot(t, p - m, lw=0.5, color="C3", label="residual (model - measured)")
        ax.set_title(f"{dof}: fitted to {Path(src).parent.name or src}", fontsize=9)
        ax.set_ylabel(y_label(dof))
        _legend(ax)
    for ax, v in zip(axes[len(f.sources):, 0], vals):
        ax.plot(v.times, v.measured, lw=0.6, color="0.4", label="measured")
        ax.plot(v.times, v.predicted_identified, lw=1.2, color="C0",
                label=f"identified model (RMS {v.rms_identified:.3g} {v.unit})")
        ax.plot(v.times, v.predicted_start, lw=1.0, color="C1", ls="--",
                label=f"starting vehicle (RMS {v.rms_start:.3g} {v.unit})")
        ax.set_title(f"{dof}: held out, {Path(v.source).parent.name or v.source}", fontsize=9)
        ax.set_ylabel(y_label(dof))
        _legend(ax)
    axes[-1, 0].set_xlabel("time [s]")
    return fig


def write_plots(result, folder: Path, stem: str) -> list[Path]:
    """<stem>_<dof>.png in folder, one per identified DOF (figure())."""
    import matplotlib.pyplot as plt
    paths = []
    for dof in result.fits:
        fig = figure(result, dof)
        path = Path(folder) / f"{stem}_{dof}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths
