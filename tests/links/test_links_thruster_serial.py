"""The thruster serial bridge end to end: LCM commands in, bytes read from a pseudo-terminal's
master out, on a private network namespace (serial_probe.py)."""
from __future__ import annotations

import json
import re
import statistics
import subprocess
import sys
from pathlib import Path

import pytest

from links.servo import parse_line

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
STOP = "T 0:90 1:90 2:90\n"


def run_probe(case: str, tmp_path: Path) -> dict:
    out = tmp_path / f"{case}.json"
    subprocess.run([sys.executable, str(HERE / "serial_probe.py"), case, str(out)], check=True, timeout=120, cwd=REPO)
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def convention(tmp_path_factory):
    return run_probe("convention", tmp_path_factory.mktemp("serial"))


def test_bytes_match_the_convention_exactly(convention):
    r = convention
    assert r["started"] and "failed_at" not in r, r["stderr"]
    assert r["stream"] == (
        STOP                      # start: all-stop
        + "T 0:180 1:90 2:90\n"   # stern +1 -> 180
        + "T 0:180 1:0 2:135\n"   # sway_fore -1 -> 0, sway_aft +0.5 -> 135; stern held
        # a command of another run id and an untagged one (run id 0): nothing written, nothing changed
        + "T 0:113 1:67 2:135\n"  # +-0.25 -> 112.5/67.5 rounded away from 90
        + "T 0:180 1:67 2:135\n"  # stern 2.0 clamped to 180
        # NaN, unknown name, undecodable, -Inf: nothing written, nothing changed
        + "T 0:180 1:67 2:90\n"   # sway_aft 0 -> 90
        + STOP                    # stale: all-stop
        + "T 0:90 1:135 2:90\n"   # resumed; the stale reset the held commands
        + STOP                    # SIGTERM: all-stop
    ), r["stderr"]
    for line in r["lines"]:
        assert re.fullmatch(r"T( \d{1,3}:\d{1,3})+\n", line)
        parse_line(line)


def test_all_stop_when_commands_go_stale(convention):
    r = convention
    assert r["stale_line_seen"]
    t_stop = r["line_times"][6]
    assert r["lines"][6] == STOP
    waited = t_stop - r["t_last_valid"]
    assert r["stale_s"] * 0.9 <= waited <= r["stale_s"] + 1.0, waited
    assert r["lines_while_stale"] == 7  # one all-stop, then silence until the next command


def test_all_stop_on_sigterm_and_clean_exit(convention):
    r = convention
    assert r["resume_line_seen"]
    assert r["rc"] == 0, r["stderr"]
    assert r["lines"][-1] == STOP and r["line_times"][-1] >= r["t_signal"]


def test_heartbeat_counters(convention):
    hbs = convention["heartbeats"]
    assert hbs, "no heartbeat"
    last = hbs[-1]
    assert last["state"] == 2  # STATE_DONE
    assert last["received"] == 12  # 11 steps + the resumed command
    assert last["dropped"] == 1    # undecodable
    assert last["invalid"] == 5    # NaN, unknown name, -Inf, another run's, untagged (run id 0)
    assert last["utime"] == 99_000
    assert "clamped=1" in last["status_text"] and "stale_events=1" in last["status_text"]
    assert any("stale" in h["status_text"] for h in hbs[:-1])  # said so on the bus when it went stale


def test_rate_limit_holds(tmp_path):
    r = run_probe("rate", tmp_path)
    assert r["started"] and r["rc"] == 0, r["stderr"]
    lines, times = r["lines"], r["line_times"]
    assert lines[0] == STOP and lines[-1] == STOP  # start; SIGINT
    updates = [(t, l) for t, l in zip(times[1:-1], lines[1:-1])]
    window = updates[-1][0] - r["t_first_publish"]
    # 200 commands in ~1 s at most one line per 1/20 s (+ the first at once, + slack for the reader)
    assert 10 <= len(updates) <= r["rate_hz"] * window + 2, (len(updates), window)
    gaps = [b[0] - a[0] for a, b in zip(updates, updates[1:])]
    assert statistics.median(gaps) >= 0.8 / r["rate_hz"]
    # latest wins: the newest command (stern 1.0) went out, within about one interval of being sent
    assert updates[-1][1] == "T 0:180 1:90 2:90\n"
    assert updates[-1][0] - r["t_last_publish"] <= 1.0 / r["rate_hz"] + 0.25
    angles = [parse_line(l)[0] for _, l in updates]
    assert angles == sorted(angles)  # the ramp, in order


def test_help_documents_the_format():
    out = subprocess.run([sys.executable, "-m", "links.thruster_serial", "--help"], capture_output=True, text=True,
                         timeout=30, cwd=REPO, check=True).stdout
    for s in ("--port", "--baud", "--map", "--rate-hz", "--stale-s", "T <ch>:<deg>", "90 stop"):
        assert s in out


def test_bad_map_is_rejected_before_opening_anything():
    r = subprocess.run([sys.executable, "-m", "links.thruster_serial", "--port", "/nonexistent", "--map",
                        "a=1,b=1"], capture_output=True, text=True, timeout=30, cwd=REPO)
    assert r.returncode == 2 and "mapped twice" in r.stderr


def test_missing_port_fails_cleanly():
    r = subprocess.run([sys.executable, "-m", "links.thruster_serial", "--port", "/nonexistent/tty", "--map", "a=1"],
                       capture_output=True, text=True, timeout=30, cwd=REPO)
    assert r.returncode == 4 and "cannot open" in r.stderr
