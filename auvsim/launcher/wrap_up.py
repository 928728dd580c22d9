"""Wrap-up after the run: metrics.json (the wall-time limit can cut the metrics short), the success
criteria, the summary plot, the recording from the log, the closing lines; and `auvsim finish`,
the same for a run folder whose launcher did not get to it (WrapUp, a stage of its own)."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Optional

from auvsim.launcher.configs import mission_json
from auvsim.launcher.console import auvsim_command, print_progress
from auvsim.launcher.procs import _die_with_parent
from auvsim.launcher.run_folder import RunResult
from auvsim.launcher.startup import RunRefused
from auvsim.launcher.supervision import _last_progress
from auvsim.metrics import compute_metrics

if TYPE_CHECKING:
    from auvsim.launcher.startup import Handshakes
    from auvsim.launcher.state import RunState
    from auvsim.launcher.supervision import MissionEnd

def success_criteria(success) -> list[str]:
    """The scenario's success criteria as 'field <= / >= limit' texts (auvsim.schema.Success)."""
    out = []
    for key, value in success.model_dump(exclude_none=True).items():
        items = value.items() if isinstance(value, dict) else [(None, value)]
        for sub, limit in items:
            if limit is None:
                continue
            name = key if sub is None else f"{key}.{sub}"
            out.append(f"{name}: {'>=' if key.endswith('_min') else '<='} {limit:g}")
    return out

class _WallTimeout(BaseException):
    """Raised by the SIGALRM handler while the metrics are computed past the wall-time limit."""

class _SkipRest(BaseException):
    """Raised by the signal handler in the plot and recording part of the wrap-up: skip the rest.
    Not an Exception, so no `except Exception` on the way swallows it."""


# The plot and the recording are drawn in child processes of their own, side by side, each started
# early enough to have its heavy imports done (matplotlib about 0.4 s, Rerun about 0.4 s on a quiet
# box) by the time metrics.json is written: the launcher starts them while the run's processes start
# (Extras.warm), on the CPUs the run does not use. A child imports, then waits for one line on its
# stdin: "go" draws, anything else (or the end of the file) ends it without drawing. SIGTERM ends it
# through SystemExit, so a picture half drawn leaves no temporary file; a child that has drawn ends
# at once (os._exit: its file is whole by then).
_CHILD_PRELUDE = """
import os, signal, sys
signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C is the launcher's to judge

def _done():
    # Its file is whole (written and renamed, or the recording flushed and closed): end without the
    # interpreter's tear-down (measured on a loaded 2-core box, load 8.5: 1.35 s after a recording,
    # 0.55 s after a plot, 0.22 s with numpy, pydantic and lcm alone).
    sys.stderr.flush()
    os._exit(0)
"""
PLOT_CHILD = _CHILD_PRELUDE + """
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot
from pathlib import Path
from auvsim.plots import summary_plot
import auvsim.plots.summary, auvsim.plots.plan_view  # what summary_plot draws with, imported while it waits
if sys.stdin.readline().strip() != "go":
    sys.exit(0)
log, out, title, prefix = sys.argv[1:5]
try:
    summary_plot(Path(log), Path(out), title, prefix)
except Exception as e:
    print(f"auvsim: summary plot failed: {e}", file=sys.stderr)
_done()
"""
RECORDING_CHILD = _CHILD_PRELUDE + """
from pathlib import Path
from viz.replay import ReplayInputError, build_recording, write_geojson
if sys.stdin.readline().strip() != "go":
    sys.exit(0)
run_dir, out, prefix = sys.argv[1:4]
try:
    if sys.argv[4:] != ["track"]:  # "track": the live recorder wrote the recording, the GeoJSON is left
        build_recording(Path(run_dir), Path(out), channel_prefix=prefix)
except ReplayInputError as e:
    if e.exit_code == 1:  # the run ended before the plant published anything
        print("auvsim: no recording: the log holds none of the recorded channels (the run ended before the "
              "plant published)", file=sys.stderr)
    else:
        print(f"auvsim: building the recording from the log failed: {e}", file=sys.stderr)
except Exception as e:
    print(f"auvsim: building the recording from the log failed: {e}", file=sys.stderr)
try:  # track.geojson beside it, when the scenario sets mission.origin (docs/recording.md)
    write_geojson(Path(run_dir), channel_prefix=prefix)
except Exception as e:
    print(f"auvsim: writing track.geojson failed: {e}", file=sys.stderr)
_done()
"""
EXTRA_STOP_GRACE_S = 2.0  # a stopped child's time to remove its temporary files before SIGKILL


