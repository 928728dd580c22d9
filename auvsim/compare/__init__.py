"""Comparison figures from run folders and sweep folders (`auvsim compare`).

Two kinds of figure, as chapter 6 of Helgason (2012) reads its case studies (figs. 6.2-6.6):

- one signal against time, one curve per variant (a sweep's grid point), each labelled by what
  differs between the variants, with its unit (`net buoyancy 10 N`);
- one metric of `metrics.json` against a parameter, with the spread of the replicates (their
  mean, each replicate as a dot and the 5-95 % band) when a grid point was run more than once.

Modules, each importing only those above it:

    runs      run folders and sweep folders: the inputs each run was given, what differs, labels
    signals   the signals a run's bus log gives, by quantity and frame (`position_ned_m.east`)
    figures   the figures (matplotlib), `make_figures`
    command   the `auvsim compare` arguments and their handling

The names below are the public API; they are imported on first use, so `import auvsim.compare`
costs neither numpy nor matplotlib.
"""
from __future__ import annotations

_EXPORTS = {
    "CompareError": "auvsim.compare.runs",
    "Run": "auvsim.compare.runs",
    "load_runs": "auvsim.compare.runs",
    "known_signals": "auvsim.compare.signals",
    "signal": "auvsim.compare.signals",
    "make_figures": "auvsim.compare.figures",
    "plot_signal": "auvsim.compare.figures",
    "plot_metric": "auvsim.compare.figures",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        import importlib
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'auvsim.compare' has no attribute '{name}'")
