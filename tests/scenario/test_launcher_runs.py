"""The launcher's watch over a run: the run id it makes and announces (AUVSIM_RUN), and a plant
of ours that stops running is named."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from auvsim import launcher
from conftest import RUN_TIMEOUT_S, scenario, wait_for


def test_each_run_has_its_own_announced_run_id(runner):
    """A random nonzero 63-bit id per run, in metrics.json and run.json, announced on AUVSIM_RUN
    (in the log from its start) with what a plant of one's own needs: duration, control period,
    mode, and the SIM_ACK names the plant waits for."""
    spec = scenario("run_id", 1.0, commands={"stern": 0.2})
    a, b = runner.run(spec), runner.run(spec)
    ids = []
    for run in (a, b):
        run_id = run.metrics["run_id"]
        assert 0 < run_id < 2**63
        assert json.loads((run.run_dir / "run.json").read_text())["run_id"] == run_id
        infos = run.log["AUVSIM_RUN"]
        assert infos, "no AUVSIM_RUN in the log"
        for info in infos:
            assert info.run_id == run_id
            assert info.scenario == "run_id.yaml"
            assert info.duration_us == 1_000_000 and info.control_period_us == 50_000
            assert info.mode == 0  # run_info_t.MODE_LOCKSTEP
            assert list(info.participants) == run.metrics["lockstep_participants"] == ["logger", "open_loop"]
        ids.append(run_id)
    assert ids[0] != ids[1]


def test_run_ids_are_nonzero_63_bit_and_differ():
    ids = {launcher.new_run_id() for _ in range(1000)}
    assert len(ids) == 1000 and all(0 < i < 2**63 for i in ids)
    # 63 random bits: the top one is set in about half of them (binomial, 1000 draws: 500 +- 16;
    # outside 400..600 is a > 6 sigma event)
    assert 400 < sum(i >> 62 for i in ids) < 600


def _plant_pid(run_dir: Path) -> int:
    """The pid of the plant_mujoco that writes into run_dir (its argv names the folder)."""
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmd = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if cmd and cmd[0].endswith(b"plant_mujoco") and str(run_dir).encode() in b" ".join(cmd):
            return int(entry.name)
    return 0


def test_a_stopped_plant_is_named_before_a_participant_blames_itself(runner):
    """kill -STOP of our plant mid-run: the launcher names the plant (no progress, stopped) once
    its log has been silent for launcher.PLANT_STALL_S, well before a participant gives up for
    want of SIM_CLOCK (launcher.PARTICIPANT_PLANT_SILENCE_S) and the run would blame that one.
    The children got the run id in AUVSIM_RUN_ID."""
    assert launcher.PLANT_STALL_S < launcher.PARTICIPANT_PLANT_SILENCE_S - 10.0
    spec = scenario("stopped_plant", 3600.0, commands={"stern": 0.2})
    proc = subprocess.Popen(runner.argv(runner.write(spec)), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, text=True)
    pid = 0
    try:
        log = wait_for(lambda: next((p for p in runner.runs_dir.glob("*/logs/plant.log")
                                     if "plant: progress t = " in p.read_text(errors="replace")), None),
                       60.0, "the plant's progress line", proc)
        run_dir = log.parent.parent
        pid = _plant_pid(run_dir)
        assert pid, "no plant process found"
        env = dict(e.split("=", 1) for e in Path(f"/proc/{pid}/environ").read_text().split("\0") if "=" in e)
        os.kill(pid, signal.SIGSTOP)
        stopped = time.monotonic()
        out, err = proc.communicate(timeout=launcher.PARTICIPANT_PLANT_SILENCE_S + 30.0)
        took = time.monotonic() - stopped
    finally:
        if pid:
            try:
                os.kill(pid, signal.SIGCONT)
            except ProcessLookupError:
                pass
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 1, err
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["reason"].startswith("the plant made no progress"), metrics["reason"]
    assert "stopped" in metrics["reason"] and "SIGSTOP" in metrics["reason"]
    # Named after the stall limit (it cannot be sooner), and before any participant's own timeout.
    assert launcher.PLANT_STALL_S <= took < launcher.PARTICIPANT_PLANT_SILENCE_S, took
    assert all(p["exit_status"] in (0, -signal.SIGTERM, -signal.SIGKILL) or name == "plant"
               for name, p in metrics["processes"].items()), metrics["processes"]
    assert env.get("AUVSIM_RUN_ID") == str(metrics["run_id"])


def _launcher(tmp_path: Path, **processes) -> "launcher.Launcher":
    import yaml

    from auvsim.schema import load_scenario
    spec = scenario("listening", 1.0, commands={"stern": 0.2})
    spec["processes"].update(processes)
    path = tmp_path / "listening.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return launcher.Launcher(load_scenario(path), launcher.RunOptions(runs_dir=tmp_path / "runs", quiet=True))


def _clock(run_id: int, utime: int, final: bool = False) -> bytes:
    from auv import sim_clock_t
    c = sim_clock_t()
    c.utime, c.seq, c.run_id, c.control_period_us, c.final_tick = utime, utime // 50_000, run_id, 50_000, final
    return c.encode()


def test_the_launcher_takes_only_its_own_runs_clock(tmp_path):
    """What the launcher hears of an external plant's SIM_CLOCK: a clock of another run id (a
    second run on the bus, a replayed log) neither counts as this run's last tick nor ends it."""
    la = _launcher(tmp_path, plant="external").handshakes
    la.on_clock("SIM_CLOCK", _clock(la.run.run_id, 1_000_000))
    la.on_clock("SIM_CLOCK", _clock(la.run.run_id ^ 1, 2_000_000, final=True))
    assert la.last_clock.utime == 1_000_000 and not la.last_clock.final_tick
    assert la.foreign_clocks == 1


