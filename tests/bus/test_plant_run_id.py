"""The run id and the start-up handshake, plant and bus logger side (docs/bus.md, "Run id"): a probe
plays the plant's only lockstep participant, or a plant towards the logger, on a private network
namespace (plant_run_id_probe.py)."""
from __future__ import annotations

import json
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import pytest
import yaml

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
RUN_ID = 1234
DURATION_S, PERIOD_S = 0.2, 0.01
FINAL_SEQ = round(DURATION_S / PERIOD_S)  # the final tick is at utime = duration_s


def probe(tmp_path: Path, mode: str) -> dict:
    scenario = tmp_path / "run_id.yaml"
    scenario.write_text(yaml.safe_dump({
        "name": "run_id", "duration_s": DURATION_S, "seed": 0,
        "vehicle": {"file": str(REPO / "vehicles" / "gavia_tested.yaml")},
        "initial_state": {"position_ned_m": [0, 0, 2]},
        "clock": {"control_period_s": PERIOD_S, "physics_timestep_s": 0.005},
        "processes": {"commander": "external"},
    }))
    out = tmp_path / f"{mode}.json"
    subprocess.run([sys.executable, str(HERE / "plant_run_id_probe.py"), mode, str(scenario), str(out)], check=True,
                   timeout=120)
    return json.loads(out.read_text())


@lru_cache(maxsize=None)
def _plant_run(tmp: str) -> dict:
    return probe(Path(tmp), "plant")


@pytest.fixture(scope="module")
def plant_run(tmp_path_factory) -> dict:
    r = _plant_run(str(tmp_path_factory.mktemp("plant_run_id")))
    assert r["plant_exit"] == 0, r["plant_stderr"]
    return r


def test_tick_0_waits_for_the_participants_heartbeat(plant_run):
    """The probe's heartbeat comes 1 s after the plant's start: tick 0 must not come before it,
    and (the plant answering at once, its STARTING heartbeats every 0.2 s) within 0.5 s of it."""
    r = plant_run
    assert r["hb_sent_at"] is not None, "the plant sent no STARTING heartbeat to answer"
    assert r["hb_sent_at"] < r["tick0_at"] < r["hb_sent_at"] + 0.5, r
    assert r["seqs"][0] == 0 and r["seqs"][-1] == FINAL_SEQ


def test_every_clock_carries_the_run_id(plant_run):
    assert set(plant_run["clock_run_ids"]) == {RUN_ID}


def test_acks_of_another_run_or_a_non_participant_are_ignored(plant_run):
    """end_run from a name not in --participants and from another run id end nothing: the run
    goes on to its final tick; and an ack of another run does not answer the tick the plant
    waits on (tick 8 only after the real ack of tick 7)."""
    r = plant_run
    assert max(r["seqs"]) == FINAL_SEQ
    assert r["tick8_at"] > r["real_ack7_at"], r


def test_commands_of_another_run_or_tick_are_counted_foreign(plant_run):
    """Tick 3: another run id; tick 4: seq of a future tick; both counted in commands_foreign and
    not applied. Tick 5 valid; tick 8 untagged (run id 0): no run's, so foreign too."""
    r = plant_run
    assert r["foreign"] == 3 and r["accepted"] == 1, r


def test_a_participant_never_heard_is_named_at_the_ack_timeout(tmp_path):
    """--participants probe,ghost, clock.ack_timeout_s 1: no tick at all, exit status 3 (as for an
    ack timeout) after about 1 s, and the message names ghost alone, in the words the launcher
    reads (auvsim/launcher.py plant_exit_reason)."""
    r = probe(tmp_path, "timeout")
    assert r["plant_exit"] == 3, r["plant_stderr"]
    assert r["ticks"] == []
    assert "lockstep participant(s) ghost did not answer tick 0 within 1 s" in r["plant_stderr"]
    assert 1.0 <= r["wall_s"] < 5.0


def test_a_plant_without_a_run_id_joins_the_announced_run(tmp_path):
    """No --run-id, no --participants: the plant takes both from the first AUVSIM_RUN."""
    r = probe(tmp_path, "adopt")
    assert r["plant_exit"] == 0, r["plant_stderr"]
    assert r["clock_run_ids"] == [555]


def test_logger_answers_its_run_and_a_starting_plant(tmp_path):
    """The logger with run id 77 acks the SIM_CLOCK of run 77 (with that run id), not that of
    run 78 (counted invalid), and answers a plant's STARTING heartbeat at once (well before its
    next heartbeat of the second: 0.2 s)."""
    r = probe(tmp_path, "logger")
    assert r["acks"] == [[0, 77, "logger"]], r
    assert r["answer_after_s"] is not None and r["answer_after_s"] < 0.2, r
    assert r["invalid"] >= 1
    assert r["logger_exit"] == 0
