"""`auvsim compare`: its arguments and their handling. Importing this module costs only argparse;
the figures' modules (numpy, matplotlib, the lcm bindings) are imported when it runs."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

DESCRIPTION = ("Figures that compare runs, from run folders and sweep folders: --signal NAME draws one signal "
               "against time with one curve per variant, labelled by what differs between the variants "
               "(e.g. position_ned_m.east, velocity_body_m_s.surge, thrust_n.sway_fore, power_w.total); "
               "--metric NAME --against PARAM draws a number of metrics.json against a parameter, with the "
               "spread of the replicates (e.g. --metric average_power_W.total --against "
               "vehicle.overrides.net_buoyancy_n). --list prints the known names. Exit 0 written, 2 bad input "
               "(nothing written).")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("folders", nargs="+", metavar="RUN_DIR_OR_SWEEP_DIR")
    p.add_argument("--signal", action="append", default=[], metavar="NAME",
                   help="a signal of the bus log, by quantity and frame (repeatable)")
    p.add_argument("--metric", action="append", default=[], metavar="NAME",
                   help="a number of metrics.json by its dotted path (repeatable)")
    p.add_argument("--against", metavar="PARAM",
                   help="the parameter the metrics are drawn against: a --set path, or the end of one "
                        "(default: the one parameter that differs)")
    p.add_argument("--label-by", action="append", default=[], metavar="PARAM",
                   help="name the variants by these parameters only (default: all that differ)")
    p.add_argument("--panels", metavar="NAME", help="every figure as a panel of one picture, NAME.png")
    p.add_argument("--title", help="the figures' title (default: the sweep's description, else its folder, "
                                   "or the scenarios' names)")
    p.add_argument("-o", "--out-dir", metavar="OUT_DIR",
                   help="where the PNGs go (default: figures/ in the one sweep folder given, else compare/)")
    p.add_argument("--list", action="store_true",
                   help="print the runs, what differs between them, their signals and metrics; draw nothing")


def _default_out(folders: list[Path]) -> Path:
    if len(folders) == 1 and (folders[0] / "sweep.json").is_file():
        return folders[0] / "figures"
    return Path("compare")


def run(args: argparse.Namespace) -> int:
    from auvsim.compare.figures import make_figures
    from auvsim.compare.metrics import BOOKKEEPING, known_metrics
    from auvsim.compare.runs import CompareError, case_labels, label, load_runs, varying
    from auvsim.compare.signals import compact_names, known_signals
    folders = [Path(f) for f in args.folders]
    try:
        if args.list:
            runs = load_runs(folders)
            params = varying(runs)
            print(f"{len(runs)} runs; what differs: {', '.join(params) or 'nothing but the seed'}")
            named = case_labels(runs, params)
            for r in runs:
                print(f"  {r.path}: {named.get(str(r.path)) or label(r, params)} (seed {r.seed})")
            print(f"signals: {compact_names(list(known_signals(runs[0])))}")
            try:
                names = [m for m in known_metrics(runs) if m.split('.')[0] not in BOOKKEEPING]
                print(f"metrics: {compact_names(names)}")
            except CompareError as e:
                print(f"metrics: none ({e})")
            return 0
        written = make_figures(folders, Path(args.out_dir) if args.out_dir else _default_out(folders),
                               signals=args.signal, metrics=args.metric, against=args.against,
                               label_by=args.label_by or None, title=args.title, panels=args.panels)
    except CompareError as e:
        print(f"auvsim compare: {e}", file=sys.stderr)
        return 2
    for path in written:
        print(path)
    return 0
