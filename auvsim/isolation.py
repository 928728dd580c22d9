"""Bus isolation for a run: a private network namespace with multicast routed on loopback.

As root, `unshare(CLONE_NEWNET)`; otherwise inside a new user namespace (where we may configure
our own network namespace). Either way the run's LCM traffic cannot leave this process tree,
and no run hears another. If neither works, a random multicast group and port with TTL 0 are
used instead (isolated from other runs, still on loopback), and the caller is told.
Must be called before the process starts any thread; children inherit the namespace.
"""
from __future__ import annotations

import ctypes
import os
import random
import subprocess

CLONE_NEWUSER = 0x10000000
CLONE_NEWNET = 0x40000000


def _unshare(flags: int) -> bool:
    libc = ctypes.CDLL(None, use_errno=True)
    return libc.unshare(flags) == 0


def _bring_up_loopback() -> None:
    subprocess.run(["ip", "link", "set", "lo", "up"], check=True)
    subprocess.run(["ip", "link", "set", "lo", "multicast", "on"], check=True)
    subprocess.run(["ip", "route", "add", "224.0.0.0/4", "dev", "lo"], check=True)


def _enter_user_and_net_namespace() -> bool:
    uid, gid = os.getuid(), os.getgid()
    if not _unshare(CLONE_NEWUSER | CLONE_NEWNET):
        return False
    with open("/proc/self/setgroups", "w") as f:
        f.write("deny")
    with open("/proc/self/uid_map", "w") as f:
        f.write(f"0 {uid} 1")
    with open("/proc/self/gid_map", "w") as f:
        f.write(f"0 {gid} 1")
    return True


def isolate(default_url: str) -> tuple[str, str]:
    """Isolates this process's network; returns (LCM URL to use, how it was isolated)."""
    try:
        if os.geteuid() == 0 and _unshare(CLONE_NEWNET):
            _bring_up_loopback()
            return default_url, "private network namespace (loopback only)"
        if _enter_user_and_net_namespace():
            _bring_up_loopback()
            return default_url, "private user and network namespace (loopback only)"
    except (OSError, subprocess.CalledProcessError):
        pass
    rng = random.SystemRandom()
    url = f"udpm://239.255.{rng.randrange(1, 255)}.{rng.randrange(1, 255)}:{rng.randrange(20000, 60000)}?ttl=0"
    return url, "no namespace available: unique multicast group and port, TTL 0"
