"""The closing lines of a run (auvsim/launcher/wrap_up.py, closing_lines): what the run folder holds,
and how to watch the recording with a viewer that binds 127.0.0.1; and no doc, hint or script of
ours tells anyone to open a recording with the bare `rerun FILE`, whose server listens on
0.0.0.0:9876."""
from __future__ import annotations

import re
from pathlib import Path

from auvsim.launcher.wrap_up import closing_lines

REPO = Path(__file__).resolve().parents[2]


def _touch(run_dir: Path, *names: str) -> None:
    for name in names:
        (run_dir / name).write_bytes(b"x")


def test_the_closing_lines_name_the_pictures_the_track_and_how_to_watch(tmp_path):
    _touch(tmp_path, "metrics.json")
    assert closing_lines(tmp_path) == [f"metrics: {tmp_path / 'metrics.json'}"]  # nothing else written: not named
    _touch(tmp_path, "summary.png", "plan_view.png", "track.geojson", "recording.rrd")
    lines = closing_lines(tmp_path)
    assert lines[:4] == [f"metrics: {tmp_path / 'metrics.json'}", f"plot: {tmp_path / 'summary.png'}",
                         f"plan view: {tmp_path / 'plan_view.png'}", f"track: {tmp_path / 'track.geojson'}"]
    watch = lines[4]
    assert watch.startswith(f"recording: {tmp_path / 'recording.rrd'} ")
    assert f".venv/bin/auvsim view {tmp_path};" in watch and f".venv/bin/auvsim view {tmp_path} --web" in watch
    assert "rerun" not in watch.replace("recording", "")


# `rerun` (or .venv/bin/rerun) followed by a file to open: FILE, a path, an .rrd. A line that warns
# about it (says where such a viewer listens) is not an instruction.
BARE_RERUN = re.compile(r"(?<![\w./-])(?:\.venv/bin/)?rerun\s+(?:FILE\b|\{|[\w./<>-]*\.rrd\b|runs/)")


def test_no_doc_hint_or_script_tells_anyone_to_run_rerun_on_a_file():
    places = [REPO / "README.md", *(REPO / "docs").glob("*.md"), *(REPO / "docs").glob("*.sh"),
              *(REPO / "scripts").glob("*"), *(REPO / "links").rglob("*.md")]
    for package in ("auvsim", "viz", "links", "bench", "autopilot", "mission_planner"):
        places += (REPO / package).rglob("*.py")
    offenders = []
    for path in places:
        if not path.is_file():
            continue
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if BARE_RERUN.search(line) and "0.0.0.0" not in line:
                offenders.append(f"{path.relative_to(REPO)}:{n}: {line.strip()}")
    assert not offenders, "\n".join(offenders)
    # the pattern finds what the launcher used to print
    assert BARE_RERUN.search("recording: x.rrd (open with: .venv/bin/rerun {rrd})")
    assert BARE_RERUN.search("(open it where there is a display: rerun FILE)")
    assert BARE_RERUN.search("    .venv/bin/rerun runs/<scenario>-<timestamp>/recording.rrd")


def test_the_watch_command_works_from_the_folder_the_run_was_started_in(tmp_path, monkeypatch):
    """The command the closing lines give runs from the current folder, wherever that is: from the
    repository `.venv/bin/auvsim`, from elsewhere a path to the same program (a new user ran from
    a scratch folder, where `.venv/bin/auvsim` named nothing)."""
    import os
    import shlex
    import sys
    from pathlib import Path

    _touch(tmp_path, "recording.rrd")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    watch = closing_lines(tmp_path)[-1]
    command = shlex.split(watch.split("(watch it: ", 1)[1].split(" view ", 1)[0])[0]
    program = Path(command) if os.path.isabs(command) else elsewhere / command
    assert program.resolve() == (Path(sys.executable).parent / "auvsim").resolve(), watch
