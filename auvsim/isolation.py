"""Bus isolation for a run: a private network namespace with multicast routed on loopback.

As root, a new network namespace; otherwise a new user namespace with a network namespace of its
own (in which we may configure the network). Either way the run's LCM traffic cannot leave its
processes, and no run hears another. There is no fallback to a shared bus: when no namespace can
be had, `IsolationUnavailable` says why and what to do (enable user namespaces, run as root, or
share a bus knowingly with `auvsim run --lcm-url`).

`unshare(CLONE_NEWUSER)` fails (EINVAL) in a process that already runs a second thread, which
numpy's OpenBLAS starts on import. So the launcher never moves itself: `RunNamespace` starts a
small agent (`python -m auvsim.isolation`) whose first act, before it imports anything that could
start a thread, is to make the namespaces. The run's children join them between fork and exec
(`RunNamespace.enter`, with setns), and the agent is the launcher's socket on the run's bus (it
relays the channels the launcher subscribes to, and publishes for it). The caller's own
namespaces, threads, signal handlers and folder stay as they were.

`isolate()` moves the calling process itself, for single-threaded tools and probes that call it
first thing; their children inherit the namespace.
"""
from __future__ import annotations

import ctypes
import os
import select
import subprocess
import sys
from typing import Callable, Optional

CLONE_NEWUSER = 0x10000000
CLONE_NEWNET = 0x40000000
PR_SET_PDEATHSIG = 1
SIGTERM = 15

WHAT_TO_DO = ("enable unprivileged user namespaces (sysctl kernel.unprivileged_userns_clone=1 and "
              "user.max_user_namespaces > 0), run as root, or pass --lcm-url URL to share a bus knowingly")


class IsolationUnavailable(RuntimeError):
    """No private namespace can be made here; the message says why and what to do."""


def _libc():
    return ctypes.CDLL(None, use_errno=True)


def _unshare(flags: int) -> Optional[str]:
    """None on success, else the error text."""
    if _libc().unshare(flags) == 0:
        return None
    return os.strerror(ctypes.get_errno())


def _threads() -> int:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Threads:"):
                    return int(line.split()[1])
    except (OSError, ValueError):
        pass
    return 1


def _bring_up_loopback() -> None:
    for args in (["link", "set", "lo", "up"], ["link", "set", "lo", "multicast", "on"],
                 ["route", "add", "224.0.0.0/4", "dev", "lo"]):
        p = subprocess.run(["ip", *args], capture_output=True, text=True)
        if p.returncode != 0:
            raise IsolationUnavailable(f"`ip {' '.join(args)}` in the new network namespace failed: "
                                       f"{p.stderr.strip() or p.returncode}")


def _make_namespaces() -> str:
    """Moves this (single-threaded) process into new namespaces; returns how, or raises
    IsolationUnavailable."""
    threads = _threads()
    if threads > 1:
        raise IsolationUnavailable(f"this process already runs {threads} threads, and a threaded process cannot "
                                   f"make a user namespace (isolate before importing numpy and the like)")
    if os.geteuid() == 0:
        err = _unshare(CLONE_NEWNET)
        if err is None:
            _bring_up_loopback()
            return "private network namespace (loopback only)"
        root_err = f"unshare(CLONE_NEWNET) as root: {err}; "
    else:
        root_err = ""
    uid, gid = os.geteuid(), os.getegid()
    err = _unshare(CLONE_NEWUSER | CLONE_NEWNET)
    if err is not None:
        raise IsolationUnavailable(f"no private network namespace: {root_err}unshare(CLONE_NEWUSER | CLONE_NEWNET) "
                                   f"as uid {uid}: {err}")
    with open("/proc/self/setgroups", "w") as f:
        f.write("deny")
    with open("/proc/self/uid_map", "w") as f:
        f.write(f"0 {uid} 1")
    with open("/proc/self/gid_map", "w") as f:
        f.write(f"0 {gid} 1")
    _bring_up_loopback()
    return "private user and network namespace (loopback only)"


def isolate(default_url: str) -> tuple[str, str]:
    """Moves this process into a private network namespace (call it before any thread starts;
    children inherit it); returns (LCM URL to use, how it was isolated). IsolationUnavailable
    when no namespace can be had: never a shared bus in its place."""
    return default_url, _make_namespaces()