def test_the_launcher_ignores_an_untagged_clock(tmp_path):
    la = _launcher(tmp_path, plant="external").handshakes
    la.on_clock("SIM_CLOCK", _clock(0, 2_000_000, final=True))
    assert la.last_clock is None and la.foreign_clocks == 1


def test_run_info_announces_the_run(tmp_path):
    la = _launcher(tmp_path)
    la.state.lockstep_participants = ["logger", "open_loop"]
    from auv import run_info_t
    info = run_info_t.decode(la.handshakes.run_info().encode())
    assert (info.run_id, info.scenario, info.duration_us, info.control_period_us, info.mode) == \
        (la.run_id, "listening.yaml", 1_000_000, 50_000, run_info_t.MODE_LOCKSTEP)
    assert list(info.participants) == ["logger", "open_loop"]


def test_no_plot_leaves_the_summary_plot_out_and_the_rest_in(runner):
    path = runner.write(scenario("no_plot", 1.0, commands={"stern": 0.2}))
    p = subprocess.run([*runner.argv(path), "--no-plot"], capture_output=True, text=True, timeout=RUN_TIMEOUT_S,
                       stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stderr
    run_dir = Path(p.stdout.strip().splitlines()[-1])
    assert (run_dir / "metrics.json").exists() and (run_dir / "recording.rrd").exists()
    assert not (run_dir / "summary.png").exists()


HOST_KEYS = ("wall_time_s", "realtime_factor", "processes", "run_id", "bus", "cpus", "clock_timing")


def test_a_resolved_scenario_runs_as_its_file_does_and_later_runs_find_their_bus_ready(tmp_path, monkeypatch):
    """auvsim.run_scenario with the scenario resolved beforehand (as a sweep's worker does) gives
    the metrics the file gives (lockstep is deterministic; what measures the host aside). From a
    process's second run on, the next run's namespace agent is started while a run goes: it is
    there, alive, once the second run has ended, and the third run's bus is private as ever."""
    import yaml

    import auvsim
    from auvsim.launcher import run as launcher_run
    from auvsim.schema import load_scenario
    path = tmp_path / "resolved.yaml"
    path.write_text(yaml.safe_dump(scenario("resolved", 1.0, commands={"stern": 0.2}), sort_keys=False))
    options = {"recorder": "none", "plots": False, "quiet": True}
    # This process's runs so far (other tests' in-process runs) are not this test's: it counts
    # from a process's first run, so it starts from a spare keeper that has seen none.
    monkeypatch.setattr(launcher_run, "_SPARE", launcher_run.SpareNamespace())
    first = auvsim.run_scenario(path, tmp_path / "runs", **options)
    assert launcher_run._SPARE._spare is None  # one run: no spare
    second = auvsim.run_scenario(load_scenario(path), tmp_path / "runs", **options)
    assert first.status == second.status == "ok", (first.reason, second.reason)
    same = {k: v for k, v in first.metrics.items() if k not in HOST_KEYS}
    assert same == {k: v for k, v in second.metrics.items() if k not in HOST_KEYS}
    spare = launcher_run._SPARE._spare
    assert spare is not None and spare.alive()
    third = auvsim.run_scenario(path, tmp_path / "runs", **options)
    assert third.status == "ok" and third.metrics["bus"]["isolation"].startswith("private")
    assert not spare.alive()  # the third run's own: it ended with that run
    assert launcher_run._SPARE._spare is not None and launcher_run._SPARE._spare is not spare  # the fourth's
    launcher_run._SPARE.close()
