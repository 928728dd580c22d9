"""Measured against predicted velocity, one PNG per identified DOF (matplotlib, Agg)."""
from __future__ import annotations

from pathlib import Path

from auvsim.identify.model import DOF_INDEX


def write_plots(result, folder: Path, stem: str) -> list[Path]:
    """<stem>_<dof>.png in folder: per fitted log the measured velocity, the fitted model's and the
    residual; per held-out log the measured velocity, the identified model's and the starting vehicle's."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    paths = []
    for dof, f in result.fits.items():
        unit = "rad/s" if dof == "yaw" else "m/s"
        vals = [v for v in result.validations if v.dof == dof]
        rows = len(f.sources) + len(vals)
        fig, axes = plt.subplots(rows, 1, figsize=(10, 2.6 * rows), squeeze=False)
        for ax, t, m, p, src in zip(axes[:, 0], f.times, f.measured, f.predicted, f.sources):
            ax.plot(t, m, lw=0.6, color="0.4", label="measured")
            ax.plot(t, p, lw=1.2, color="C0", label="identified model (fitted)")
            ax.plot(t, p - m, lw=0.5, color="C3", label="residual")
            ax.set_title(f"{dof}: fitted to {Path(src).parent.name or src}", fontsize=9)
            ax.set_ylabel(f"{['u', 'v', 'w', 'p', 'q', 'r'][DOF_INDEX[dof]]} [{unit}]")
            ax.legend(fontsize=7, loc="upper right")
        for ax, v in zip(axes[len(f.sources):, 0], vals):
            ax.plot(v.times, v.measured, lw=0.6, color="0.4", label="measured")
            ax.plot(v.times, v.predicted_identified, lw=1.2, color="C0",
                    label=f"identified model (RMS {v.rms_identified:.3g})")
            ax.plot(v.times, v.predicted_start, lw=1.0, color="C1", ls="--",
                    label=f"starting vehicle (RMS {v.rms_start:.3g})")
            ax.set_title(f"{dof}: held out, {Path(v.source).parent.name or v.source}", fontsize=9)
            ax.set_ylabel(f"[{unit}]")
            ax.legend(fontsize=7, loc="upper right")
        axes[-1, 0].set_xlabel("time [s]")
        fig.tight_layout()
        path = Path(folder) / f"{stem}_{dof}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths
