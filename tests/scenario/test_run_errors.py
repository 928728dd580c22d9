"""How a run reports what went wrong: signals to the launcher during the run and its wrap-up, a
participant that hangs or is killed, options that cannot work (refused before anything starts),
a headless --spawn-viewer, and `auvsim replay` on input it cannot use."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import threading
from pathlib import Path

import lcm
import pytest
import yaml

from conftest import RUN_TIMEOUT_S, ScenarioRunner, auvsim_command, process_left, scenario, wait_for

SWAY_PAIR = {"sway_fore": 0.5, "sway_aft": 0.5}


class Launched:
    """An `auvsim run` subprocess whose stderr is collected line by line as it comes."""

    def __init__(self, argv: list[str], env: dict | None = None) -> None:
        self.proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                                     text=True, env=env)
        self.lines: list[str] = []
        self.out = ""
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stderr:
            self.lines.append(line)

    @property
    def stderr(self) -> str:
        return "".join(self.lines)

    def saw(self, text: str) -> bool:
        return any(text in line for line in list(self.lines))

    def finish(self, timeout_s: float = RUN_TIMEOUT_S) -> int:
        # Not communicate(): it would read stderr too, and take lines from under the reader.
        try:
            self.proc.wait(timeout=timeout_s)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
        self.out = self.proc.stdout.read()  # a line or two: the pipe never filled
        self._reader.join(10.0)
        return self.proc.returncode

    def run_dir(self) -> Path:
        return Path(self.out.strip().splitlines()[-1])


def run_argv(runner: ScenarioRunner, spec: dict, *extra: str, quiet: bool = True) -> list[str]:
    argv = runner.argv(runner.write(spec)) + list(extra)
    return argv if quiet else [a for a in argv if a != "--quiet"]


def child_pid(parent: int, module: str) -> int | None:
    """The pid of the child of `parent` running `python -m module`, if it runs yet."""
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            if int(stat.read_text().rsplit(")", 1)[1].split()[1]) != parent:
                continue
            argv = (stat.parent / "cmdline").read_bytes().split(b"\0")
        except (OSError, IndexError, ValueError):
            continue
        if len(argv) > 2 and argv[1] == b"-m" and argv[2] == module.encode():
            return int(stat.parent.name)
    return None


def plant_progress(runner: ScenarioRunner) -> bool:
    return any("plant: progress t = " in p.read_text(errors="replace") for p in runner.runs_dir.glob("*/logs/plant.log"))


def running_open_loop(runner: ScenarioRunner, run: Launched) -> int:
    """The pid of a run's open_loop process, once the plant is under way."""
    wait_for(lambda: plant_progress(runner), 60.0, "the plant's progress line", run.proc)
    return wait_for(lambda: child_pid(run.proc.pid, "open_loop"), 30.0, "the open_loop process", run.proc)


# ----------------------------------------------------------------------------- signals

def test_ctrl_c_twice_in_the_wrap_up_skips_plot_and_recording_and_keeps_metrics_json(runner):
    """Once the plant has ended the launcher says it is writing metrics, plot and recording. A
    SIGINT then skips what is not written yet but metrics.json (deferred until it is written when
    it comes during the metrics); a second signal (SIGTERM) changes nothing. No traceback, metrics.json
    whole, exit status that of the run (ok: 0). The launcher is held (SIGSTOP) while the test
    looks at what the wrap-up has written and signals it, so what the SIGINT finds is known."""
    spec = scenario("wrapup", 120.0, commands={**SWAY_PAIR, "stern": 0.3}, control_period_s=0.01)
    run = Launched(run_argv(runner, spec, quiet=False))
    try:
        wait_for(lambda: run.saw("writing metrics"), RUN_TIMEOUT_S, "the wrap-up message", run.proc)
        os.kill(run.proc.pid, signal.SIGSTOP)
        folder = next(runner.runs_dir.glob("wrapup-*"))
        written = {name: (folder / name).exists() for name in ("metrics.json", "summary.png", "recording.rrd")}
        # Both pending until it runs on (two SIGINTs would merge into one); Linux delivers the
        # lower-numbered SIGINT first, so SIGTERM is the second signal of the wrap-up.
        os.kill(run.proc.pid, signal.SIGINT)
        os.kill(run.proc.pid, signal.SIGTERM)
        os.kill(run.proc.pid, signal.SIGCONT)
    finally:
        if run.proc.poll() is None:
            os.kill(run.proc.pid, signal.SIGCONT)  # never leave it stopped
        rc = run.finish()
    err = run.stderr
    assert not written["recording.rrd"], "the wrap-up was over before the test could signal it"
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert rc == 0, err
    assert "(Ctrl-C skips the plot and recording)" in err
    if not written["metrics.json"]:
        assert "SIGINT: writing metrics.json first, then skipping the plot and the recording" in err, err
    assert re.search(r"SIGINT: skipped the (summary plot and )?recording; metrics.json is complete", err), err
    assert "SIGTERM" not in err  # the second signal changed nothing
    run_dir = run.run_dir()
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["status"] == "ok" and metrics["sim_time_s"] == pytest.approx(120.0)
    assert "tracking" in metrics or "energy_J" in metrics
    assert metrics["skipped"]["by"] == "SIGINT" and "recording" in metrics["skipped"]["parts"]
    assert not (run_dir / "recording.rrd").exists()
    assert (run_dir / "summary.png").exists() == written["summary.png"]  # a plot begun is not finished
    assert not (run_dir / "metrics.json.tmp").exists()


@pytest.mark.parametrize("sig, reason", [(signal.SIGTERM, "interrupted by SIGTERM (the launcher was asked to stop)"),
                                         (signal.SIGHUP, "interrupted by SIGHUP (the terminal or session closed)")])
def test_sigterm_or_sighup_to_the_launcher_is_named_in_the_reason(runner, sig, reason):
    """A SIGHUP (the terminal closed) stops the run as SIGTERM does: metrics.json says which."""
    spec = scenario("sigterm", 1800.0, commands=SWAY_PAIR, control_period_s=0.01)
    run = Launched(run_argv(runner, spec))
    try:
        wait_for(lambda: plant_progress(runner), 60.0, "the plant's progress line", run.proc)
        run.proc.send_signal(sig)
    finally:
        rc = run.finish(60.0)
    assert rc == 1
    metrics = json.loads((run.run_dir() / "metrics.json").read_text())
    assert metrics["status"] == "failed"
    assert metrics["reason"] == reason


# ----------------------------------------------------------------------------- participants

def test_a_participant_that_hangs_is_named_not_the_plant(runner):
    """kill -STOP of the commander: the plant gives up after clock.ack_timeout_s and exits 3; the
    reason names the participant and the tick from the plant's log."""
    spec = scenario("hang", 1800.0, commands=SWAY_PAIR, control_period_s=0.01)
    spec["clock"]["ack_timeout_s"] = 2.0
    run = Launched(run_argv(runner, spec))
    pid = None
    try:
        pid = running_open_loop(runner, run)
        os.kill(pid, signal.SIGSTOP)
    finally:
        rc = run.finish(60.0)
        if pid is not None and process_left(pid, "open_loop"):
            os.kill(pid, signal.SIGCONT)
            os.kill(pid, signal.SIGKILL)
    assert rc == 1
    reason = json.loads((run.run_dir() / "metrics.json").read_text())["reason"]
    assert re.fullmatch(r"open_loop did not answer tick \d+ within 2 s: the plant stopped the run \(exit 3\)",
                        reason), reason


def test_a_participant_killed_by_a_signal_is_named_with_the_signal(runner):
    spec = scenario("killed", 1800.0, commands=SWAY_PAIR, control_period_s=0.01)
    run = Launched(run_argv(runner, spec, quiet=False))
    try:
        os.kill(running_open_loop(runner, run), signal.SIGKILL)
    finally:
        rc = run.finish(60.0)
    assert rc == 1
    metrics = json.loads((run.run_dir() / "metrics.json").read_text())
    assert metrics["reason"] == "open_loop was killed by SIGKILL", metrics["reason"]
    assert "status -9" not in run.stderr


def test_the_failure_report_says_when_a_log_is_empty(tmp_path):
    from auvsim.launcher import Proc, failure_report

    empty, full = tmp_path / "a.log", tmp_path / "b.log"
    empty.write_text("")
    full.write_text("one\ntwo\n")
    text = failure_report("autopilot was killed by SIGKILL", [Proc("autopilot", [], empty), Proc("plant", [], full)])
    assert f"autopilot: {empty} (its log is empty)" in text
    assert f"--- last lines of {empty}" not in text
    assert f"--- last lines of {full} ---\none\ntwo\n---" in text


def test_the_plant_ack_timeout_line_is_parsed():
    from auvsim.launcher import plant_exit_reason

    log = ("plant: progress t = 44.0 s\n"
           "plant: lockstep participant(s) autopilot, mission_planner did not answer tick 4473 within 10.000000 s\n")
    assert plant_exit_reason(3, log) == (
        "autopilot, mission_planner did not answer tick 4473 within 10 s: the plant stopped the run (exit 3)",
        ["autopilot", "mission_planner"])
    assert plant_exit_reason(3, "garbled")[0].startswith("a lockstep participant did not answer")
    assert plant_exit_reason(2, "") == ("plant exited with status 2", [])
    assert plant_exit_reason(-11, "") == ("plant was killed by SIGSEGV", [])
    # The plant's last line when MuJoCo found a bad state (plant_mujoco/src/hull/hull_sim.cpp, HullSim::step)
    unstable = ("plant: progress t = 0.005 s\n"
                "plant_mujoco: MuJoCo warning: Nan, Inf or huge value in QVEL at DOF 2. The simulation is unstable. "
                "Time = 0.0050.\n"
                "plant: the simulation became unstable at t = 0.005 s (MuJoCo: Nan, Inf or huge value in QVEL at DOF "
                "2, the hull's down velocity); MuJoCo reset the state, so the plant stopped: look for ...\n")
    assert plant_exit_reason(5, unstable) == (
        "the plant's simulation became unstable at t = 0.005 s (MuJoCo: Nan, Inf or huge value in QVEL at DOF 2, "
        "the hull's down velocity): the plant stopped (exit 5; see logs/plant.log)", [])
    assert plant_exit_reason(5, "garbled") == (
        "the plant's simulation became unstable: the plant stopped (exit 5; its log does not say where; see "
        "logs/plant.log)", [])


# ----------------------------------------------------------------------------- refused before the start

def test_an_external_role_without_lcm_url_is_refused_before_anything_starts(runner):
    spec = scenario("external_commander", 5.0)
    spec["processes"] = {"commander": "external"}
    p = subprocess.run(runner.argv(runner.write(spec)), capture_output=True, text=True, timeout=60,
                       stdin=subprocess.DEVNULL)
    assert p.returncode == 2, p.stderr
    assert "processes.commander: external" in p.stderr and "--lcm-url" in p.stderr
    assert "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304" in p.stderr
    assert "nothing was started" in p.stderr and "Traceback" not in p.stderr
    assert not runner.runs_dir.exists()


def test_runs_dir_that_is_a_file_is_refused(runner, tmp_path):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("x")
    path = runner.write(scenario("runs_dir_file", 1.0, commands=SWAY_PAIR))
    for runs_dir in (blocker, blocker / "below"):
        p = subprocess.run([*auvsim_command(), "run", str(path), "--runs-dir", str(runs_dir), "--quiet"],
                           capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
        assert p.returncode == 2, p.stderr
        assert "is a file, not a folder" in p.stderr and "Traceback" not in p.stderr, p.stderr
        assert "nothing was started" in p.stderr
    assert blocker.read_text() == "x"


# ----------------------------------------------------------------------------- viewer

def test_spawn_viewer_without_a_display_warns_and_records(runner):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    spec = scenario("headless_viewer", 1.0, commands=SWAY_PAIR)
    p = subprocess.run(run_argv(runner, spec, "--spawn-viewer"), capture_output=True, text=True,
                       timeout=RUN_TIMEOUT_S, stdin=subprocess.DEVNULL, env=env)
    assert p.returncode == 0, p.stderr
    run_dir = Path(p.stdout.strip().splitlines()[-1])
    assert "neither DISPLAY nor WAYLAND_DISPLAY is set, so no viewer can open here" in p.stderr
    assert f"live recorder, which writes {run_dir / 'recording.rrd'}" in p.stderr
    assert (run_dir / "recording.rrd").stat().st_size > 0
    assert json.loads((run_dir / "metrics.json").read_text())["processes"]["recorder"]["exit_status"] == 0


# ----------------------------------------------------------------------------- replay

def _replay(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([*auvsim_command(), "replay", *argv], capture_output=True, text=True, timeout=120,
                          stdin=subprocess.DEVNULL)


@pytest.fixture(scope="module")
def short_log(tmp_path_factory) -> Path:
    runner = ScenarioRunner(tmp_path_factory.mktemp("replay"))
    return runner.run(scenario("replay_src", 1.0, commands=SWAY_PAIR)).log_path


def test_replay_of_a_prefixed_log_without_the_prefix_fails_and_names_it(short_log, tmp_path):
    prefixed = tmp_path / "prefixed.lcmlog"
    out = lcm.EventLog(str(prefixed), "w", overwrite=True)
    for event in lcm.EventLog(str(short_log), "r"):
        out.write_event(event.timestamp, "TEST_" + event.channel, event.data)
    out.close()
    rrd = tmp_path / "x.rrd"
    p = _replay(str(prefixed), "--out", str(rrd))
    assert p.returncode == 1, p.stderr
    assert str(prefixed) in p.stderr and "TEST_AUV_STATE" in p.stderr and "--channel-prefix TEST_" in p.stderr
    assert not rrd.exists()
    p = _replay(str(prefixed), "--out", str(rrd), "--channel-prefix", "TEST_")
    assert p.returncode == 0, p.stderr
    assert rrd.stat().st_size > 0


def test_replay_of_a_file_that_is_not_an_lcm_log_fails(tmp_path):
    text = tmp_path / "scenario.yaml"
    text.write_text(yaml.safe_dump(scenario("not_a_log", 1.0)))
    rrd = tmp_path / "x.rrd"
    p = _replay(str(text), "--out", str(rrd))
    assert p.returncode == 2, p.stderr
    assert str(text) in p.stderr and "not an LCM event log" in p.stderr
    assert not rrd.exists()


# ----------------------------------------------------------------------------- success criteria

def test_metrics_record_which_success_criteria_were_checked(tmp_path):
    from auvsim.launcher import Launcher, RunOptions
    from auvsim.schema import load_scenario

    spec = scenario("criteria", 1.0, commands=SWAY_PAIR)
    spec["success"] = {"tracking_rms_max": {"surge_m": 0.5, "yaw_deg": 2.0}}
    path = tmp_path / "criteria.yaml"
    path.write_text(yaml.safe_dump(spec))
    launcher = Launcher(load_scenario(path), RunOptions(runs_dir=tmp_path / "runs"))
    criteria = ["tracking_rms_max.surge_m: <= 0.5", "tracking_rms_max.yaw_deg: <= 2"]

    ok = {"status": "ok", "reason": "", "sim_time_s": 1.0, "tracking": {"surge": {"rms": 0.1}, "yaw": {"rms": 0.01}}}
    assert launcher.wrap.judge(ok) == ("ok", "")
    assert ok["success"] == {"checked": criteria, "unmet": [], "met": True}

    bad = {"status": "ok", "reason": "", "sim_time_s": 1.0, "tracking": {"surge": {"rms": 0.9}, "yaw": {"rms": 0.01}}}
    assert launcher.wrap.judge(bad)[0] == "failed"
    assert bad["success"]["checked"] == criteria and len(bad["success"]["unmet"]) == 1
    assert bad["success"]["met"] is False

    failed = {"status": "failed", "reason": "plant exited with status 4"}
    launcher.wrap.judge(failed)
    assert failed["success"]["checked"] == [] and "not_checked" in failed["success"]

    # Our plant runs to duration_s (1 s here) unless a mission ends the run: short of it, the run failed.
    short = {"status": "ok", "reason": "", "sim_time_s": 0.5, "tracking": {"surge": {"rms": 0.1}}}
    assert launcher.wrap.judge(short) == ("failed", "the plant ended at t = 0.5 s, before duration_s = 1 s "
                                                "(see logs/plant.log)")


def test_a_diverged_simulation_fails_the_run_and_says_why(runner):
    """A thrust of 1e300 N (beyond MuJoCo's 1e10 limit on accelerations; validation sets no upper
    bound on a thruster's curve): MuJoCo resets its state in the first step; the plant stops
    there, exit 5, and the run fails with the plant's words: which warning, when, which DOF (the
    fore sway thruster pushes along body y, the hull level at heading 0: world east, qvel[1])."""
    spec = scenario("diverges", 2.0, commands={"sway_fore": 1.0})
    spec["vehicle"]["overrides"]["thruster_models"]["seabotix_btd150"].update(
        forward_max_n=1e300, backward_max_n=1e300, rated_thrust_n=1e300)
    run = runner.run_file(runner.write(spec))
    assert run.returncode == 1 and run.run_dir is not None, run.stderr
    assert run.metrics["status"] == "failed"
    assert run.metrics["reason"] == ("the plant's simulation became unstable at t = 0 s (MuJoCo: Nan, Inf or huge "
                                     "value in QACC at DOF 1, the hull's east velocity): the plant stopped (exit 5; "
                                     "see logs/plant.log)"), run.metrics["reason"]
    log = (run.run_dir / "logs" / "plant.log").read_text().splitlines()
    assert log[-1].startswith("plant: the simulation became unstable at t = 0 s (MuJoCo: "), log[-3:]
    assert not any("progress" in line or "done at" in line for line in log), log  # no step after the reset


def test_a_sweep_that_cannot_run_every_variant_runs_none(runner, tmp_path):
    """`auvsim sweep` checks every variant as the launcher will (an external role without --lcm-url,
    a runs folder that is a file) before it makes its folder: exit 2, nothing run or written."""
    spec = scenario("sweep_refused", 1.0, autopilot={"dofs": {"sway": {"kp": 20.0}}},
                    references=[{"t_s": 0.0, "mode": "hold_pose", "pose_ned_m": [0.0, 0.5, 5.0]}])
    spec["processes"] = {"commander": "autopilot", "references": "scripted_references"}
    path = runner.write(spec)
    sweep = [*auvsim_command(), "sweep", str(path)]
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    p = subprocess.run([*sweep, "--set", "seed=1,2", "--runs-dir", str(a_file)], capture_output=True, text=True,
                       timeout=120, stdin=subprocess.DEVNULL)
    assert p.returncode == 2 and "is a file, not a folder" in p.stderr and "nothing was started" in p.stderr
    runs = tmp_path / "sweep_runs"
    p = subprocess.run([*sweep, "--set", "processes.commander=autopilot,external", "--runs-dir", str(runs)],
                       capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
    assert p.returncode == 2, p.stderr
    assert "(with --set processes.commander=external)" in p.stderr and "without --lcm-url" in p.stderr
    assert not runs.exists()  # not even the first variant ran


def test_ctrl_c_in_a_sweep_stops_the_sweep_and_keeps_the_table_of_what_ran(runner, tmp_path):
    """SIGINT while a sweep's first run goes: that run ends interrupted, no other run starts, and
    sweep.csv holds the one row; exit 1."""
    spec = scenario("sweep_ctrl_c", 1800.0, commands=SWAY_PAIR, control_period_s=0.01)
    runs = tmp_path / "sweep_runs"
    argv = [*auvsim_command(), "sweep", str(runner.write(spec)), "--set", "seed=1,2,3", "--runs-dir", str(runs),
            "-j", "1"]  # one run at a time: the first is the only one going when SIGINT comes
    run = Launched(argv)
    try:
        wait_for(lambda: any("plant: progress t = " in p.read_text(errors="replace")
                             for p in runs.glob("*/*/logs/plant.log")), 60.0, "the first run's progress", run.proc)
        run.proc.send_signal(signal.SIGINT)
    finally:
        rc = run.finish(60.0)
    assert rc == 1, run.stderr
    assert "stopped after 1 of 3 runs" in run.stderr
    (table,) = runs.glob("*/sweep.csv")
    lines = table.read_text().splitlines()
    assert len(lines) == 2 and "interrupted by the user (SIGINT)" in lines[1]
    assert len([d for d in table.parent.iterdir() if d.is_dir()]) == 1  # no second run folder
