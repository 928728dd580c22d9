"""The comparison figures: a signal against time with one curve per variant, and a metric
against a parameter with the replicates' spread; `make_figures` writes them for a list of run
and sweep folders (what `auvsim compare` and a sweep that asks for figures call)."""
from __future__ import annotations

import math
import re
import textwrap
from pathlib import Path
from typing import Iterable, Optional, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from auvsim.compare.metrics import check_metric, display_unit, metric_value  # noqa: E402
from auvsim.compare.runs import (CompareError, Run, case_labels, did_you_mean, format_value, label,  # noqa: E402
                                 load_runs, param_title, resolve_param, unit_of, value, variants, varying)
from auvsim.compare.signals import compact_names, known_signals, read_signal  # noqa: E402
from auvsim.plots import style  # noqa: E402

# Variants in the order of the palette (Okabe and Ito's, as every picture of a run uses); a sweep of
# more variants than it has goes along a sequential colour map, in the order of the variants.
VARIANT_COLOURS = (style.BLUE, style.VERMILLION, style.GREEN, style.ORANGE, style.PURPLE, style.SKY_BLUE,
                   style.BLACK, style.GREY)
BAND_PERCENTILES = (5.0, 95.0)
# More parameters than this that differ make a label too long to read: the variants are then named
# by their scenario (and the title says what differs).
MAX_LABEL_PARAMS = 3
DEPTH_SIGNALS = ("position_ned_m.down", "nav.position_ned_m.down")
_REFERENCE_DEPTH = re.compile(r"^references\.\d+\.pose_ned_m\.2$")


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


def by_scenario(runs: list[Run], params: list[str]) -> bool:
    """Whether the variants are named by their scenario rather than by what differs: when more than
    MAX_LABEL_PARAMS parameters differ, or when the runs come from different scenario files (not
    the variants of one sweep); never for the runs of a sweep's named cases (their names say it)."""
    if all(r.case is not None for r in runs):
        return False
    one_sweep = len({r.sweep for r in runs}) == 1 and runs[0].sweep is not None
    return len(params) > MAX_LABEL_PARAMS or (not one_sweep and len({r.name for r in runs}) > 1)


def _stamp(run: Run) -> str:
    """What the run folder's name adds to the scenario's name (the launcher's time stamp)."""
    folder = run.path.name
    rest = folder[len(run.name):].lstrip("-_") if folder.startswith(run.name) else folder
    return rest or folder


def scenario_labels(groups: list[tuple[tuple, list[Run]]]) -> list[str]:
    """Each variant's scenario name, with its run folder's stamp where two variants share the name."""
    names = [members[0].name for _, members in groups]
    return [f"{n} ({_stamp(members[0])})" if names.count(n) > 1 else n for n, (_, members) in zip(names, groups)]


def what_differs(params: list[str], shown: int = 5) -> str:
    """`40 parameters differ, among them duration, seabed depth, ... (--list names them all)`: the
    first parameters by their titles (sensors of one kind share a title: each is named once)."""
    titles = list(dict.fromkeys(param_title(p)[0] for p in params))
    if len(params) == 1:
        return f"what differs: {titles[0]}"
    if len(titles) <= shown:
        return f"{len(params)} parameters differ: {', '.join(titles)}"
    return f"{len(params)} parameters differ, among them {', '.join(titles[:shown])} (--list names them all)"


def _labels(groups: list[tuple[tuple, list[Run]]], params: list[str], labels: Optional[dict],
            named: bool = False) -> list[str]:
    out = []
    names = scenario_labels(groups) if named else [None] * len(groups)
    for (_key, members), name in zip(groups, names):
        given = [labels[str(r.path)] for r in members if labels and str(r.path) in labels]
        text = given[0] if given else (name or label(members[0], params))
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
        raise CompareError(f"unknown signal '{name}'{did_you_mean(name, list(known))}; "
                           f"known signals: {compact_names(list(known))}")


def shared_target_depth_m(runs: list[Run]) -> Optional[float]:
    """The depth every run's references hold (`references.N.pose_ned_m.2`), when they hold one and
    the same; None otherwise."""
    depths = {v for r in runs for k, v in r.inputs.items() if _REFERENCE_DEPTH.match(k) and _numeric(v)}
    per_run = [{v for k, v in r.inputs.items() if _REFERENCE_DEPTH.match(k)} for r in runs]
    return float(depths.pop()) if len(depths) == 1 and all(per_run) else None


def outside_legend(ax) -> None:
    """The legend beside the axes, right of the data (constrained layout makes room for it)."""
    if ax.get_legend_handles_labels()[1]:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=8)


