"""`auvsim view` (viz/view.py): the web viewer serves a recording on 127.0.0.1 only and prints a URL
that answers; without a display the native viewer is refused with the --web hint; bad ports and a
folder without a recording or a log are refused by name."""
from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from viz import view
from viz.recording import Recorder, VehicleInfo, make_blueprint, open_stream

pytestmark = pytest.mark.timeout(60)
START_TIMEOUT_S = 30.0


def small_recording(path: Path) -> Path:
    from auv import vehicle_state_t
    r = Recorder(open_stream(path, blueprint=make_blueprint()), VehicleInfo(), flush_period_s=None)
    for k in range(20):
        s = vehicle_state_t()
        s.utime, s.position_ned, s.rpy, s.quat_wxyz_ned_body = 100_000 * k, [0.1 * k, 0.0, 1.0], [0, 0, 0], [1, 0, 0, 0]
        s.velocity_body = s.angular_velocity_body = s.acceleration_body = [0.0, 0.0, 0.0]
        s.angular_acceleration_body = s.velocity_water_body = s.current_ned = [0.0, 0.0, 0.0]
        s.submerged_fraction = 1.0
        r.on_message("AUV_STATE", s)
    r.close()
    return path


def listening_addresses(port: int) -> set[str]:
    """Local addresses (IPv4, as 'a.b.c.d') of the sockets listening on `port` (/proc/net/tcp, tcp6)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            addr, p = local.split(":")
            if int(p, 16) == port and state == "0A":   # 0A: LISTEN
                if len(addr) == 8:
                    found.add(".".join(str(int(addr[i:i + 2], 16)) for i in (6, 4, 2, 0)))
                else:
                    found.add("ipv6:" + addr)
    return found


def test_web_viewer_serves_on_loopback_only(tmp_path):
    rrd = small_recording(tmp_path / "recording.rrd")
    proc = subprocess.Popen([sys.executable, "-m", "viz.view", str(rrd), "--web", "--port", "0", "--web-port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        url = None
        while url is None and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            m = re.search(r"(http://127\.0\.0\.1:(\d+)/\?url=rerun%2Bhttp%3A%2F%2F127\.0\.0\.1%3A(\d+)%2Fproxy)", line)
            if m:
                url, web_port, grpc_port = m.group(1), int(m.group(2)), int(m.group(3))
        assert url is not None, f"no URL printed; stderr: {proc.stderr.read() if proc.poll() is not None else ''}"
        with urllib.request.urlopen(url, timeout=10) as r:
            assert r.status == 200 and b"<html" in r.read(4096).lower()
        for port in (web_port, grpc_port):
            assert listening_addresses(port) == {"127.0.0.1"}, port
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=15) == 0
        assert listening_addresses(web_port) == set()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_refusals(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    rrd = small_recording(tmp_path / "recording.rrd")
    assert view.main([str(rrd)]) == 1
    assert "--web" in capsys.readouterr().err
    assert view.main([str(tmp_path / "nowhere")]) == 2
    (tmp_path / "empty").mkdir()
    assert view.main([str(tmp_path / "empty")]) == 2
    assert "neither recording.rrd nor bus.lcmlog" in capsys.readouterr().err
    assert view.main([str(rrd), "--web", "--port", "70000"]) == 2
    assert "--port 70000" in capsys.readouterr().err


def test_commands_bind_loopback():
    for web in (False, True):
        cmd = view.viewer_command(Path("x.rrd"), web, 1234, 5678)
        assert cmd[cmd.index("--bind") + 1] == "127.0.0.1" and cmd[cmd.index("--port") + 1] == "1234"
    assert "--serve-web" in view.viewer_command(Path("x.rrd"), True, 1234, 5678)