class RunNamespace:
    """The namespaces of one run, held by an agent process that made them first thing, and the
    launcher's socket on that bus (`subscribe`, `publish`, `handle_timeout` as lcm.LCM's)."""

    def __init__(self, url: str, timeout_s: float = 10.0, wait: bool = True) -> None:
        """Starts the agent; with `wait` (the default) also waits until it is ready (wait_ready):
        without, the caller does other work while the agent starts, and calls wait_ready itself."""
        self.url = url
        self.how = ""
        self.user_ns = False
        self.ready = False
        self.timeout_s = timeout_s
        self._handlers: dict[str, list[Callable[[str, bytes], None]]] = {}
        self._buf = b""
        self.agent = subprocess.Popen([sys.executable, "-m", "auvsim.isolation", url], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                                      preexec_fn=_die_with_parent)
        self.pid = self.agent.pid
        if wait:
            self.wait_ready()

    def wait_ready(self) -> None:
        """Until the agent has made the namespaces (at most timeout_s); IsolationUnavailable saying
        why when it could not (the agent has then ended)."""
        if self.ready:
            return
        line = self._read_line(self.timeout_s)
        if line is None or not line.startswith(b"ready "):
            err = (line or b"").decode(errors="replace")
            self.close()
            _, stderr = self.agent.communicate(timeout=5) if self.agent.poll() is None else (None, b"")
            if err.startswith("error "):
                raise IsolationUnavailable(err[6:].strip())
            raise IsolationUnavailable(f"the namespace agent did not start: {err or (stderr or b'').decode()[-500:]}")
        self.how = line[6:].decode().strip()
        self.user_ns = "user" in self.how
        self.ready = True

    # -------------------------------------------------------------- children
    def enter(self) -> None:
        """In a child between fork and exec (single-threaded there): join the run's namespaces."""
        libc = _libc()
        for kind, flag in (("user", CLONE_NEWUSER), ("net", CLONE_NEWNET)):
            if kind == "user" and not self.user_ns:
                continue
            fd = os.open(f"/proc/{self.pid}/ns/{kind}", os.O_RDONLY | os.O_CLOEXEC)
            try:
                if libc.setns(fd, flag) != 0:
                    raise OSError(ctypes.get_errno(), f"setns({kind}) into the run's namespace")
            finally:
                os.close(fd)

    # -------------------------------------------------------------- bus
    def _send(self, line: str) -> None:
        try:
            self.agent.stdin.write(line.encode() + b"\n")
            self.agent.stdin.flush()
        except (BrokenPipeError, ValueError, OSError):
            pass  # the agent ended: its exit is seen by alive()

    def subscribe(self, channel: str, handler: Callable[[str, bytes], None]) -> None:
        self._handlers.setdefault(channel, []).append(handler)
        self._send(f"sub {channel}")

    def publish(self, channel: str, data: bytes) -> None:
        self._send(f"pub {channel} {data.hex()}")

    def stop_listening(self) -> None:
        """The agent closes its receiving socket (a socket on the bus costs every process a wake-up
        per message); it can still publish."""
        self._handlers.clear()
        self._send("quiet")

    def alive(self) -> bool:
        return self.agent.poll() is None

    def _read_line(self, timeout_s: float) -> Optional[bytes]:
        fd = self.agent.stdout.fileno()
        while b"\n" not in self._buf:
            ready, _, _ = select.select([fd], [], [], timeout_s)
            if not ready:
                return None
            chunk = os.read(fd, 65536)
            if not chunk:
                return None
            self._buf += chunk
        line, self._buf = self._buf.split(b"\n", 1)
        return line

    def handle_timeout(self, timeout_ms: int) -> int:
        """Dispatches the relayed messages that arrive within timeout_ms (or are already here)."""
        fd = self.agent.stdout.fileno()
        ready, _, _ = select.select([fd], [], [], timeout_ms / 1000.0) if b"\n" not in self._buf else ([fd], [], [])
        if not ready:
            return 0
        if b"\n" not in self._buf:
            chunk = os.read(fd, 1 << 20)
            if not chunk:
                return 0
            self._buf += chunk
        n = 0
        while b"\n" in self._buf:
            line, self._buf = self._buf.split(b"\n", 1)
            parts = line.split(b" ")
            if len(parts) == 3 and parts[0] == b"msg":
                channel = parts[1].decode()
                for h in self._handlers.get(channel, []):
                    h(channel, bytes.fromhex(parts[2].decode()))
                n += 1
        return n

    def close(self) -> None:
        """Ends the agent (the namespaces go when their last process has left)."""
        if self.agent.poll() is None:
            try:
                self.agent.stdin.close()
            except OSError:
                pass
            try:
                self.agent.wait(2.0)
            except subprocess.TimeoutExpired:
                self.agent.kill()
                self.agent.wait()
        for f in (self.agent.stdout, self.agent.stderr):
            if f is not None:
                f.close()


def _die_with_parent() -> None:
    ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, SIGTERM)


def _agent_main(url: str) -> int:
    """The agent: namespaces first (nothing that starts a thread is imported yet), then relay."""
    out = sys.stdout.buffer
    try:
        how = _make_namespaces()
    except (IsolationUnavailable, OSError) as e:
        out.write(f"error {e}; {WHAT_TO_DO}\n".encode())
        out.flush()
        return 2
    import lcm  # only now: the namespaces exist
    sender = lcm.LCM(url)
    listener: Optional[lcm.LCM] = None
    out.write(f"ready {how}\n".encode())
    out.flush()

    def relay(channel: str, data: bytes) -> None:
        out.write(b"msg " + channel.encode() + b" " + data.hex().encode() + b"\n")

    stdin = sys.stdin.buffer.raw
    buf = b""
    while True:
        fds = [stdin.fileno()] + ([listener.fileno()] if listener is not None else [])
        ready, _, _ = select.select(fds, [], [], 1.0)
        if listener is not None and listener.fileno() in ready:
            listener.handle_timeout(0)
            out.flush()
        if stdin.fileno() in ready:
            chunk = os.read(stdin.fileno(), 1 << 20)
            if not chunk:
                return 0  # the launcher has gone
            buf += chunk
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                cmd, _, rest = line.decode().partition(" ")
                if cmd == "sub":
                    if listener is None:
                        listener = lcm.LCM(url)
                    listener.subscribe(rest, relay).set_queue_capacity(10_000)
                elif cmd == "pub":
                    channel, _, data = rest.partition(" ")
                    sender.publish(channel, bytes.fromhex(data))
                elif cmd == "quiet":
                    listener = None  # its socket closes: no more wake-ups for every message


if __name__ == "__main__":
    sys.exit(_agent_main(sys.argv[1]))