def plot_signal(runs: list[Run], name: str, ax, label_by: Optional[Sequence[str]] = None,
                labels: Optional[dict] = None) -> None:
    """One signal against time on `ax`: a curve per variant (the replicates of one in the same
    colour), labelled by what differs between the variants."""
    check_signal(runs, name)
    params = _params(runs, label_by)
    named = not label_by and by_scenario(runs, params)
    if not label_by and not named:  # a sweep's named cases are labelled by their names (labels given win)
        labels = case_labels(runs, params) | (labels or {})
    groups = _ordered(runs, params)
    for (_, members), colour, text in zip(groups, _colours(len(groups)), _labels(groups, params, labels, named)):
        for i, r in enumerate(members):
            sig = known_signals(r).get(name)
            if sig is None:
                raise CompareError(f"{r.path}: has no signal '{name}' (its thrusters or autopilot differ)")
            t, y = read_signal(r, sig)
            ax.plot(t, y, color=colour, lw=1.2 if len(members) == 1 else 0.8, alpha=1.0 if len(members) == 1 else 0.6,
                    label=text if i == 0 else None)
    ax.set_ylabel(known_signals(runs[0])[name].label)
    ax.set_xlabel("simulation time [s]")
    if name in DEPTH_SIGNALS:  # depth grows downwards, as the vehicle sees it
        target = shared_target_depth_m(runs)
        if target is not None:
            ax.axhline(target, color=style.GREY, ls="--", lw=1.0, label=f"target depth {target:g} m")
        ax.invert_yaxis()
    ax.grid(True, alpha=0.3)
    outside_legend(ax)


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
    ax.set_ylabel(f"{metric_words(metric)} [{m_unit}]" if m_unit else metric_words(metric))
    ax.grid(True, alpha=0.3)
    outside_legend(ax)


def metric_words(name: str) -> str:
    """A metric's dotted name in words, its unit suffixes left for the axis' unit:
    `average_power_W.total` -> `average power total`."""
    words = [w for part in name.split(".") for w in unit_of(part)[0].split("_") if w]
    return " ".join(words) or name


def _file_name(text: str) -> str:  # noqa: D401
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in text)


def _sweep_description(sweep: Path) -> Optional[str]:
    """The `description` of the sweep file the sweep folder keeps (sweep.yaml), if it has one."""
    try:
        data = yaml.safe_load((sweep / "sweep.yaml").read_text())
    except (OSError, yaml.YAMLError):
        return None
    text = data.get("description") if isinstance(data, dict) else None
    return text.strip() if isinstance(text, str) and text.strip() else None


def _title(runs: list[Run], label_by: Optional[Sequence[str]] = None) -> str:
    """The sweeps' descriptions (else the sweep's folder) or the scenarios' names; and, when the
    variants are named by their scenario, what differs between them."""
    sweeps = list(dict.fromkeys(r.sweep for r in runs if r.sweep is not None))
    heads = [_sweep_description(s) or s.name for s in sweeps]
    loose = list(dict.fromkeys(r.name for r in runs if r.sweep is None))
    head = ", ".join(heads + ([" vs ".join(loose)] if loose else []))
    params = _params(runs, label_by)
    if not label_by and by_scenario(runs, params) and params:
        head = f"{head}\n{what_differs(params)}"
    return "\n".join(textwrap.fill(line, 100) for line in head.split("\n"))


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
    heading = title if title is not None else _title(runs, label_by)
    against_name = resolve_param(runs, against).rsplit(".", 1)[-1] if metrics else ""  # a group's: its key
    jobs = [("signal", s) for s in signals] + [("metric", m) for m in metrics]
    written: list[Path] = []
    if panels:
        n = len(jobs)
        cols = 1 if n == 1 else 2
        rows = math.ceil(n / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(7.5 * cols, 3.6 * rows), squeeze=False, layout="constrained")
        for ax, (kind, name) in zip(axes.flat, jobs):
            if kind == "signal":
                plot_signal(runs, name, ax, label_by, labels)
            else:
                plot_metric(runs, name, against, ax, label_by)
        for ax in list(axes.flat)[n:]:
            ax.set_visible(False)
        fig.suptitle(heading)
        path = out / (panels if panels.endswith(".png") else panels + ".png")
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        return [path]
    for kind, name in jobs:
        fig, ax = plt.subplots(figsize=(9, 4.5), layout="constrained")
        if kind == "signal":
            plot_signal(runs, name, ax, label_by, labels)
            path = out / f"{_file_name(name)}.png"
        else:
            plot_metric(runs, name, against, ax, label_by)
            path = out / f"{_file_name(name)}-vs-{_file_name(against_name)}.png"
        ax.set_title(heading, fontsize=10)
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        written.append(path)
    return written


__all__ = ["make_figures", "plot_signal", "plot_metric", "check_signal", "point_stats"]
