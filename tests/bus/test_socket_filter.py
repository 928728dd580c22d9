"""Each process is woken only for what it reads: a kernel socket filter on its LCM receive socket
drops the datagrams of every other channel (and, for a participant that skips ticks, the
SIM_CLOCKs it does not answer), on a private network namespace (socket_filter_probe.py). The
kernel counts what a filter refused as the socket's drops (/proc/net/udp), so the counts below
are exact: without the filters every datagram reached LCM, which discarded it after waking."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
NOISE = 50  # datagrams on a channel nobody reads, as the probe sends them


def probe(*args: str) -> dict:
    out = subprocess.run([sys.executable, str(HERE / "socket_filter_probe.py"), *args], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_program_passes_its_channels_exactly_and_the_clocks_a_participant_answers():
    """Channels A and AUV_AUTOPILOT_STATUS, and SIM_CLOCK of run 77 gated at last ack 10, next_seq
    30 (docs/bus.md, *Seq policy*): a name passes only whole (not a prefix or an extension of
    it); a fragment or a datagram that is not LCM passes for LCM to judge; a clock passes when it
    is the last ack's (sent again), at or past next_seq (the high word of seq compared too), the
    final tick, from a plant that waits for every tick, of another run id (either word), or too
    short to be a clock (the participant counts it as undecodable)."""
    received = probe("program")["received"]
    assert received == ["A", "A empty", "AUV_AUTOPILOT_STATUS", "a fragment", "not LCM", "clock 10 (last ack)",
                        "clock 30 (next_seq)", "clock 2^32 + 5", "clock 12 final", "clock 12 every tick",
                        "clock 12 of run 78", "clock 12 of run 77 + 2^32", "clock too short"]


def test_a_participant_gets_only_what_it_reads_and_the_ticks_it_answers():
    """A participant reading AUV_NAV that answers tick 0 with next_seq 20: the NOISE datagrams, the
    clocks of ticks 1 ... 19 and its own acks never reach it (dropped by the kernel), the clock
    of tick 0 sent again (its ack was lost) is answered again, and ticks 20 ... 23 (23 final)
    are handled as before."""
    r = probe("participant")
    assert r["handled"] == {"nav": 5, "ticks": [0, 20, 21, 22, 23]}, r
    assert r["acks"] == [0, 0, 20, 21, 22, 23], r
    own_acks = len(r["acks"])
    assert r["drops"] == NOISE + 19 + own_acks, r


@pytest.fixture(scope="module")
def plant_config(tmp_path_factory) -> Path:
    """A plant config of a 60 s, 100 Hz closed-loop scenario (the run folder of a 1 s run)."""
    tmp = tmp_path_factory.mktemp("socket_filter")
    scenario = yaml.safe_load((REPO / "scenarios" / "cs1_sway_100mm.yaml").read_text())
    scenario["vehicle"]["file"] = str((REPO / "scenarios" / scenario["vehicle"]["file"]).resolve())
    scenario["duration_s"] = 1.0
    path = tmp / "short.yaml"
    path.write_text(yaml.safe_dump(scenario))
    out = subprocess.run([sys.executable, "-m", "auvsim.cli", "run", str(path), "--runs-dir", str(tmp / "runs"),
                          "--quiet", "--print-run-dir", "--recorder", "none", "--no-plot"], capture_output=True,
                         text=True, timeout=120, cwd=REPO)
    assert out.returncode == 0, out.stderr
    return Path(out.stdout.strip().splitlines()[-1]) / "plant_config.json"


def test_the_plant_reads_only_commands_and_acks_once_it_runs(plant_config):
    """While the plant waits for tick 0's ack, 50 NOISE datagrams are all dropped at its socket;
    it then runs its 1 s (101 ticks) with the probe's commands and acks as before."""
    r = probe("plant", str(plant_config))
    assert r["drops"] == NOISE, r
    assert r["exit"] == 0 and r["ticks"] == 101, r
    assert "101 commands accepted" in r["stderr"], r
