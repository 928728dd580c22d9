"""The machine's processes as /proc shows them, for the tests that check what a cancelled or killed
sweep leaves behind (tests/scenario/test_sweep_engines.py, test_sweep_kill.py): by pid with its start
time (a pid, a process group id or a namespace's inode number is reused once free, so a process is
ours only if it started when ours did), by process group and by network namespace."""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class ProcInfo:
    ppid: int
    start: int   # since boot, in clock ticks (/proc/<pid>/stat field 22)
    pgid: int
    netns: str   # e.g. 'net:[4026531840]'


def live_processes() -> dict[int, ProcInfo]:
    """Every live (not zombie) process of the machine."""
    out = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text().rsplit(")", 1)[1].split()
            netns = os.readlink(d / "ns" / "net")
        except OSError:
            continue   # ended meanwhile, or not ours to read
        if stat[0] != "Z":
            out[int(d.name)] = ProcInfo(int(stat[1]), int(stat[19]), int(stat[2]), netns)
    return out


def descendants(root: int, procs: dict[int, ProcInfo]) -> dict[int, ProcInfo]:
    """The processes under `root` (children, theirs, ...) among `procs`."""
    children: dict[int, list[int]] = {}
    for pid, info in procs.items():
        children.setdefault(info.ppid, []).append(pid)
    out, todo = {}, [root]
    while todo:
        for child in children.get(todo.pop(), []):
            out[child] = procs[child]
            todo.append(child)
    return out


def cmdline(pid: int) -> list[str]:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")
    except OSError:
        return []


def now_ticks() -> int:
    """The time since boot in the unit of ProcInfo.start (clock ticks)."""
    return int(float(Path("/proc/uptime").read_text().split()[0]) * os.sysconf("SC_CLK_TCK"))