class _Extra:
    """One wrap-up part (the summary plot, the recording) in a child process of its own."""

    def __init__(self, part: str, argv: list[str], cpus: Optional[set[int]]) -> None:
        self.part = part

        def before_exec() -> None:
            _die_with_parent()
            if cpus:
                os.sched_setaffinity(0, cpus)
        self.popen = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, start_new_session=True,
                                      preexec_fn=before_exec)

    def tell(self, go: bool) -> None:
        if go:  # the run is over: every CPU this process may use (it was kept off the run's while it ran)
            try:
                os.sched_setaffinity(self.popen.pid, os.sched_getaffinity(0))
            except OSError:
                pass  # it has ended
        try:
            self.popen.stdin.write(b"go\n" if go else b"no\n")
            self.popen.stdin.close()
        except (BrokenPipeError, OSError):
            pass  # it ended already (its import failed: it said so on stderr)

    def done(self) -> bool:
        return self.popen.poll() is not None

    def stop(self) -> None:
        """Ends it if it still runs (SIGTERM, then SIGKILL after EXTRA_STOP_GRACE_S), by its pid."""
        if self.popen.poll() is None:
            self.popen.terminate()
            try:
                self.popen.wait(EXTRA_STOP_GRACE_S)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait()
        try:
            self.popen.stdin.close()
        except OSError:
            pass


class Extras:
    """The plot and the recording of one run folder, drawn side by side in child processes."""

    def __init__(self, run_dir: Path, title: str, channel_prefix: str) -> None:
        self.run_dir = run_dir
        self.title = title
        self.prefix = channel_prefix
        self.children: dict[str, _Extra] = {}

    def start(self, part: str, cpus: Optional[set[int]] = None) -> None:
        """Starts the child of `part` ("summary plot", "recording", "track": track.geojson alone)
        unless it runs already."""
        if part in self.children:
            return
        d = self.run_dir
        argv = ([sys.executable, "-c", PLOT_CHILD, str(d / "bus.lcmlog"), str(d / "summary.png"), self.title,
                 self.prefix] if part == "summary plot" else
                [sys.executable, "-c", RECORDING_CHILD, str(d), str(d / "recording.rrd"), self.prefix]
                + (["track"] if part == "track" else []))
        self.children[part] = _Extra(part, argv, cpus)

    def warm(self, parts: list[str], run_cpus: Optional[set[int]]) -> None:
        """Starts the children of `parts` early, on the CPUs the run's processes are not confined to
        (any, if they are not confined or no other CPU is ours)."""
        others = os.sched_getaffinity(0) - run_cpus if run_cpus else set()
        for part in parts:
            self.start(part, others or None)

    def go(self, parts: list[str]) -> None:
        """Draws `parts` (starting any not warm yet); the other warm children end without drawing."""
        for part in parts:
            self.start(part)
        for part, child in self.children.items():
            child.tell(part in parts)

    def wait(self, pending: list[str]) -> None:
        """Until every child has ended; `pending` loses each part as its child ends."""
        while True:
            for part, child in self.children.items():
                if child.done() and part in pending:
                    pending.remove(part)
            running = [c for c in self.children.values() if not c.done()]
            if not running:
                return
            try:
                running[0].popen.wait(0.05)
            except subprocess.TimeoutExpired:
                pass

    def stop(self) -> None:
        """Ends every child that still runs (a skipped wrap-up, a launcher on its way out)."""
        for child in self.children.values():
            child.stop()


