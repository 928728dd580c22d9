"""The comparison figures: a signal against time with one curve per variant, and a metric
against a parameter with the replicates' spread; `make_figures` writes them for a list of run
and sweep folders (what `auvsim compare` and a sweep that asks for figures call)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Iterable, Optional, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from auvsim.compare.metrics import check_metric, display_unit, metric_value  # noqa: E402
from auvsim.compare.runs import (CompareError, Run, case_labels, format_value, label, load_runs,  # noqa: E402
                                 param_title, resolve_param, value, variants, varying)
from auvsim.compare.signals import compact_names, known_signals, read_signal  # noqa: E402
from auvsim.plots import style  # noqa: E402

# Variants in the order of the palette (Okabe and Ito's, as every picture of a run uses); a sweep of
# more variants than it has goes along a sequential colour map, in the order of the variants.
VARIANT_COLOURS = (style.BLUE, style.VERMILLION, style.GREEN, style.ORANGE, style.PURPLE, style.SKY_BLUE,
                   style.BLACK, style.GREY)
BAND_PERCENTILES = (5.0, 95.0)


def _numeric(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def point_stats(samples: np.ndarray) -> tuple[float, float, float]:
    """(mean, 5th, 95th percentile) of one point's replicates (numpy's linear percentiles)."""
    return (float(samples.mean()), float(np.percentile(samples, BAND_PERCENTILES[0])),
            float(np.percentile(samples, BAND_PERCENTILES[1])))


def _ordered(runs: list[Run], params: list[str]) -> list[tuple[tuple, list[Run]]]:
    """The variants, in the order of their value when one numeric parameter sets them apart."""
    groups = variants(runs, params)
    if len(params) == 1 and all(_numeric(k[0]) for k, _ in groups):
        groups.sort(key=lambda g: g[0][0])
    return groups


def _colours(n: int) -> list:
    if n <= len(VARIANT_COLOURS):
        return list(VARIANT_COLOURS[:n])
    return [plt.get_cmap("viridis")(x) for x in np.linspace(0.0, 0.9, n)]


def _labels(groups: list[tuple[tuple, list[Run]]], params: list[str], labels: Optional[dict]) -> list[str]:
    out = []
    for _key, members in groups:
        given = [labels[str(r.path)] for r in members if labels and str(r.path) in labels]
        text = given[0] if given else label(members[0], params)
        if len(members) > 1:
            text = f"{text} ({len(members)} replicates)"
        out.append(text)
    return out


def _params(runs: list[Run], label_by: Optional[Sequence[str]]) -> list[str]:
    if label_by:
        return [resolve_param(runs, p) for p in label_by]
    return varying(runs)


def check_signal(runs: list[Run], name: str) -> None:
    known = known_signals(runs[0])
    if name not in known:
        raise CompareError(f"unknown signal '{name}'; known signals: {compact_names(list(known))}")


def plot_signal(runs: list[Run], name: str, ax, label_by: Optional[Sequence[str]] = None,
                labels: Optional[dict] = None) -> None:
    """One signal against time on `ax`: a curve per variant (the replicates of one in the same
    colour), labelled by what differs between the variants."""
    check_signal(runs, name)
    params = _params(runs, label_by)
    if not label_by:  # a sweep's named cases are labelled by their names (labels given win)
        labels = case_labels(runs, params) | (labels or {})
    groups = _ordered(runs, params)
    for (_, members), colour, text in zip(groups, _colours(len(groups)), _labels(groups, params, labels)):
        for i, r in enumerate(members):
            sig = known_signals(r).get(name)
            if sig is None:
                raise CompareError(f"{r.path}: has no signal '{name}' (its thrusters or autopilot differ)")
            t, y = read_signal(r, sig)
            ax.plot(t, y, color=colour, lw=1.2 if len(members) == 1 else 0.8, alpha=1.0 if len(members) == 1 else 0.6,
                    label=text if i == 0 else None)
    ax.set_ylabel(known_signals(runs[0])[name].label)
    ax.set_xlabel("simulation time [s]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)


def plot_metric(runs: list[Run], metric: str, against: str, ax, label_by: Optional[Sequence[str]] = None) -> None:
    """One metric against one parameter on `ax`: the mean over each point's replicates, each
    replicate as a dot and, where a point has several, their 5-95 % band (error bars on a
    parameter that is not a number). Other parameters that differ make one line each."""
    check_metric(runs, metric)
    path = resolve_param(runs, against)
    # Other parameters that differ make a line each, unless they go along with this one (case study
    # 1's gain with its thruster size): one value per value of the parameter.
    by_x: dict[str, list[Run]] = {}
    for r in runs:
        by_x.setdefault(format_value(value(r, path)), []).append(r)
    others = [p for p in _params(runs, label_by) if p != path
              and any(len({format_value(value(r, p)) for r in group}) > 1 for group in by_x.values())]
    lines = _ordered(runs, others) if others else [((), runs)]
    xs_all = [value(r, path) for r in runs]
    numeric_x = all(_numeric(x) for x in xs_all)
    categories = list(dict.fromkeys(format_value(x) for x in xs_all))
    title, unit = param_title(path)
    colours = _colours(len(lines))
    for (key, members), colour in zip(lines, colours):
        points: dict = {}
        for r in members:
            x = value(r, path)
            points.setdefault(x if numeric_x else format_value(x), []).append(metric_value(r, metric))
        xs = sorted(points) if numeric_x else [c for c in categories if c in points]
        pos = np.array([x if numeric_x else categories.index(x) for x in xs], dtype=float)
        samples = [np.array([v for v in points[x] if v is not None], dtype=float) for x in xs]
        stats = np.array([point_stats(s) if s.size else (np.nan,) * 3 for s in samples]).reshape(-1, 3)
        mean, lo, hi = stats[:, 0], stats[:, 1], stats[:, 2]
        text = label(members[0], others) if others else None
        ax.plot(pos, mean, "o-", color=colour, label=text, ms=5)
        replicated = any(s.size > 1 for s in samples)
        if replicated:
            for p, s in zip(pos, samples):
                ax.plot(np.full(s.size, p), s, ".", color=colour, alpha=0.5, ms=4)
            if numeric_x and len(pos) > 1:
                ax.fill_between(pos, lo, hi, color=colour, alpha=0.2, lw=0,
                                label="5-95 % of the replicates" if colour == colours[0] else None)
            else:
                ax.errorbar(pos, mean, yerr=[mean - lo, hi - mean], fmt="none", ecolor=colour, capsize=4)
        missing = [x for x, s in zip(xs, samples) if not s.size]
        if missing:
            ax.annotate(f"no value at {', '.join(format_value(x, unit) for x in missing)}", (0.02, 0.02),
                        xycoords="axes fraction", fontsize=7)
    if not numeric_x:
        ax.set_xticks(range(len(categories)), categories)
    ax.set_xlabel(f"{title} [{unit}]" if unit else title)
    m_unit = display_unit(runs[0], metric)
    ax.set_ylabel(f"{metric} [{m_unit}]" if m_unit else metric)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[1]:
        ax.legend(loc="best", fontsize=8)


def _file_name(text: str) -> str:  # noqa: D401
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in text)


def _title(runs: list[Run]) -> str:
    sweeps = list(dict.fromkeys(r.sweep.name for r in runs if r.sweep is not None))
    return ", ".join(sweeps) if sweeps else ", ".join(dict.fromkeys(r.name for r in runs))


def make_figures(run_dirs: Iterable[Path | str], out_dir: Path | str, signals: Sequence[str] = (),
                 metrics: Sequence[str] = (), against: Optional[str] = None, label_by: Optional[Sequence[str]] = None,
                 labels: Optional[dict] = None, title: Optional[str] = None, panels: Optional[str] = None,
                 dpi: int = 100) -> list[Path]:
    """Write the comparison figures of the runs in `run_dirs` (run folders and sweep folders) to
    `out_dir` and return their paths: `<signal>.png` per signal, `<metric>-vs-<parameter>.png` per
    metric (against `against`, or the one parameter that differs), or all of them as the panels of
    one figure named `panels`. `label_by`: the parameters that name a variant (default: all that
    differ); `labels`: {run folder: label} to name variants yourself. CompareError (before any file
    is written) for a folder, signal, metric or parameter it cannot take."""
    runs = load_runs(run_dirs)
    if not signals and not metrics:
        raise CompareError(f"nothing to draw: expected a signal or a metric; known signals: "
                           f"{compact_names(list(known_signals(runs[0])))}")
    for name in signals:
        check_signal(runs, name)
    for r in runs:  # the channels the signals need, one pass over each log
        known = known_signals(r)
        r.read_channels(known[n].channel for n in signals if n in known)
    for name in signals:  # every series read before any file is written: a run without one is named
        for r in runs:
            sig = known_signals(r).get(name)
            if sig is None:
                raise CompareError(f"{r.path}: has no signal '{name}' (its thrusters or autopilot differ)")
            read_signal(r, sig)
    if metrics:
        if against is None:
            params = varying(runs)
            if len(params) != 1:
                raise CompareError(f"a metric is drawn against a parameter: expected --against one of "
                                   f"{', '.join(params) or 'none (every run was given the same inputs)'}")
            against = params[0]
        resolve_param(runs, against)
        for m in metrics:
            check_metric(runs, m)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    heading = title if title is not None else _title(runs)
    against_name = resolve_param(runs, against).rsplit(".", 1)[-1] if metrics else ""  # a group's: its key
    jobs = [("signal", s) for s in signals] + [("metric", m) for m in metrics]
    written: list[Path] = []
    if panels:
        n = len(jobs)
        cols = 1 if n == 1 else 2
        rows = math.ceil(n / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(6.5 * cols, 3.6 * rows), squeeze=False)
        for ax, (kind, name) in zip(axes.flat, jobs):
            if kind == "signal":
                plot_signal(runs, name, ax, label_by, labels)
            else:
                plot_metric(runs, name, against, ax, label_by)
        for ax in list(axes.flat)[n:]:
            ax.set_visible(False)
        fig.suptitle(heading)
        fig.tight_layout()
        path = out / (panels if panels.endswith(".png") else panels + ".png")
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        return [path]
    for kind, name in jobs:
        fig, ax = plt.subplots(figsize=(8, 4.5))
        if kind == "signal":
            plot_signal(runs, name, ax, label_by, labels)
            path = out / f"{_file_name(name)}.png"
        else:
            plot_metric(runs, name, against, ax, label_by)
            path = out / f"{_file_name(name)}-vs-{_file_name(against_name)}.png"
        ax.set_title(heading, fontsize=10)
        fig.tight_layout()
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        written.append(path)
    return written


__all__ = ["make_figures", "plot_signal", "plot_metric", "check_signal", "point_stats"]
