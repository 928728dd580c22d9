"""What the launcher prints: exit statuses and signals in words, the failure report with the
logs' last lines, the progress line."""
from __future__ import annotations

import os
import shutil
import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from auvsim.launcher.procs import Proc

def signal_name(sig: int) -> str:
    """'SIGTERM' for 15; the number for a signal Python does not name."""
    try:
        return signal.Signals(sig).name
    except ValueError:
        return f"signal {sig}"

def ended_text(status: int) -> str:
    """How a child ended, from its Popen return code: 'exited with status 3', or 'was killed by
    SIGKILL' for a negative one (the signal that ended it)."""
    return f"was killed by {signal_name(-status)}" if status < 0 else f"exited with status {status}"

def interrupted_text(sig_name: str) -> str:
    """The reason of a run stopped by a signal to the launcher."""
    if sig_name == "SIGINT":
        return "interrupted by the user (SIGINT)"
    if sig_name == "SIGHUP":
        return "interrupted by SIGHUP (the terminal or session closed)"
    return f"interrupted by {sig_name} (the launcher was asked to stop)"

def failure_report(reason: str, procs: list["Proc"]) -> str:
    """What stderr gets about a failed run: the reason and the last lines of each log involved
    ('(its log is empty)' rather than an empty block)."""
    text = f"\nauvsim: {reason}"
    for p in procs:
        tail = p.tail()
        if tail.strip():
            text += f"\n--- last lines of {p.log_path} ---\n{tail}\n---"
        else:
            text += f"\n  {p.name}: {p.log_path} (its log is empty)"
    return text

def _sim_time_text(utime: int) -> str:
    return f"{utime * 1e-6:.3f} s" if utime >= 0 else "no tick yet"  # heartbeat_t.utime: -1 before the first


def print_progress(t_sim: float, wall: float, duration_s: float, final: bool = False) -> None:
    """The progress line on stderr (rewritten in place on a terminal)."""
    d = duration_s
    rtf = t_sim / wall if wall > 0 else 0.0
    line = f"  t = {t_sim:8.1f} / {d:.0f} s sim  ({100 * t_sim / d:5.1f} %)  {wall:6.1f} s wall  {rtf:7.1f}x real time"
    end = "\n" if final or not sys.stderr.isatty() else "\r"
    print(line, end=end, file=sys.stderr, flush=True)


def auvsim_command() -> str:
    """How to call this `auvsim` from the current folder, for the hints the launcher prints:
    `auvsim` when that is the one on PATH, else its path relative to here when it lies below
    (`.venv/bin/auvsim` in the repository), else its absolute path (a run started elsewhere)."""
    script = Path(sys.executable).parent / "auvsim"
    if not script.exists():
        return "auvsim"
    found = shutil.which("auvsim")
    if found and Path(found).resolve() == script.resolve():
        return "auvsim"
    relative = os.path.relpath(script)
    return str(script) if relative.startswith("..") else relative
