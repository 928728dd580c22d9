#!/usr/bin/env python3
"""Run the chapter-6 case studies of Helgason (2012) and draw their figures into docs/case_studies/.

Every case study is a shipped sweep file run with `auvsim sweep FILE`: case study 1's two
(sweeps/cs1_sway.yaml, cs1_yaw.yaml: cases, each a thruster size or a lever with the gain that goes
with it, the runs of scenarios/cs1_*.yaml), and sweeps/cs2_delay.yaml, cs3_buoyancy.yaml,
cs4_reference.yaml (a grid axis each). Each case study's picture is drawn by
auvsim.compare.make_figures from the sweep's folder (a case labelled by its name), and the figures
each variant gives are printed, for docs/case_studies.md.

    .venv/bin/python scripts/make_case_study_figures.py              # all five pictures
    .venv/bin/python scripts/make_case_study_figures.py cs3 cs4      # some of them
    .venv/bin/python scripts/make_case_study_figures.py --runs-dir runs/case_studies --keep

The runs go to a temporary folder, removed at the end unless --keep (4-5 minutes of wall time on
a 2-core machine for all of them, with -j 2).
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
OUT_DIR = REPO / "docs" / "case_studies"


@dataclass(frozen=True)
class CaseStudy:
    key: str
    title: str
    signals: tuple[str, ...]
    metrics: tuple[str, ...]
    sweep: str                                           # the shipped sweep file
    against: Optional[str] = None
    label_by: tuple[str, ...] = ()
    printed: tuple[str, ...] = ()                        # metrics printed per variant


CASE_STUDIES = (
    CaseStudy("cs1_sway", "Case study 1: 1 m sway with the 50 mm and the 100 mm TSL pair (Helgason 2012, fig. 6.2)",
              signals=("position_ned_m.east", "thrust_n.sway_fore", "autopilot.error_m.sway", "power_w.sway_fore"),
              metrics=("average_power_W.total", "energy_J.total"), against="model", sweep="sweeps/cs1_sway.yaml",
              printed=("average_power_W.total", "energy_J.total", "peak_thrust_N.sway_fore",
                       "step_response.sway.overshoot", "step_response.sway.rise_time_s")),
    CaseStudy("cs1_yaw", "Case study 1: 90 deg on the spot, the 100 mm pair 0.5 m and 1.0 m from the CG, "
                         "same P (Helgason 2012, fig. 6.3)",
              signals=("attitude_ned_deg.yaw", "moment_body_n_m.yaw", "autopilot.demand_n_m.yaw", "power_w.total"),
              metrics=("energy_J.total", "average_power_W.total"),
              against="vehicle.thrusters.sway_fore.position_body_m.0", sweep="sweeps/cs1_yaw.yaml",
              printed=("average_power_W.total", "energy_J.total", "step_response.yaw.overshoot",
                       "step_response.yaw.rise_time_s", "step_response.yaw.settling_time_s")),
    CaseStudy("cs2_delay", "Case study 2: 1 m sway, feedback delay 0.25 ... 1.0 s (Helgason 2012, fig. 6.4)",
              signals=("position_ned_m.east", "autopilot.error_m.sway", "thrust_n.sway_fore"),
              metrics=("step_response.sway.overshoot", "tracking.sway.rms", "energy_J.total"),
              sweep="sweeps/cs2_delay.yaml",
              printed=("step_response.sway.overshoot", "step_response.sway.settling_time_s", "tracking.sway.rms",
                       "energy_J.total")),
    CaseStudy("cs3_buoyancy", "Case study 3: dive to 1 m, net buoyancy 0 ... 30 N (Helgason 2012, fig. 6.5)",
              signals=("position_ned_m.down", "nav.position_ned_m.down", "autopilot.error_m.heave", "thrust_n.heave_fore"),
              metrics=("step_response.heave.steady_state_error", "average_power_W.total"),
              sweep="sweeps/cs3_buoyancy.yaml",
              printed=("step_response.heave.steady_state_error", "step_response.heave.overshoot",
                       "average_power_W.total", "peak_thrust_N.heave_fore")),
    CaseStudy("cs4_reference", "Case study 4: 2 m surge, first-order reference T = 10, 20, 30 s "
                               "(Helgason 2012, fig. 6.6)",
              signals=("position_ned_m.north", "velocity_body_m_s.surge", "autopilot.reference_m.surge",
                       "thrust_n.stern"),
              metrics=("step_response.surge.overshoot", "step_response.surge.rise_time_s"),
              sweep="sweeps/cs4_reference.yaml",
              printed=("step_response.surge.overshoot", "step_response.surge.rise_time_s",
                       "step_response.surge.settling_time_s", "energy_J.total")),
)


def auvsim() -> list[str]:
    script = Path(sys.executable).parent / "auvsim"
    return [str(script)] if script.exists() else [sys.executable, "-m", "auvsim.cli"]


def run_sweep(sweep: str, runs_dir: Path, jobs: int) -> Path:
    """Runs a sweep file into a folder of its own under runs_dir; returns the sweep folder."""
    parent = runs_dir / Path(sweep).stem
    parent.mkdir(parents=True, exist_ok=True)
    subprocess.run([*auvsim(), "sweep", str(REPO / sweep), "--runs-dir", str(parent), "-j", str(jobs)],
                   check=True, cwd=REPO)
    folders = [p for p in parent.iterdir() if (p / "sweep.json").is_file()]
    if len(folders) != 1:
        raise SystemExit(f"make_case_study_figures: expected one sweep folder in {parent}, found {len(folders)}")
    return folders[0]


def print_figures(study: CaseStudy, folders: list[Path]) -> None:
    from auvsim.compare.metrics import display_unit, metric_value
    from auvsim.compare.runs import case_labels, label, load_runs, varying
    runs = load_runs(folders)
    params = varying(runs)
    labels = case_labels(runs, params)
    print(f"\n{study.key}: {study.title}")
    for r in runs:
        name = labels.get(str(r.path)) or label(r, params)
        values = ", ".join(f"{m} {_fmt(metric_value(r, m))} {display_unit(r, m)}".rstrip() for m in study.printed)
        print(f"  {name}: {values}")


def _fmt(v: Optional[float]) -> str:
    return "-" if v is None else f"{v:.4g}"


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("only", nargs="*", metavar="CASE", help="case studies to draw (cs1 ... cs4, or a full key "
                                                               "such as cs1_yaw; default: all)")
    parser.add_argument("--runs-dir", type=Path, help="where the runs go (default: a temporary folder)")
    parser.add_argument("--keep", action="store_true", help="keep the runs (default: removed at the end)")
    parser.add_argument("-j", "--jobs", type=int, default=2, help="runs at a time (default: %(default)s)")
    parser.add_argument("--out-dir", type=Path, default=OUT_DIR, help="where the pictures go (default: %(default)s)")
    args = parser.parse_args(argv)
    studies = [s for s in CASE_STUDIES if not args.only or any(s.key == o or s.key.startswith(o + "_")
                                                                 for o in args.only)]
    if not studies:
        parser.error(f"no case study matches {' '.join(args.only)}; expected some of "
                     f"{', '.join(s.key for s in CASE_STUDIES)}")
    from auvsim.compare import make_figures
    runs_dir = args.runs_dir or Path(tempfile.mkdtemp(prefix="auvsim-case-studies-"))
    try:
        for study in studies:
            folders = [run_sweep(study.sweep, runs_dir, args.jobs)]
            written = make_figures(folders, args.out_dir, signals=study.signals, metrics=study.metrics,
                                   against=study.against, label_by=study.label_by or None,
                                   title=study.title, panels=study.key, dpi=80)
            print_figures(study, folders)
            for path in written:
                print(f"  {path.relative_to(REPO) if path.is_relative_to(REPO) else path}")
    finally:
        if not args.keep and args.runs_dir is None:
            shutil.rmtree(runs_dir, ignore_errors=True)
        elif args.keep or args.runs_dir is not None:
            print(f"make_case_study_figures: the runs are in {runs_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
