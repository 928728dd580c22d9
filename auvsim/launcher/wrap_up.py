"""Wrap-up after the run: metrics.json (the wall-time limit can cut the metrics short), the success
criteria, the summary plot, the recording from the log, the closing lines; and `auvsim finish`,
the same for a run folder whose launcher did not get to it (WrapUp, a part of Launcher)."""
from __future__ import annotations

import json
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path

import yaml

from auvsim.launcher.configs import mission_json
from auvsim.launcher.processes import DONE_FILE
from auvsim.launcher.run_folder import RunOptions, RunResult
from auvsim.launcher.startup import RunRefused
from auvsim.launcher.supervision import _last_progress
from auvsim.metrics import compute_metrics
from auvsim.schema import ResolvedScenario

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


class WrapUp:
    """Launcher's part that writes what a run leaves: metrics.json, the plot, the recording."""

    # ------------------------------------------------------------------ auvsim finish
    @classmethod
    def for_folder(cls, run_dir: Path, options: RunOptions):
        """A launcher for a run folder whose launcher did not finish it (killed, say): the resolved
        scenario kept in the folder, its run id, its mission's end (if the planner wrote one)."""
        from auvsim.schema import Scenario, Thruster, Vehicle
        try:
            d = yaml.safe_load((run_dir / "scenario.resolved.yaml").read_text())
            resolved = ResolvedScenario(path=Path(d["source"]["scenario_file"]),
                                        scenario=Scenario.model_validate(d["scenario"]),
                                        vehicle_path=Path(d["source"]["vehicle_file"]),
                                        vehicle=Vehicle.model_validate(d["vehicle"]),
                                        thrusters=[Thruster.model_validate(t) for t in d["thrusters_resolved"]])
        except (OSError, ValueError, KeyError, TypeError, yaml.YAMLError) as e:
            raise RunRefused(f"{run_dir}: not a run folder auvsim can finish: its scenario.resolved.yaml "
                             f"cannot be read ({e})") from None
        self = cls(resolved, options)
        self.finishing = True
        try:
            info = json.loads((run_dir / "run.json").read_text())
            self.run_id = int(info["run_id"])
        except (OSError, ValueError, KeyError, TypeError):
            self.run_id = 0  # a folder of a launcher before run.json: the log's own id is used
        if self.s.processes.references == "mission_planner":
            self.done_file = run_dir / DONE_FILE
            self._mission_end_seen(None)
        return self

    def finish_folder(self, run_dir: Path, plot: bool = True) -> RunResult:
        """metrics.json (then the plot and the recording) of a run folder, from its log."""
        log = run_dir / "bus.lcmlog"
        if not log.exists():
            raise RunRefused(f"{run_dir}: holds no bus.lcmlog: nothing to finish from")
        self.finish_dir = run_dir
        started = run_dir / "run.json" if (run_dir / "run.json").exists() else run_dir / "scenario.resolved.yaml"
        wall_time = max(log.stat().st_mtime - started.stat().st_mtime, 0.0)  # about: start to the log's last write
        metrics = self._finish(run_dir, "failed", "", wall_time, plot)
        return RunResult(run_dir, metrics["status"], metrics["reason"], metrics)

    def _log_outcome(self, m: dict) -> tuple[str, str]:
        """auvsim finish: how the run ended, as far as its log tells. Normally: a final tick at
        duration_s (or the mission ended); otherwise it did not end normally (the launcher died)."""
        try:
            from auvbus.eventlog import read_log
            clocks = read_log(self.finish_dir / "bus.lcmlog", ["SIM_CLOCK"], self.o.channel_prefix,
                              run_id=self.run_id or None).get("SIM_CLOCK", [])
        except Exception:  # noqa: BLE001
            clocks = []
        final = next((c for c in reversed(clocks) if c.final_tick), None)
        sim_time = m.get("sim_time_s", 0.0)
        note = "finished from its log by `auvsim finish`"
        if self.done_file is not None and self.mission_end is not None:
            status, reason = self._mission_outcome()
            return status, f"{reason} ({note})"
        if final is not None and final.utime >= round(self.s.duration_s * 1e6) - round(
                0.5 * self.s.clock.control_period_s * 1e6):
            return "ok", f"completed ({note}; the processes' exit statuses are not known)"
        if final is not None:
            return "failed", (f"the run did not end normally: its final tick came at t = {final.utime * 1e-6:g} s, "
                              f"before duration_s = {self.s.duration_s:g} s ({note})")
        return "failed", (f"the run did not end normally: its log has no final tick and ends at t = {sim_time:g} s "
                          f"of {self.s.duration_s:g} s (the launcher was killed, or the machine stopped?) ({note})")

    def _wall_limit_text(self) -> str:
        return f"wall-time limit of {self.o.wall_timeout_s:g} s reached (--wall-timeout-s)"

    def _on_alarm(self, _sig, _frm) -> None:
        """SIGALRM at the wall-time limit in the wrap-up: it interrupts the metrics being computed
        (metrics.json is then written without them) and skips the plot and the recording."""
        if self.wrap_up == "done":
            return
        if self.wrap_up == "metrics" and self.computing:
            raise _WallTimeout()
        if self.skip_signal is None:
            self.skip_signal = "wall-time limit"
        if self.wrap_up == "extras":
            raise _SkipRest(self.skip_signal)

    def _mission_json(self) -> dict:
        """mission.json: what the planner (mission_planner.config) and the metrics read."""
        return mission_json(self.r)

    def _judge(self, metrics: dict) -> tuple[str, str]:
        """Planner timing into metrics; an ok run that misses the scenario's success criteria fails."""
        if self.mission_end is not None and isinstance(metrics.get("mission"), dict):
            for key in ("max_step_ms", "max_planning_step_ms"):
                if key in self.mission_end:
                    metrics["mission"][f"planner_{key}"] = self.mission_end[key]
        period_s = self.s.clock.control_period_s
        ended = metrics.get("sim_time_s", 0.0)
        if self.s.processes.plant == "external" and self.last_clock is not None and self.last_clock.final_tick:
            ended = self.last_clock.utime * 1e-6  # its final tick, as heard on the bus
        if (metrics["status"] == "ok" and self.done_file is None and not self.finishing
                and ended < self.s.duration_s - 0.5 * period_s):
            # A plant runs to duration_s (its final tick at utime = duration_s) unless a mission
            # ends the run: ours, and an external one too.
            metrics["status"] = "failed"
            if self.s.processes.plant == "internal":
                metrics["reason"] = (f"the plant ended at t = {ended:g} s, before duration_s "
                                     f"= {self.s.duration_s:g} s (see logs/plant.log)")
            else:
                metrics["reason"] = (f"the external plant ended at t = {ended:g} s, before the expected end at "
                                     f"duration_s = {self.s.duration_s:g} s (its final tick must be at utime = "
                                     f"duration_s; README: External roles)")
        if self.s.success is not None:
            checked = success_criteria(self.s.success)
            if metrics["status"] != "ok":
                metrics["success"] = {"checked": [], "unmet": [], "criteria": checked,
                                      "not_checked": "the run failed before its success criteria could count"}
                return metrics["status"], metrics["reason"]
            from auvsim.mission_metrics import unmet_criteria
            unmet = unmet_criteria(metrics, self.s.success)
            metrics["success"] = {"checked": checked, "unmet": unmet, "met": not unmet}
            if unmet:
                metrics["status"] = "failed"
                metrics["reason"] = "success criteria not met: " + "; ".join(unmet)
        return metrics["status"], metrics["reason"]

    def _finish(self, run_dir: Path, status: str, reason: str, wall_time: float,
                plot: bool = True) -> dict:
        """The wrap-up after the run: metrics.json, then the summary plot, then the recording
        from the log; a signal skips what is left after metrics.json (see _on_signal), and so
        does the wall-time limit, which also cuts the metrics short (metrics.json is then written
        with the run's outcome, marked wall_timeout, and `auvsim finish` can compute the rest)."""
        timer = threading.current_thread() is threading.main_thread() and math.isfinite(self.deadline)
        if timer:
            old_alarm = signal.signal(signal.SIGALRM, self._on_alarm)
            signal.setitimer(signal.ITIMER_REAL, max(self.deadline - time.monotonic(), 1e-3))
        try:
            return self._wrap_up(run_dir, status, reason, wall_time, plot)
        finally:
            if timer:
                signal.setitimer(signal.ITIMER_REAL, 0.0)
                signal.signal(signal.SIGALRM, old_alarm)

    def _wrap_up(self, run_dir: Path, status: str, reason: str, wall_time: float, plot: bool) -> dict:
        log = run_dir / "bus.lcmlog"
        rrd = run_dir / "recording.rrd"
        build_rrd = log.exists() and self.o.recorder != "none" and not rrd.exists()
        plot = plot and log.exists()
        if not self.o.quiet:
            extras = (["plot"] if plot else []) + (["recording"] if build_rrd else [])
            print(f"auvsim: {'finishing the run folder' if self.finishing else 'the run has ended'}; writing metrics"
                  + (f", {' and '.join(extras)} (Ctrl-C skips the {' and '.join(extras)})" if extras else ""),
                  file=sys.stderr, flush=True)
        m: dict = {}
        timed_out = False
        if log.exists():
            try:
                hull = self.r.vehicle.hull
                self.computing = True
                if time.monotonic() >= self.deadline:
                    raise _WallTimeout()
                m = compute_metrics(log, self.o.channel_prefix,
                                    mission=self._mission_json() if self.s.mission is not None else None,
                                    mission_outcome=self.mission_end,
                                    seabed={"depth_m": self.s.environment.seabed_depth_m,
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
            plant = next((p for p in self.procs if p.name == "plant"), None)
            t_sim = _last_progress(plant.log_path) if plant is not None else None
            if t_sim is not None:
                m["sim_time_s"] = t_sim
        sim_time = m.get("sim_time_s", 0.0)
        metrics = {
            "status": status,
            "reason": reason or ("completed" if status == "ok" else ""),
            "scenario": self.s.name,
            "scenario_file": str(self.r.path),
            "seed": self.s.seed,
            "sim_time_s": sim_time,
            "wall_time_s": wall_time,
            "realtime_factor": sim_time / wall_time if wall_time > 0 else 0.0,
            "processes": {p.name: {"exit_status": p.exit_status, "pid": p.popen.pid if p.popen else None}
                          for p in self.procs},
            "cpus": sorted(self.cpus) if self.cpus else "any",  # where the run's processes ran
            "lockstep_participants": self.lockstep_participants,  # the SIM_ACK names the plant waited for
            "bus": self.bus_info,  # the URL and how the run's bus was isolated
            "run_id": self.run_id,  # the nonce every message of the run carries (run.json has it too)
            **{k: v for k, v in m.items() if k != "sim_time_s"},
        }
        if self.finishing:
            metrics["finished_by"] = "auvsim finish"  # from the folder, after the launcher had gone
        if timed_out:
            metrics["wall_timeout"] = {"limit_s": self.o.wall_timeout_s, "reached_in": "metrics",
                                       "note": "metrics not computed from the log: run `auvsim finish RUN_DIR`"}
            if metrics["status"] == "ok":  # a run whose metrics were not computed cannot be judged
                metrics["status"] = "failed"
                metrics["reason"] = (f"{self._wall_limit_text()} while the metrics were computed (the run itself "
                                     f"had ended: {metrics['reason']})")
            if not self.o.quiet:
                print(f"auvsim: {self._wall_limit_text()} while computing the metrics: metrics.json holds the run's "
                      f"outcome only; `auvsim finish {run_dir}` computes the rest", file=sys.stderr)
        timing = run_dir / "timing.json"
        if timing.exists():
            try:
                metrics["clock_timing"] = json.loads(timing.read_text())
            except ValueError:
                pass
        status, reason = (metrics["status"], metrics["reason"]) if timed_out else self._judge(metrics)
        tmp = run_dir / "metrics.json.tmp"
        tmp.write_text(json.dumps(metrics, indent=2))
        tmp.replace(run_dir / "metrics.json")  # whole or not at all
        pending = (["summary plot"] if plot else []) + (["recording"] if build_rrd else [])
        try:
            self.wrap_up = "extras"
            if self.skip_signal is not None or timed_out:
                raise _SkipRest(self.skip_signal or "wall-time limit")
            if plot:
                from auvsim.plots import summary_plot  # matplotlib takes about 0.37 s to import: only for a plot
                try:
                    title = f"{self.s.name}: {self.s.description}" if self.s.description else self.s.name
                    summary_plot(log, run_dir / "summary.png", title, self.o.channel_prefix)
                except Exception as e:  # noqa: BLE001
                    print(f"auvsim: summary plot failed: {e}", file=sys.stderr)
                pending.remove("summary plot")
            if build_rrd:
                # Recording after the run (or the live recorder did not get to write one): same layout.
                from viz.replay import ReplayInputError, build_recording
                try:
                    build_recording(run_dir, rrd, channel_prefix=self.o.channel_prefix)
                except ReplayInputError as e:
                    if e.exit_code == 1:  # the run ended before the plant published anything
                        print("auvsim: no recording: the log holds none of the recorded channels (the run ended "
                              "before the plant published)", file=sys.stderr)
                    else:
                        print(f"auvsim: building the recording from the log failed: {e}", file=sys.stderr)
                except Exception as e:  # noqa: BLE001
                    print(f"auvsim: building the recording from the log failed: {e}", file=sys.stderr)
                pending.remove("recording")
        except _SkipRest as e:
            self.wrap_up = "done"  # no further signal interrupts the clean-up below
            self.skip_signal = self.skip_signal or str(e)
            for part, path in (("summary plot", run_dir / "summary.png"), ("recording", rrd)):
                if part in pending:
                    path.unlink(missing_ok=True)  # a partial file is no file
            if pending:
                print(f"auvsim: {self.skip_signal}: skipped the {' and '.join(pending)}; metrics.json is "
                      + ("written (the run's outcome, no metrics from the log)" if timed_out else "complete"),
                      file=sys.stderr)
                metrics["skipped"] = {"parts": pending, "by": self.skip_signal}  # said in metrics.json too
                if self.skip_signal == "wall-time limit" and "wall_timeout" not in metrics:
                    metrics["wall_timeout"] = {"limit_s": self.o.wall_timeout_s, "reached_in": "extras"}
                tmp.write_text(json.dumps(metrics, indent=2))
                tmp.replace(run_dir / "metrics.json")
        finally:
            self.wrap_up = "done"
        if not self.o.quiet:
            self._progress(sim_time, wall_time, final=True)
            e = metrics.get("energy_J", {}).get("total", 0.0)
            print(f"auvsim: {status}{': ' + reason if reason else ''}\n"
                  f"  simulated {sim_time:.1f} s in {wall_time:.1f} s wall ({metrics['realtime_factor']:.0f}x real time), "
                  f"thruster energy {e:.1f} J\n"
                  f"  run folder: {run_dir}" + (f"\n  log: {log}" if log.exists() else "")
                  + f"\n  metrics: {run_dir / 'metrics.json'}"
                  + (f"\n  plot: {run_dir / 'summary.png'}" if (run_dir / "summary.png").exists() else "")
                  + (f"\n  recording: {rrd} (open with: .venv/bin/rerun {rrd})" if rrd.exists() else ""),
                  file=sys.stderr)
        return metrics