def closing_lines(run_dir: Path) -> list[str]:
    """The closing lines that name what the wrap-up left in `run_dir`, each file only when it is
    there: metrics, the pictures, the GeoJSON, the recording with how to watch it (`auvsim view`,
    whose viewers bind 127.0.0.1; `--web` serves the web viewer where there is no display)."""
    lines = [f"metrics: {run_dir / 'metrics.json'}"]
    for label, name in (("plot", "summary.png"), ("plan view", "plan_view.png"), ("track", "track.geojson")):
        if (run_dir / name).exists():
            lines.append(f"{label}: {run_dir / name}")
    rrd = run_dir / "recording.rrd"
    if rrd.exists():
        auvsim = auvsim_command()
        lines.append(f"recording: {rrd} (watch it: {auvsim} view {run_dir}; on a machine without a display: "
                     f"{auvsim} view {run_dir} --web)")
    return lines


class WrapUp:
    """What a run leaves, after it: metrics.json, the plot, the recording. Its state is how far
    the wrap-up has got (phase: "" while the run goes, "metrics", "extras", "done") and the signal
    that cut it short; `finishing` for `auvsim finish` (no live run, only its folder)."""

    def __init__(self, run: "RunState", mission: "MissionEnd", handshakes: Optional["Handshakes"] = None) -> None:
        self.run = run
        self.mission = mission
        self.handshakes = handshakes               # what was heard on the bus (None: a folder being finished)
        self.phase = ""                            # "" running; "metrics", "extras", "done": after the run
        self.computing = False                     # in compute_metrics: the wall-time limit interrupts it
        self.finishing = False                     # `auvsim finish`: no live run, only its folder
        self.skip_signal: Optional[str] = None     # the signal that cut the wrap-up short
        self.finish_dir: Optional[Path] = None
        self.extras: Optional[Extras] = None       # the plot's and the recording's children (started early by warm)

    def title(self) -> str:
        s = self.run.scenario
        return f"{s.name}: {s.description}" if s.description else s.name

    def warm(self, run_dir: Path) -> None:
        """Starts the plot's and the recording's children before the run, so their imports are
        done by the time metrics.json is (what the options ask for: the live recorder writes its
        own recording, and a wrap-up that finds it missing starts the child then)."""
        o = self.run.options
        parts = (["summary plot"] if o.plots else []) + (["recording"] if o.recorder == "after" else [])
        mission = self.run.scenario.mission
        if o.recorder == "live" and mission is not None and mission.origin.latitude_deg is not None:
            parts.append("track")   # track.geojson from the log, beside the live recorder's recording
        if parts:
            self.extras = Extras(run_dir, self.title(), o.channel_prefix)
            self.extras.warm(parts, self.run.cpus)

    def stop_extras(self) -> None:
        """Ends the children that still run (their parts are not drawn)."""
        if self.extras is not None:
            self.extras.stop()

    def last_clock(self):
        """An external plant's last SIM_CLOCK of this run, as heard (None: none, or not listening)."""
        return self.handshakes.last_clock if self.handshakes is not None else None

    def on_signal(self, name: str) -> None:
        """A signal in the wrap-up: the first one skips what is left after metrics.json: deferred
        while the metrics are computed and written, at once (_SkipRest) in the plot and the
        recording."""
        if self.phase == "done" or self.skip_signal is not None:
            return
        self.skip_signal = name
        if not self.run.options.quiet:  # os.write: no re-entry into sys.stderr's buffer from a handler
            os.write(2, (f"\nauvsim: {name}: " + ("skipping the rest of the wrap-up (metrics.json is written)"
                                                  if self.phase == "extras" else
                                                  "writing metrics.json first, then skipping the plot and the "
                                                  "recording") + "\n").encode())
        if self.phase == "extras":
            raise _SkipRest(name)

    def finish_folder(self, run_dir: Path, plot: bool = True) -> RunResult:
        """metrics.json (then the plot and the recording) of a run folder, from its log."""
        log = run_dir / "bus.lcmlog"
        if not log.exists():
            raise RunRefused(f"{run_dir}: holds no bus.lcmlog: nothing to finish from")
        self.finish_dir = run_dir
        started = run_dir / "run.json" if (run_dir / "run.json").exists() else run_dir / "scenario.resolved.yaml"
        wall_time = max(log.stat().st_mtime - started.stat().st_mtime, 0.0)  # about: start to the log's last write
        metrics = self.finish(run_dir, "failed", "", wall_time, plot)
        return RunResult(run_dir, metrics["status"], metrics["reason"], metrics)

    def _log_outcome(self, m: dict) -> tuple[str, str]:
        """auvsim finish: how the run ended, as far as its log tells. Normally: a final tick at
        duration_s (or the mission ended); otherwise it did not end normally (the launcher died)."""
        try:
            from auvbus.eventlog import read_log
            clocks = read_log(self.finish_dir / "bus.lcmlog", ["SIM_CLOCK"], self.run.options.channel_prefix,
                              run_id=self.run.run_id or None).get("SIM_CLOCK", [])
        except Exception:  # noqa: BLE001
            clocks = []
        final = next((c for c in reversed(clocks) if c.final_tick), None)
        sim_time = m.get("sim_time_s", 0.0)
        note = "finished from its log by `auvsim finish`"
        if self.run.done_file is not None and self.mission.end is not None:
            status, reason = self.mission.outcome()
            return status, f"{reason} ({note})"
        if final is not None and final.utime >= round(self.run.scenario.duration_s * 1e6) - round(
                0.5 * self.run.scenario.clock.control_period_s * 1e6):
            return "ok", f"completed ({note}; the processes' exit statuses are not known)"
        if final is not None:
            return "failed", (f"the run did not end normally: its final tick came at t = {final.utime * 1e-6:g} s, "
                              f"before duration_s = {self.run.scenario.duration_s:g} s ({note})")
        return "failed", (f"the run did not end normally: its log has no final tick and ends at t = {sim_time:g} s "
                          f"of {self.run.scenario.duration_s:g} s (the launcher was killed, or the machine stopped?) ({note})")

    def on_alarm(self, _sig, _frm) -> None:
        """SIGALRM at the wall-time limit in the wrap-up: it interrupts the metrics being computed
        (metrics.json is then written without them) and skips the plot and the recording."""
        if self.phase == "done":
            return
        if self.phase == "metrics" and self.computing:
            raise _WallTimeout()
        if self.skip_signal is None:
            self.skip_signal = "wall-time limit"
        if self.phase == "extras":
            raise _SkipRest(self.skip_signal)

    def judge(self, metrics: dict) -> tuple[str, str]:
        """Planner timing into metrics; an ok run that misses the scenario's success criteria fails."""
        if self.mission.end is not None and isinstance(metrics.get("mission"), dict):
            for key in ("max_step_ms", "max_planning_step_ms"):
                if key in self.mission.end:
                    metrics["mission"][f"planner_{key}"] = self.mission.end[key]
        period_s = self.run.scenario.clock.control_period_s
        ended = metrics.get("sim_time_s", 0.0)
        if self.run.scenario.processes.plant == "external" and self.last_clock() is not None and self.last_clock().final_tick:
            ended = self.last_clock().utime * 1e-6  # its final tick, as heard on the bus
        if (metrics["status"] == "ok" and self.run.done_file is None and not self.finishing
                and ended < self.run.scenario.duration_s - 0.5 * period_s):
            # A plant runs to duration_s (its final tick at utime = duration_s) unless a mission
            # ends the run: ours, and an external one too.
            metrics["status"] = "failed"
            if self.run.scenario.processes.plant == "internal":
                metrics["reason"] = (f"the plant ended at t = {ended:g} s, before duration_s "
                                     f"= {self.run.scenario.duration_s:g} s (see logs/plant.log)")
            else:
                metrics["reason"] = (f"the external plant ended at t = {ended:g} s, before the expected end at "
                                     f"duration_s = {self.run.scenario.duration_s:g} s (its final tick must be at utime = "
                                     f"duration_s; README: External roles)")
        if self.run.scenario.success is not None:
            checked = success_criteria(self.run.scenario.success)
            if metrics["status"] != "ok":
                metrics["success"] = {"checked": [], "unmet": [], "criteria": checked,
                                      "not_checked": "the run failed before its success criteria could count"}
                return metrics["status"], metrics["reason"]
            from auvsim.mission_metrics import unmet_criteria
            unmet = unmet_criteria(metrics, self.run.scenario.success)
            metrics["success"] = {"checked": checked, "unmet": unmet, "met": not unmet}
            if unmet:
                metrics["status"] = "failed"
                metrics["reason"] = "success criteria not met: " + "; ".join(unmet)
        return metrics["status"], metrics["reason"]

    def finish(self, run_dir: Path, status: str, reason: str, wall_time: float,
                plot: bool = True) -> dict:
        """The wrap-up after the run: metrics.json, then the summary plot, then the recording
        from the log; a signal skips what is left after metrics.json (see _on_signal), and so
        does the wall-time limit, which also cuts the metrics short (metrics.json is then written
        with the run's outcome, marked wall_timeout, and `auvsim finish` can compute the rest)."""
        timer = threading.current_thread() is threading.main_thread() and math.isfinite(self.run.deadline)
        if timer:
            old_alarm = signal.signal(signal.SIGALRM, self.on_alarm)
            signal.setitimer(signal.ITIMER_REAL, max(self.run.deadline - time.monotonic(), 1e-3))
        try:
            return self._wrap_up(run_dir, status, reason, wall_time, plot)
        finally:
            if timer:
                signal.setitimer(signal.ITIMER_REAL, 0.0)
                signal.signal(signal.SIGALRM, old_alarm)

    def _wrap_up(self, run_dir: Path, status: str, reason: str, wall_time: float, plot: bool) -> dict:
        log = run_dir / "bus.lcmlog"
        rrd = run_dir / "recording.rrd"
        build_rrd = log.exists() and self.run.options.recorder != "none" and not rrd.exists()
        mission = self.run.scenario.mission
        # the live recorder's recording: track.geojson from the log still (the recording child writes it)
        track = (log.exists() and self.run.options.recorder != "none" and not build_rrd and mission is not None
                 and mission.origin.latitude_deg is not None and not (run_dir / "track.geojson").exists())
        plot = plot and log.exists()
        if not self.run.options.quiet:
            extras = (["plot"] if plot else []) + (["recording"] if build_rrd else []) + (["track"] if track else [])
            print(f"auvsim: {'finishing the run folder' if self.finishing else 'the run has ended'}; writing metrics"
                  + (f", {' and '.join(extras)} (Ctrl-C skips the {' and '.join(extras)})" if extras else ""),
                  file=sys.stderr, flush=True)
        m: dict = {}
        timed_out = False
        if log.exists():
            try:
                hull = self.run.resolved.vehicle.hull
                self.computing = True
                if time.monotonic() >= self.run.deadline:
                    raise _WallTimeout()
                m = compute_metrics(log, self.run.options.channel_prefix,
                                    mission=mission_json(self.run.resolved) if self.run.scenario.mission is not None else None,
                                    mission_outcome=self.mission.end,
                                    seabed={"depth_m": self.run.scenario.environment.seabed_depth_m,
                                            "hull_length_m": hull.length_m, "hull_diameter_m": hull.diameter_m})
            except _WallTimeout:
                timed_out, m = True, {}
            except Exception as e:  # noqa: BLE001 - a broken log must not hide the run's status
                m = {"log_error": str(e)}
            finally:
                self.computing = False
        if self.finishing:
            status, reason = self._log_outcome(m)
        if timed_out:  # no metrics from the log: the simulated time from our plant's last progress line
            plant = next((p for p in self.run.procs if p.name == "plant"), None)
            t_sim = _last_progress(plant.log_path) if plant is not None else None
            if t_sim is not None:
                m["sim_time_s"] = t_sim
        sim_time = m.get("sim_time_s", 0.0)
        metrics = {
            "status": status,
            "reason": reason or ("completed" if status == "ok" else ""),
            "scenario": self.run.scenario.name,
            "scenario_file": str(self.run.resolved.path),
            "seed": self.run.scenario.seed,
            "sim_time_s": sim_time,
            "wall_time_s": wall_time,
            "realtime_factor": sim_time / wall_time if wall_time > 0 else 0.0,
            "processes": {p.name: {"exit_status": p.exit_status, "pid": p.popen.pid if p.popen else None}
                          for p in self.run.procs},
            "cpus": sorted(self.run.cpus) if self.run.cpus else "any",  # where the run's processes ran
            "lockstep_participants": self.run.lockstep_participants,  # the SIM_ACK names the plant waited for
            "bus": self.run.bus_info,  # the URL and how the run's bus was isolated
            "run_id": self.run.run_id,  # the nonce every message of the run carries (run.json has it too)
            **({"cpu_wait_s": round(self.run.cpu_wait_s, 3)} if self.run.cpu_wait_s is not None else {}),
            **{k: v for k, v in m.items() if k != "sim_time_s"},
        }
        if self.finishing:
            metrics["finished_by"] = "auvsim finish"  # from the folder, after the launcher had gone
        if timed_out:
            metrics["wall_timeout"] = {"limit_s": self.run.options.wall_timeout_s, "reached_in": "metrics",
                                       "note": "metrics not computed from the log: run `auvsim finish RUN_DIR`"}
            if metrics["status"] == "ok":  # a run whose metrics were not computed cannot be judged
                metrics["status"] = "failed"
                metrics["reason"] = (f"{self.run.wall_limit_text()} while the metrics were computed (the run itself "
                                     f"had ended: {metrics['reason']})")
            if not self.run.options.quiet:
                print(f"auvsim: {self.run.wall_limit_text()} while computing the metrics: metrics.json holds the run's "
                      f"outcome only; `auvsim finish {run_dir}` computes the rest", file=sys.stderr)
        timing = run_dir / "timing.json"
        if timing.exists():
            try:
                metrics["clock_timing"] = json.loads(timing.read_text())
            except ValueError:
                pass
        status, reason = (metrics["status"], metrics["reason"]) if timed_out else self.judge(metrics)
        tmp = run_dir / "metrics.json.tmp"
        tmp.write_text(json.dumps(metrics, indent=2))
        tmp.replace(run_dir / "metrics.json")  # whole or not at all
        pending = (["summary plot"] if plot else []) + (["recording"] if build_rrd else []) + (["track"] if track else [])
        try:
            self.phase = "extras"
            if self.skip_signal is not None or timed_out:
                raise _SkipRest(self.skip_signal or "wall-time limit")
            if pending:
                if self.extras is None:
                    self.extras = Extras(run_dir, self.title(), self.run.options.channel_prefix)
                self.extras.go(pending)
                self.extras.wait(pending)
            elif self.extras is not None:
                self.extras.go([])  # warm children with nothing to draw end at once
        except _SkipRest as e:
            self.phase = "done"  # no further signal interrupts the clean-up below
            self.skip_signal = self.skip_signal or str(e)
            self.stop_extras()  # before their files are removed: a child still drawing is ended first
            for part, path in (("summary plot", run_dir / "summary.png"), ("summary plot", run_dir / "plan_view.png"),
                               ("recording", rrd), ("track", run_dir / "track.geojson")):
                if part in pending:
                    path.unlink(missing_ok=True)  # a partial file is no file
            if pending:
                print(f"auvsim: {self.skip_signal}: skipped the {' and '.join(pending)}; metrics.json is "
                      + ("written (the run's outcome, no metrics from the log)" if timed_out else "complete"),
                      file=sys.stderr)
                metrics["skipped"] = {"parts": pending, "by": self.skip_signal}  # said in metrics.json too
                if self.skip_signal == "wall-time limit" and "wall_timeout" not in metrics:
                    metrics["wall_timeout"] = {"limit_s": self.run.options.wall_timeout_s, "reached_in": "extras"}
                tmp.write_text(json.dumps(metrics, indent=2))
                tmp.replace(run_dir / "metrics.json")
        finally:
            self.phase = "done"
            self.stop_extras()
        if not self.run.options.quiet:
            print_progress(sim_time, wall_time, self.run.scenario.duration_s, final=True)
            e = metrics.get("energy_J", {}).get("total", 0.0)
            print(f"auvsim: {status}{': ' + reason if reason else ''}\n"
                  f"  simulated {sim_time:.1f} s in {wall_time:.1f} s wall ({metrics['realtime_factor']:.0f}x real time), "
                  f"thruster energy {e:.1f} J\n"
                  f"  run folder: {run_dir}" + (f"\n  log: {log}" if log.exists() else "")
                  + "".join(f"\n  {line}" for line in closing_lines(run_dir)), file=sys.stderr)
        return metrics
