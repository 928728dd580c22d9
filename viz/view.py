"""`auvsim view RUN_DIR`: the Rerun viewer on a run's recording, on this machine's display or, with
`--web`, Rerun's bundled web viewer served to a browser; every server bound to 127.0.0.1.

    python -m viz.view RUN_DIR_OR_RRD [--web] [--port 9876] [--web-port 9090]

The viewer is the `rerun` binary of rerun-sdk (package rerun_cli). Its servers listen on 0.0.0.0
unless told otherwise (`rerun FILE` opens a gRPC server on 0.0.0.0:9876 beside the window): here
every one is started with `--bind 127.0.0.1`. A run folder without recording.rrd (a run with
`--recorder none`) gets one from its bus log first.

- native: `rerun --bind 127.0.0.1 --port PORT FILE`; needs a display (DISPLAY or WAYLAND_DISPLAY).
- `--web`: `rerun --serve-web --bind 127.0.0.1 --port PORT --web-viewer-port WEB_PORT FILE`, the
  URL to open printed on stdout; it serves until Ctrl-C (or SIGTERM). From another machine, tunnel
  both ports: `ssh -L WEB_PORT:127.0.0.1:WEB_PORT -L PORT:127.0.0.1:PORT HOST`, then open the URL.

Exit status: 0 the viewer ended (or was stopped), 1 it could not start (no display, a port taken:
the message says which), 2 no recording and no log to make one from.
"""
from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Optional
from urllib.parse import quote

from viz import _analytics

LOOPBACK = "127.0.0.1"
DEFAULT_PORT = 9876        # the viewer's gRPC server (Rerun's default port)
DEFAULT_WEB_PORT = 9090    # the web viewer's HTTP server (Rerun's default web viewer port)
START_TIMEOUT_S = 20.0


class ViewError(RuntimeError):
    def __init__(self, message: str, exit_code: int) -> None:
        super().__init__(message)
        self.exit_code = exit_code


def recording_of(path: Path) -> Path:
    """The .rrd of a run folder (built from its bus.lcmlog when it has none) or the .rrd given."""
    path = Path(path)
    if path.is_file():
        return path
    if not path.is_dir():
        raise ViewError(f"{path}: no such run folder or recording", 2)
    rrd = path / "recording.rrd"
    if rrd.is_file():
        return rrd
    if not (path / "bus.lcmlog").is_file():
        raise ViewError(f"{path}: neither recording.rrd nor bus.lcmlog: not a run folder", 2)
    from viz.replay import ReplayInputError, build_recording
    print(f"auvsim view: {rrd} is missing: building it from {path / 'bus.lcmlog'}", file=sys.stderr)
    try:
        build_recording(path, rrd)
    except ReplayInputError as e:
        raise ViewError(str(e), 2) from None
    return rrd


def viewer_command(rrd: Path, web: bool, port: int, web_port: int) -> list[str]:
    """The rerun command line: loopback only, the given ports, the recording."""
    exe = _analytics.rerun_cli()
    if exe is None:
        raise ViewError("the rerun viewer binary (package rerun_cli of rerun-sdk) is not installed", 1)
    cmd = [str(exe), "--bind", LOOPBACK, "--port", str(port)]
    if web:
        cmd += ["--serve-web", "--web-viewer-port", str(web_port)]
    return cmd + [str(rrd)]


def web_url(port: int, web_port: int) -> str:
    """The web viewer's address with the recording's gRPC server in it."""
    return f"http://{LOOPBACK}:{web_port}/?url={quote(f'rerun+http://{LOOPBACK}:{port}/proxy', safe='')}"


def port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((LOOPBACK, port))
        except OSError:
            return False
    return True


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((LOOPBACK, 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.2)
        return s.connect_ex((LOOPBACK, port)) == 0


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)   # its own session: the viewer and nothing else
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)


def view(source: Path, web: bool = False, port: int = DEFAULT_PORT, web_port: int = DEFAULT_WEB_PORT) -> int:
    """Runs the viewer on `source` until it ends (native: the window is closed; web: Ctrl-C or
    SIGTERM); ViewError when it cannot start."""
    _analytics.disable()
    rrd = recording_of(source)
    if not web and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ViewError("no display here (neither DISPLAY nor WAYLAND_DISPLAY is set): run `auvsim view "
                        f"{source} --web` and open the URL it prints (through an ssh tunnel from another machine)", 1)
    for what, p in (("--port", port),) + ((("--web-port", web_port),) if web else ()):
        if not port_free(p):
            raise ViewError(f"{what} {p}: {LOOPBACK}:{p} is taken (another viewer?): give another port", 1)
    env = dict(os.environ)
    env.pop("FORCE_RERUN_ANALYTICS", None)
    proc = subprocess.Popen(viewer_command(rrd, web, port, web_port), stdin=subprocess.DEVNULL,
                            start_new_session=True, env=env,
                            stdout=subprocess.DEVNULL if web else None, stderr=subprocess.DEVNULL if web else None)
    stop = {"signal": None}

    def on_signal(signum, _frame) -> None:
        stop["signal"] = signum
        raise KeyboardInterrupt
    previous = signal.signal(signal.SIGTERM, on_signal)
    try:
        if web:
            deadline = time.monotonic() + START_TIMEOUT_S
            while not (_listening(web_port) and _listening(port)):
                if proc.poll() is not None:
                    raise ViewError(f"the web viewer exited with status {proc.returncode} before it listened", 1)
                if time.monotonic() > deadline:
                    raise ViewError(f"the web viewer did not listen on {LOOPBACK}:{web_port} within "
                                    f"{START_TIMEOUT_S:.0f} s", 1)
                time.sleep(0.1)
            print(f"auvsim view: {rrd} served on {LOOPBACK} only; open\n  {web_url(port, web_port)}\n"
                  f"(from another machine: ssh -L {web_port}:{LOOPBACK}:{web_port} -L {port}:{LOOPBACK}:{port} "
                  f"HOST, then the same URL); Ctrl-C stops it", flush=True)
        proc.wait()
        return 0 if web or proc.returncode == 0 else 1
    except KeyboardInterrupt:
        return 0
    finally:
        signal.signal(signal.SIGTERM, previous)
        _stop(proc)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", type=Path, help="a run folder (its recording.rrd) or an .rrd file")
    parser.add_argument("--web", action="store_true",
                        help=f"serve Rerun's web viewer on {LOOPBACK} and print its URL (for a machine without a display)")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT,
                        help=f"the viewer's gRPC port on {LOOPBACK} (default %(default)s; 0: a free one)")
    parser.add_argument("--web-port", type=int, default=DEFAULT_WEB_PORT,
                        help=f"the web viewer's HTTP port on {LOOPBACK} (default %(default)s; 0: a free one)")


def run(args) -> int:
    for what, p in (("--port", args.port), ("--web-port", args.web_port)):
        if not 0 <= p <= 65535:
            print(f"auvsim view: {what} {p}: expected a port, 0 to 65535", file=sys.stderr)
            return 2
    port = args.port or free_port()
    web_port = args.web_port or free_port()
    try:
        return view(args.source, args.web, port, web_port)
    except ViewError as e:
        print(f"auvsim view: {e}", file=sys.stderr)
        return e.exit_code


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m viz.view", description=(__doc__ or "").split("\n\n")[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
