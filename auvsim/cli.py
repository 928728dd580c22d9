"""The `auvsim` command: run, finish, sweep, replay, validate, schema."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from auvsim.schema import (ScenarioError, describe_run, estimate_run, free_bytes_at, is_vehicle_file, json_schema,
                           load_scenario, load_vehicle, read_yaml, run_size_problem)


def _cmd_validate(args) -> int:
    from auvsim.batch.spec import is_sweep_mapping  # the rule `auvsim sweep FILE` goes by
    bad = 0
    for path in args.files:
        try:
            if is_sweep_mapping(read_yaml(Path(path))):
                from auvsim.batch.cli import BatchOptions, validate_sweep_file
                print(validate_sweep_file(Path(path), BatchOptions(runs_dir=Path(args.runs_dir), jobs=args.jobs,
                                                                   long_run=args.long_run, quiet=True)))
                continue
            if is_vehicle_file(path):
                vehicle, thrusters = load_vehicle(path)
                print(f"{path}: ok (vehicle file: {vehicle.name}, {len(thrusters)} "
                      f"thruster{'s' if len(thrusters) != 1 else ''})")
                continue
            r = load_scenario(path)
        except ScenarioError as e:
            print(e, file=sys.stderr)
            bad += 1
            continue
        n = len(r.thrusters)
        external = [role for role in ("plant", "commander", "references") if getattr(r.scenario.processes, role) == "external"]
        note = f"; {', '.join(external)} external: run it with --lcm-url" if external else ""
        print(f"{path}: ok (vehicle {r.vehicle.name}, {n} thruster{'s' if n != 1 else ''}, "
              f"{r.scenario.duration_s:g} s{note})")
        estimate = estimate_run(r)
        if estimate.long:  # a duration typed in ms validates: say what it would take
            print(describe_run(r, estimate), file=sys.stderr)
    return 2 if bad else 0


def _cmd_run(args) -> int:
    try:
        if is_vehicle_file(args.scenario):
            raise ScenarioError(f"{args.scenario}: this is a vehicle file, not a scenario: a scenario names it in "
                                f"vehicle.file (auvsim validate checks a vehicle file alone)")
        resolved = load_scenario(args.scenario)
        estimate = estimate_run(resolved, live_recorder=(args.recorder or ("live" if args.spawn_viewer else
                                                                           "after")) == "live")
        free, where = free_bytes_at(Path(args.runs_dir))
        problem = run_size_problem(resolved, estimate, free, where, args.long_run)
        if problem:
            raise ScenarioError(problem)
        if estimate.long:
            print(describe_run(resolved, estimate), file=sys.stderr)
    except ScenarioError as e:
        print(e, file=sys.stderr)
        print("auvsim: nothing was started", file=sys.stderr)
        return 2
    early = None
    if not args.lcm_url:  # a valid scenario: the run's namespace agent starts while the launcher is imported
        from auvbus.channels import DEFAULT_LCM_URL
        from auvsim.isolation import RunNamespace
        try:
            early = RunNamespace(DEFAULT_LCM_URL, wait=False)
        except OSError:
            early = None  # the launcher starts one itself (and says why if it cannot)
    from auvsim.launcher import Launcher, RunOptions, RunRefused  # imports lcm bindings
    from auvsim.launcher.run import close_spare_namespace, offer_namespace
    if early is not None:
        offer_namespace(early)
    options = RunOptions(runs_dir=Path(args.runs_dir), lcm_url=args.lcm_url, channel_prefix=args.channel_prefix,
                         wall_timeout_s=args.wall_timeout_s, quiet=args.quiet,
                         recorder=args.recorder or ("live" if args.spawn_viewer else "after"),
                         spawn_viewer=args.spawn_viewer, plots=not args.no_plot)
    try:
        result = Launcher(resolved, options).run()  # RunRefused before it starts anything
    except RunRefused as e:
        close_spare_namespace()
        print(f"auvsim: {e}", file=sys.stderr)
        print("auvsim: nothing was started", file=sys.stderr)
        return 2
    if args.print_run_dir:
        print(result.run_dir)
    return 0 if result.status == "ok" else 1


def _cmd_finish(args) -> int:
    from auvsim.launcher import Launcher, RunOptions, RunRefused  # imports lcm bindings
    run_dir = Path(args.run_dir)
    if not run_dir.is_dir():
        print(f"auvsim finish: {run_dir}: no such run folder", file=sys.stderr)
        return 2
    options = RunOptions(runs_dir=run_dir.parent, channel_prefix=args.channel_prefix, quiet=args.quiet,
                         recorder="none" if args.no_recording else "after")
    try:
        launcher = Launcher.for_folder(run_dir, options)
        result = launcher.finish_folder(run_dir, plot=not args.no_plot)
    except RunRefused as e:
        print(f"auvsim finish: {e}", file=sys.stderr)
        return 2
    return 0 if result.status == "ok" else 1


def _cmd_sweep(args) -> int:
    batch = {"jobs": args.jobs, "engine": args.engine, "ray_address": args.ray_address,
             "recorder": args.recorder, "plots": args.plots, "timeout_s": args.timeout_s}
    if not args.set:  # a sweep file
        from auvsim.batch.cli import run_sweep_file
        return run_sweep_file(Path(args.scenario), Path(args.runs_dir), args.quiet, args.long_run, batch)
    from auvsim.batch.cli import run_set_sweep
    from auvsim.sweep import parse_set
    try:
        sets = [parse_set(s) for s in args.set]
    except ValueError as e:
        print(f"auvsim sweep: {e}", file=sys.stderr)
        return 2
    try:
        load_scenario(args.scenario)
    except ScenarioError as e:
        print(e, file=sys.stderr)
        return 2
    return run_set_sweep(Path(args.scenario), sets, Path(args.runs_dir), args.quiet, args.long_run, **batch)


def _cmd_compare(args) -> int:
    from auvsim.compare.command import run
    return run(args)


def _cmd_replay(args) -> int:
    from viz.replay import main as replay_main
    argv = [args.source, "--channel-prefix", args.channel_prefix] + (["--out", args.out] if args.out else [])
    return replay_main(argv)


def _cmd_identify(args) -> int:
    from auvsim.identify.run import main as identify_main
    return identify_main(args)


def _cmd_view(args) -> int:
    from viz.view import run
    return run(args)


def _cmd_schema(args) -> int:
    from auvsim.schema import Vehicle
    if args.markdown:
        from auvsim.schema.docs import scenario_markdown
        text = scenario_markdown().rstrip("\n")
    else:
        text = json.dumps(Vehicle.model_json_schema() if args.vehicle else json_schema(), indent=2)
    if args.output:
        Path(args.output).write_text(text + "\n")
    else:
        print(text)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="auvsim", description="AUV mission simulator: launch and check scenarios.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="run a scenario into a new run folder",
                       description="Validate SCENARIO, then run it on an isolated bus into runs/<name>-<timestamp>/: "
                                   "bus.lcmlog, logs/, metrics.json, summary.png, recording.rrd, model.xml. Exit 0 ok, 1 failed, "
                                   "2 bad input (nothing started). Ctrl-C stops the run; once it has ended, a "
                                   "Ctrl-C skips the summary plot and the recording (metrics.json is always "
                                   "written).")
    p.add_argument("scenario")
    p.add_argument("--runs-dir", default="runs", help="parent folder of run folders (default: %(default)s)")
    p.add_argument("--lcm-url", default=None,
                   help="join this existing LCM network instead of an isolated one (real links, your own tools; needed for "
                        "external roles, whose processes cannot join the isolated bus)")
    p.add_argument("--channel-prefix", default="", help="prefix of every channel name")
    p.add_argument("--wall-timeout-s", type=float, default=3600.0,
                   help="wall-time limit of the whole command, the wrap-up included: the run is stopped at it, and "
                        "in the wrap-up metrics.json is written with what is done (marked wall_timeout) and the rest "
                        "skipped (default: %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no progress or summary on stderr")
    p.add_argument("--long-run", action="store_true",
                   help="run a scenario beyond the cap (over a simulated day or 10 GB of estimated bus log), which "
                        "is refused without it; a log larger than the free space is refused in any case")
    p.add_argument("--print-run-dir", action="store_true", help="print the run folder on stdout at the end")
    p.add_argument("--recorder", choices=("live", "after", "none"), default=None,
                   help="Rerun recording.rrd: 'after' (default: built from the bus log when the run ends, costs the "
                        "run nothing), 'live' (the recorder runs on the bus as a lockstep participant; default with "
                        "--spawn-viewer), 'none'. Both give the same entity layout")
    p.add_argument("--spawn-viewer", action="store_true",
                   help="watch while it runs: live recorder streaming to a Rerun viewer it spawns on 127.0.0.1")
    p.add_argument("--no-plot", action="store_true",
                   help="do not draw summary.png (`auvsim finish RUN_DIR` can draw it later)")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("finish", help="write metrics.json, the plot and the recording of a run folder from its log",
                       description="For a run whose launcher did not get to finish it (killed with SIGKILL, the "
                                   "machine stopped): compute metrics.json from RUN_DIR's bus.lcmlog and the resolved "
                                   "scenario kept in the folder, then the summary plot and the recording. A run whose "
                                   "log has no final tick at duration_s (or no mission end) is marked as not ended "
                                   "normally (status failed). Also recomputes a finished run's files. Exit 0 ok, 1 "
                                   "failed, 2 not a run folder.")
    p.add_argument("run_dir", metavar="RUN_DIR")
    p.add_argument("--no-plot", action="store_true", help="do not draw summary.png")
    p.add_argument("--no-recording", action="store_true", help="do not build recording.rrd")
    p.add_argument("--channel-prefix", default="", help="prefix of the channel names in the log")
    p.add_argument("--quiet", action="store_true", help="no summary on stderr")
    p.set_defaults(func=_cmd_finish)

    p = sub.add_parser("sweep", help="run a sweep file, or a scenario over a grid of --set values",
                       description="Run a sweep file (docs/sweeps.md: a base scenario, cases (values that go "
                                   "together), grid axes, samples, replicates, what each run keeps, pass/fail "
                                   "criteria), or SCENARIO once per combination of the --set values; runs go side by side (-j) on this machine or "
                                   "on Ray; print a table and write sweep.csv / sweep.json (and summary.csv over "
                                   "replicates) next to the run folders. Exit 0 every run ok (and passed), 1 some "
                                   "did not or the sweep was interrupted, 2 bad input (nothing started). Example: "
                                   "auvsim sweep scenarios/cs1_sway_100mm.yaml --set sensors.position.delay_s=0.25,0.5")
    p.add_argument("scenario", metavar="SWEEP_FILE|SCENARIO")
    p.add_argument("--set", action="append", default=[], metavar="PATH=V1,V2,...",
                   help="with a scenario: dotted field path of the scenario file and its values (repeatable: grid)")
    p.add_argument("-j", "--jobs", type=int, default=None,
                   help="runs at a time (default: the CPUs this process may use); a lockstep run waits for a CPU "
                        "no other run has claimed")
    p.add_argument("--engine", choices=("pool", "ray"), default="pool",
                   help="pool: worker processes on this machine (default); ray: a Ray task per run")
    p.add_argument("--ray-address", default=None,
                   help="the Ray cluster (default: RAY_ADDRESS; without either a local Ray on 127.0.0.1)")
    p.add_argument("--recorder", choices=("none", "after"), default="none",
                   help="each run's recording.rrd: none (default) or after (built from its log)")
    p.add_argument("--plots", action="store_true", help="draw each run's summary.png (default: none)")
    p.add_argument("--timeout-s", type=float, default=None,
                   help="wall-time limit of each run (default: the sweep file's timeout_s, 3600 s)")
    p.add_argument("--runs-dir", default="runs", help="parent folder (default: %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--long-run", action="store_true",
                   help="allow variants beyond the cap of auvsim run --long-run (over a simulated day or 10 GB of "
                        "estimated bus log); logs larger than the free space, one or all together, are refused anyway")
    p.set_defaults(func=_cmd_sweep)

    from auvsim.compare.command import DESCRIPTION, add_arguments  # argparse only
    p = sub.add_parser("compare", help="figures that compare runs: a signal per variant, a metric against a parameter",
                       description=DESCRIPTION)
    add_arguments(p)
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser("replay", help="build a Rerun recording from a run folder or any LCM event log",
                       description="Build recording.rrd (same layout as a live recording) from a run folder's "
                                   "bus.lcmlog, or from a log recorded off a real vehicle link (only the channels "
                                   "present are drawn). Open it with auvsim view FILE. Exit 0 written, 1 the log holds "
                                   "none of the recorded channels (e.g. a prefixed log without --channel-prefix; "
                                   "nothing written), 2 no such file or not an LCM event log.")
    p.add_argument("source", help="run folder or event log")
    p.add_argument("--out", help="output .rrd (default: recording.rrd beside the log)")
    p.add_argument("--channel-prefix", default="", help="prefix of the channel names in the log")
    p.set_defaults(func=_cmd_replay)

    p = sub.add_parser("view", help="open the Rerun viewer on a run's recording (--web: in a browser), on 127.0.0.1",
                       description="Open a run folder's recording.rrd (built from its log if missing) in the Rerun "
                                   "viewer, or with --web serve Rerun's web viewer and print its URL; every server on "
                                   "127.0.0.1 only (docs/recording.md). Exit 0 ended, 1 cannot start, 2 no recording.")
    p.add_argument("source", type=Path, help="run folder or .rrd file")
    p.add_argument("--web", action="store_true", help="serve the web viewer on 127.0.0.1 and print its URL")
    p.add_argument("--port", type=int, default=9876, help="the viewer's gRPC port (default %(default)s; 0: free)")
    p.add_argument("--web-port", type=int, default=9090, help="the web viewer's HTTP port (default %(default)s; 0: free)")
    p.set_defaults(func=_cmd_view)

    p = sub.add_parser("identify", help="identify a vehicle's coefficients from bus logs into a vehicle overlay",
                       description="Fit the added mass, linear and quadratic damping, net buoyancy (heave) and the "
                                   "thrusters' lag of each DOF the LOGs excite (surge, sway, heave, yaw); write them "
                                   "as a vehicle overlay for vehicle.overrides, print each with its 95 % interval "
                                   "and what the logs cannot tell apart, and draw measured against predicted per DOF "
                                   "(OUTPUT's stem + _DOF.png). Exit 0 written, 2 bad input (docs/identify.md).")
    p.add_argument("logs", nargs="+", metavar="LOG", help="bus log or run folder (repeatable)")
    p.add_argument("-o", "--output", required=True, help="the overlay to write (YAML)")
    p.add_argument("--vehicle", help="the starting vehicle file (default: the vehicle the first LOG's run flew)")
    p.add_argument("--validate", action="append", metavar="LOG",
                   help="a log not fitted: predict it with the identified and the starting vehicle (repeatable)")
    p.add_argument("--dofs", help="comma-separated DOFs to fit (default: those the logs excite)")
    p.add_argument("--delay", action="append", metavar="SIGNAL=SECONDS",
                   help="a navigation signal's transport delay (position, depth, heading, velocity, "
                        "angular_velocity; default: the run's sensors, 0 off a run folder)")
    p.add_argument("--differentiate", action="store_true",
                   help="velocities from the positions and heading even where the logs hold a DVL's and a gyro's")
    p.add_argument("--channel-prefix", default="", help="prefix of the channel names in the logs")
    p.add_argument("--report", help="also write the report as JSON to this file")
    p.add_argument("--no-plots", action="store_true", help="draw no PNG")
    p.set_defaults(func=_cmd_identify)

    p = sub.add_parser("validate", help="check scenario, sweep or vehicle files without running anything",
                       description="Validate each FILE: a scenario with its vehicle file and overrides; a sweep file "
                                   "(recognised as auvsim sweep recognises one: a base: key, or sweep keys and no "
                                   "scenario's) as auvsim sweep checks it before its first run: the file, every "
                                   "variant as a scenario and as the launcher would take it, the size of the runs "
                                   "(docs/sweeps.md); or a vehicle file alone (recognised by its top-level keys). "
                                   "Nothing is run and no folder made. Exit 0 all ok, 2 bad input.")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--runs-dir", default="runs",
                   help="a sweep file: where its folder would go, for the size check (default: %(default)s)")
    p.add_argument("-j", "--jobs", type=int, default=None,
                   help="a sweep file: the runs at a time of the size check (default: the CPUs this process may use)")
    p.add_argument("--long-run", action="store_true",
                   help="a sweep file: allow variants beyond the cap, as auvsim sweep --long-run")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("schema", help="print the JSON Schema of scenario files, or of vehicle files (for editors)",
                       description="Print the JSON Schema of scenario files (a file with extends: need not repeat "
                                   "what its base gives), with --vehicle that of vehicle files, or with --markdown the "
                                   "reference of both as Markdown (docs/scenario.md is made so); for an editor's "
                                   "completion and checks as you type. auvsim validate checks a file as a run "
                                   "would. Exit 0.")
    p.add_argument("-o", "--output", help="write to this file instead of stdout")
    p.add_argument("--vehicle", action="store_true", help="the schema of vehicle files (vehicles/*.yaml)")
    p.add_argument("--markdown", action="store_true", help="the reference of scenario and vehicle files as Markdown "
                                                           "(docs/scenario.md)")
    p.set_defaults(func=_cmd_schema)

    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:  # before a run has its handlers (start-up), or between a sweep's runs
        print("\nauvsim: interrupted (Ctrl-C)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
