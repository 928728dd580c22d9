"""Bad input through the real `auvsim` command, each in a process of its own under a memory and a
wall limit: the exit status 2, "nothing was started" and no run folder as the command gives them,
and the files whose failure would be a hang or an unbounded read (a YAML bomb, a FIFO,
/dev/zero, a NUL byte). The other cases run in-process in test_bad_input.py. Also here: the
checks that need a process of their own (the plant's coefficients, a private tmpfs, a user
without root, a real run)."""
from __future__ import annotations

import json
import os
import subprocess
import time
from pathlib import Path

import pytest

from auvsim.schema import load_scenario
from conftest import REPO, auvsim_command
from test_bad_input import CASES, END_TO_END_LOADER_CASES, EXPECTED, LOADER_CASES, _long, good

# A `validate` needs about 300 MB of address space (measured: it passes under RLIMIT_AS 300 MiB);
# a YAML bomb expanding in memory passes 1 GiB within seconds and then fails (MemoryError, exit 1)
# instead of growing the CI machine's memory, and a hang is cut by the wall limit.
BOUNDED_ADDRESS_SPACE_BYTES = 1 << 30
BOUNDED_WALL_S = 30.0  # a refusal takes about 2 s here (imports); a bomb or a FIFO never ends


def _bounded(argv: list[str]) -> subprocess.CompletedProcess:
    """Runs argv under a memory limit and a wall limit (TimeoutExpired fails the test)."""
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (BOUNDED_ADDRESS_SPACE_BYTES, BOUNDED_ADDRESS_SPACE_BYTES))
    return subprocess.run(argv, capture_output=True, text=True, timeout=BOUNDED_WALL_S, preexec_fn=limit,
                          stdin=subprocess.DEVNULL)


def _laughs(levels: int = 9, width: int = 9) -> str:
    """Billion laughs as a YAML flow list: level k holds `width` aliases of level k - 1, so the
    last one expands to width^levels = 387 420 489 strings (9 levels of 9) from 90 nodes."""
    rows = [f"&l0 [{', '.join(['lol'] * width)}]"]
    rows += [f"&l{k} [{', '.join([f'*l{k - 1}'] * width)}]" for k in range(1, levels)]
    return "[" + ", ".join(rows) + "]"


def _with_placeholder(runner, where: str, text: str, filename: str) -> tuple[Path, int]:
    """A valid scenario file whose `description` or `vehicle.overrides.description` is `text`;
    returns the path and the line it is on."""
    spec = good()
    if where == "description":
        spec["description"] = "PLACEHOLDER"
    else:
        spec["vehicle"]["overrides"]["description"] = "PLACEHOLDER"
    path = runner.write(spec, filename)
    lines = path.read_text().splitlines()
    line = next(i for i, s in enumerate(lines, 1) if "PLACEHOLDER" in s)
    path.write_text(path.read_text().replace("PLACEHOLDER", text))
    return path, line


@pytest.mark.parametrize("where", ["description", "vehicle.overrides"])
def test_a_yaml_bomb_is_refused_at_once_with_bounded_memory(runner, where):
    """Nested aliases expanding to 387 million nodes: refused while the file is composed, naming
    the line of the alias that passes the budget; today's loader grew to GBs for minutes."""
    path, line = _with_placeholder(runner, where, _laughs(), f"bomb_{where}.yaml")
    t0 = time.monotonic()
    p = _bounded(runner.argv(path))
    assert p.returncode == 2, p.stderr[-2000:]
    assert time.monotonic() - t0 < 15.0
    assert p.stderr.startswith(f"{path}: line {line}, column "), p.stderr[-2000:]
    assert "aliases expand" in p.stderr and "expected at most 10000 nodes" in p.stderr, p.stderr[-2000:]
    assert "Traceback" not in p.stderr
    assert not runner.runs_dir.exists() or not any(runner.runs_dir.iterdir()), "a run folder was created"



def _nothing_started(runner, p: subprocess.CompletedProcess) -> None:
    """What a refused `auvsim run` gives: exit 2, its last line "nothing was started", no traceback,
    nothing on stdout, no run folder."""
    assert p.returncode == 2, p.stderr[-2000:]
    assert p.stderr.endswith("auvsim: nothing was started\n"), p.stderr[-2000:]
    assert "Traceback" not in p.stderr, p.stderr[-2000:]
    assert p.stdout == ""
    assert not runner.runs_dir.exists() or not any(runner.runs_dir.iterdir()), "a run folder was created"


@pytest.mark.parametrize("case", ["unknown_key", "mass_in_grams"])
def test_a_malformed_scenario_is_refused_by_the_command(runner, case):
    """A schema error and a physical check, as test_bad_input.py's cases, through `auvsim run`."""
    mutate, field_path, _ = CASES[case]
    spec = good()
    mutate(spec)
    path = runner.write(spec, f"{case}.yaml")
    p = _bounded(runner.argv(path))
    _nothing_started(runner, p)
    assert p.stderr.startswith(f"{path}: field '{field_path}'"), p.stderr
    for words in EXPECTED.get(case, ()):
        assert words in p.stderr, p.stderr


