"""auvsim.schema.estimate_run and the checks `auvsim run` makes with it (pure functions: no run)."""
from __future__ import annotations

from pathlib import Path

import pytest

from auv import thruster_command_t, thruster_state_t
from auvsim.schema import (CAP_LOG_BYTES, CAP_SIMULATED_S, _thruster_messages_bytes, estimate_run, load_scenario,
                           run_size_problem)

REPO = Path(__file__).resolve().parents[2]
LOG_EVENT_HEADER_B = 28  # LCM event log: sync word, event number, timestamp, channel and data lengths


@pytest.mark.parametrize("names", [["stern", "sway_fore", "sway_aft", "heave_fore", "heave_aft"], ["a"],
                                   ["tunnel_thruster_%d" % i for i in range(8)]])
def test_the_thruster_messages_take_what_their_encoding_takes(names):
    """The estimate's sizes of AUV_THRUSTER_STATE and AUV_THRUSTER_CMD are those of the real
    encoding (the generated LCM bindings) plus the log's event header and channel name."""
    n = len(names)
    state = thruster_state_t()
    state.num_thrusters, state.names = n, names
    state.command_applied = state.thrust = state.shaft_speed = state.power = state.energy = [0.0] * n
    command = thruster_command_t()
    command.num_thrusters, command.names, command.command = n, names, [0.0] * n
    expected = (LOG_EVENT_HEADER_B + len("AUV_THRUSTER_STATE") + len(state.encode()),
                LOG_EVENT_HEADER_B + len("AUV_THRUSTER_CMD") + len(command.encode()))
    assert _thruster_messages_bytes(names) == expected


def test_the_estimate_counts_the_ticks_and_what_each_process_adds():
    """open_loop_sway: 360 s at 0.1 s is 3601 ticks (t = 0 and the final tick at duration_s). A
    closed loop adds the autopilot's status to the same plant and commander messages, a mission
    the planner's status, references and acks; a live recorder one ack a tick."""
    open_loop = estimate_run(load_scenario(REPO / "scenarios" / "open_loop_sway.yaml"))
    assert open_loop.ticks == 3601 and open_loop.duration_s == 360.0 and open_loop.lockstep
    mission = load_scenario(REPO / "scenarios" / "poi_survey.yaml")
    assert estimate_run(mission).ticks == 48001
    per_tick = estimate_run(mission).log_bytes / 48001
    assert per_tick > open_loop.log_bytes / 3601  # same plant and thrusters, more processes
    assert estimate_run(mission, live_recorder=True).log_bytes / 48001 == pytest.approx(per_tick + 94, abs=1e-9)
    lo, hi = open_loop.wall_s
    assert 0 < lo < hi  # lockstep: a range, as fast as the processes answer


def test_a_realtime_run_takes_its_duration_over_the_factor(tmp_path):
    import yaml
    spec = yaml.safe_load((REPO / "scenarios" / "open_loop_sway.yaml").read_text())
    spec["vehicle"]["file"] = str(REPO / "vehicles" / "gavia_tested.yaml")
    spec["clock"].update(mode="realtime", realtime_factor=4.0)
    path = tmp_path / "rt.yaml"
    path.write_text(yaml.safe_dump(spec))
    e = estimate_run(load_scenario(path))
    assert e.wall_s == (90.0, 90.0) and not e.lockstep and not e.long


def test_the_cap_and_the_free_space(tmp_path):
    """Under the cap and with room: no problem. A day and a second simulated: refused without
    long_run. A log larger than the space free: refused with long_run too."""
    r = load_scenario(REPO / "scenarios" / "open_loop_sway.yaml")
    e = estimate_run(r)
    assert run_size_problem(r, e, 10**12, tmp_path, long_run=False) is None
    assert run_size_problem(r, e, int(e.log_bytes) - 1, tmp_path, long_run=True).startswith(
        f"{r.path}: field 'duration_s': 360 s makes a bus log of about 4.3 MB, more than the")
    long = e.model_copy(update={"duration_s": CAP_SIMULATED_S + 1.0})
    r_long = r.model_copy(update={"scenario": r.scenario.model_copy(update={"duration_s": CAP_SIMULATED_S + 1})})
    assert "without --long-run" in run_size_problem(r_long, long, 10**15, tmp_path, long_run=False)
    assert run_size_problem(r_long, long, 10**15, tmp_path, long_run=True) is None
    big = e.model_copy(update={"log_bytes": CAP_LOG_BYTES + 1.0})
    assert "without --long-run" in run_size_problem(r, big, 10**15, tmp_path, long_run=False)


@pytest.mark.parametrize("value", [0.004, 0.93, 7.1, 71.0, 710.0, 7100.0, 9.9e5, 3.7e8, 4.2e11, 8.6e13])
def test_estimates_read_without_exponents(value):
    """A person reads "710 MB" or "19 min", never "7.1e+02 MB"."""
    from auvsim.schema import _duration, _size
    for text in (_size(value), _duration(value)):
        assert "e+" not in text and "e-" not in text, text