@pytest.mark.parametrize("case", END_TO_END_LOADER_CASES)
def test_files_the_loader_cannot_take_are_refused_by_the_command(runner, case):
    """A NUL byte (once a ReaderError traceback), a FIFO (once a hang in the open), /dev/zero (once a
    read without end): refused with the file and what was expected, bounded in memory and time."""
    good_text = runner.write(good(), "good.yaml").read_text()
    path, expected = LOADER_CASES[case](runner.tmp_path, good_text)
    p = _bounded(runner.argv(path))
    _nothing_started(runner, p)
    assert p.stderr.startswith(f"{path}: "), p.stderr[-2000:]
    for words in expected:
        assert words in p.stderr, p.stderr[-2000:]


def test_an_unreadable_file_is_refused(runner):
    """Mode 0: refused with the reason. Root reads any file, so as root the check runs as the user
    nobody (setpriv), which can reach the project and the test's folder but not the file."""
    path = runner.write(good(), "unreadable.yaml")
    path.chmod(0)
    argv = [*auvsim_command(), "validate", str(path)]
    if os.geteuid() == 0:
        import shutil
        if shutil.which("setpriv") is None:
            pytest.skip("root reads a file whatever its mode, and setpriv is not there to drop root")
        for folder in (runner.tmp_path, *runner.tmp_path.parents):
            if folder.stat().st_mode & 0o001 == 0:  # pytest's folders are 0700: let nobody through
                folder.chmod(folder.stat().st_mode | 0o001)
        argv = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", *argv]
    p = _bounded(argv)
    assert p.returncode == 2, p.stderr
    assert p.stderr == f"{path}: cannot read: Permission denied\n", p.stderr


def test_run_refuses_a_log_larger_than_the_free_space(runner):
    """The runs folder on a 1 MiB tmpfs (a private mount namespace): 60 s at 0.05 s is 1201 ticks of
    an open-loop run, about 1.4 MB of log (1178 bytes a tick measured), more than the space free:
    refused, --long-run or not."""
    import shutil
    if os.geteuid() != 0 or shutil.which("unshare") is None:
        pytest.skip("needs root and unshare for a private tmpfs")
    path = _long(runner, 60.0, "fills_the_disk")
    runs = runner.tmp_path / "small"
    runs.mkdir()
    argv = [*auvsim_command(), "run", str(path), "--runs-dir", str(runs), "--quiet", "--long-run"]
    script = f"mount -t tmpfs -o size=1m auvsim-test {runs} && exec \"$@\""
    p = _bounded(["unshare", "--mount", "--propagation", "private", "sh", "-c", script, "sh", *argv])
    assert p.returncode == 2, p.stderr
    assert f"{path}: field 'duration_s': 60 s makes a bus log of about 1.4 MB, more than the" in p.stderr, p.stderr
    assert f"free where the run folder would be ({runs})" in p.stderr, p.stderr
    assert "nothing was started" in p.stderr


def test_the_log_estimate_holds_for_a_run(runner):
    """An open-loop run of 60 s at 0.05 s (1201 ticks): its bus.lcmlog is the estimate to within 1 %
    (the per-tick figures came within 0.4 % of three shipped runs' logs; the start-up messages,
    probes and heartbeats, are about 1 kB of the 1.4 MB)."""
    from auvsim.schema import estimate_run
    path = _long(runner, 60.0, "estimated")
    run = runner.run_file(path)
    assert run.returncode == 0, run.stderr
    estimate = estimate_run(load_scenario(path))
    assert estimate.ticks == 1201 == run.metrics["ticks"]
    assert run.log_path.stat().st_size == pytest.approx(estimate.log_bytes, rel=0.01)


@pytest.mark.parametrize("name", ["poi_survey", "poi_survey_gavia", "cs1_sway_100mm"])
def test_the_top_speed_check_uses_the_plants_own_drag(tmp_path, name):
    """The schema's quadratic surge and sway damping (auvsim.schema.quadratic_drag, for the top
    speed) is what the plant resolves from drag_coefficient or quadratic, tuner included: its
    --write-coefficients output, for the shipped vehicles in their scenarios' water."""
    from auvsim.launcher import plant_binary
    from auvsim.schema import quadratic_drag

    resolved = load_scenario(REPO / "scenarios" / f"{name}.yaml")
    config = tmp_path / "plant_config.json"
    config.write_text(json.dumps(resolved.plant_config()))
    out = tmp_path / "coefficients.json"
    subprocess.run([str(plant_binary()), "--config", str(config), "--write-coefficients", str(out), "--bench", "1"],
                   check=True, capture_output=True, timeout=60)
    plant = json.loads(out.read_text())
    rho = resolved.scenario.environment.water_density_kg_m3
    for i, dof in enumerate(("surge", "sway")):
        expected = plant["quadratic_tuner"][i] * plant["quadratic_damping"][i]
        assert quadratic_drag(resolved.vehicle, dof, rho) == pytest.approx(expected, rel=1e-12), dof
