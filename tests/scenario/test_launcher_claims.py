"""The CPU claims of runs (auvsim.launcher.claim_lockstep_cpu): a folder and files only their
owner can write, opened without following links; what is there and is not ours is refused."""
from __future__ import annotations

import fcntl
import os
import stat
import tempfile
from pathlib import Path

import pytest

from auvsim import launcher


@pytest.fixture
def claims_tmp(tmp_path, monkeypatch) -> Path:
    """A temporary directory of this test's own instead of the machine's, and no XDG_RUNTIME_DIR:
    the claims folder is then <tmp>/auvsim-<euid>, and no other run on the machine shares it."""
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    monkeypatch.delenv("XDG_RUNTIME_DIR", raising=False)
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one CPU only: no claim is taken")
    return tmp_path


def test_claims_live_in_a_private_folder_of_ours(claims_tmp):
    cpus, claim = launcher.claim_lockstep_cpu("one")
    try:
        folder = claims_tmp / f"auvsim-{os.geteuid()}"
        st = os.lstat(folder)
        assert stat.S_ISDIR(st.st_mode) and st.st_uid == os.geteuid() and stat.S_IMODE(st.st_mode) == 0o700
        path = launcher.cpu_claim_path(min(cpus))
        assert path.parent == folder
        fst = os.lstat(path)
        assert stat.S_ISREG(fst.st_mode) and stat.S_IMODE(fst.st_mode) & 0o077 == 0
        assert os.get_inheritable(claim.fileno()) is False  # O_CLOEXEC: no child holds the claim
    finally:
        claim.close()


def test_a_private_xdg_runtime_dir_is_used(claims_tmp, monkeypatch):
    xdg = claims_tmp / "xdg"
    xdg.mkdir(mode=0o700)
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(xdg))
    assert launcher.cpu_claim_dir() == xdg / "auvsim"
    xdg.chmod(0o755)  # not private (as no login manager makes it): the temporary folder instead
    assert launcher.cpu_claim_dir() == claims_tmp / f"auvsim-{os.geteuid()}"


def test_a_planted_symlink_is_not_followed_and_is_named(claims_tmp):
    """A symbolic link at a claim path (planted by someone who could write there) must not make
    us create or open its target."""
    allowed = sorted(os.sched_getaffinity(0))
    target = claims_tmp / "victim"
    folder = launcher.cpu_claim_path(allowed[-1]).parent
    link = folder / launcher.cpu_claim_path(allowed[-1]).name
    link.symlink_to(target)
    with pytest.raises(launcher.ClaimError) as e:
        launcher.claim_lockstep_cpu("one")
    assert str(link) in str(e.value) and "symbolic link" in str(e.value)
    assert not target.exists() and not target.is_symlink()


def test_a_symlinked_or_shared_folder_is_refused(claims_tmp):
    folder = claims_tmp / f"auvsim-{os.geteuid()}"
    elsewhere = claims_tmp / "elsewhere"
    elsewhere.mkdir(mode=0o700)
    folder.symlink_to(elsewhere)
    with pytest.raises(launcher.ClaimError, match="symbolic link"):
        launcher.claim_lockstep_cpu("one")
    assert list(elsewhere.iterdir()) == []
    folder.unlink()
    folder.mkdir()
    folder.chmod(0o777)  # anyone could plant a file in it
    with pytest.raises(launcher.ClaimError, match="writable by others") as e:
        launcher.claim_lockstep_cpu("one")
    assert str(folder) in str(e.value)


@pytest.mark.skipif(os.geteuid() != 0, reason="making a folder or file owned by another user needs root")
def test_a_folder_or_file_of_another_user_is_refused(claims_tmp):
    folder = claims_tmp / f"auvsim-{os.geteuid()}"
    folder.mkdir(mode=0o700)
    os.chown(folder, 65534, 65534)
    with pytest.raises(launcher.ClaimError, match="belongs to uid 65534"):
        launcher.claim_lockstep_cpu("one")
    os.chown(folder, os.geteuid(), os.getegid())
    path = launcher.cpu_claim_path(max(os.sched_getaffinity(0)))
    path.write_text("")
    os.chown(path, 65534, 65534)
    with pytest.raises(launcher.ClaimError, match="not a regular file of yours") as e:
        launcher.claim_lockstep_cpu("one")
    assert str(path) in str(e.value)


def test_runs_of_one_user_see_each_others_claims(claims_tmp):
    """Two claims in one process stand for two runs side by side: the second gets the next CPU,
    and with every CPU held no CPU at all (flock is per open file, so this holds across processes)."""
    allowed = sorted(os.sched_getaffinity(0))
    held = []
    try:
        for cpu in reversed(allowed):
            cpus, claim = launcher.claim_lockstep_cpu("one")
            assert cpus == {cpu}
            held.append(claim)
        assert launcher.claim_lockstep_cpu("one") == (None, None)
        with launcher.open_cpu_claim(allowed[-1]) as other:  # another run's view of the first claim
            with pytest.raises(OSError):
                fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
    finally:
        for claim in held:
            claim.close()


def test_auvsim_run_refuses_a_planted_claim_and_starts_nothing(tmp_path):
    """End to end: a symbolic link where the run's claim file goes: exit 2, the path named,
    no run folder, the link's target not created."""
    import subprocess

    import yaml

    from conftest import auvsim_command, scenario
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one CPU only: no claim is taken")
    xdg = tmp_path / "xdg"
    xdg.mkdir(mode=0o700)
    (xdg / "auvsim").mkdir(mode=0o700)
    link = xdg / "auvsim" / f"lockstep-cpu{max(os.sched_getaffinity(0))}.lock"
    link.symlink_to(tmp_path / "victim")
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(scenario("claim", 1.0, commands={"stern": 0.2}), sort_keys=False))
    p = subprocess.run([*auvsim_command(), "run", str(path), "--runs-dir", str(tmp_path / "runs")],
                       capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL,
                       env=dict(os.environ, XDG_RUNTIME_DIR=str(xdg)))
    assert p.returncode == 2, p.stderr
    assert str(link) in p.stderr and "nothing was started" in p.stderr
    assert not (tmp_path / "runs").exists() and not (tmp_path / "victim").exists()


def _hold_all_claims() -> list:
    """Every CPU's claim, held by this test as other runs would hold them."""
    held = []
    while True:
        _, claim = launcher.claim_lockstep_cpu("one")
        if claim is None:
            return held
        held.append(claim)


def test_a_waiting_run_takes_the_cpu_let_go_as_it_stops_waiting(claims_tmp):
    """wait_for_cpu_claim holds the claim when it returns: no gap between finding a free CPU and
    claiming it, in which another run could take it (and this one would run unconfined)."""
    import threading
    import time
    held = _hold_all_claims()
    freed = held.pop()  # the last claim taken, the lowest-numbered CPU's: let go after 0.3 s
    freed_cpu = min(os.sched_getaffinity(0))
    timer = threading.Timer(0.3, freed.close)
    timer.start()
    try:
        cpus, claim, waited_s = launcher.wait_for_cpu_claim("one", 10.0)
        try:
            assert claim is not None and len(cpus) == 1
            assert cpus == {freed_cpu}
            assert waited_s >= 0.3  # the timer's delay: it could not claim before
            with launcher.open_cpu_claim(min(cpus)) as other:  # another run's view: taken
                with pytest.raises(OSError):
                    fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
        finally:
            claim.close()
    finally:
        timer.cancel()
        for c in held:
            c.close()


def test_a_wait_for_a_cpu_ends_refused_or_cancelled_never_unconfined(claims_tmp, tmp_path):
    held = _hold_all_claims()
    try:
        with pytest.raises(launcher.RunRefused, match="timed out after 0.2 s waiting for a free CPU"):
            launcher.wait_for_cpu_claim("one", 0.2)
        with pytest.raises(launcher.RunCancelled, match="cancelled while waiting for a free CPU"):
            launcher.wait_for_cpu_claim("one", 10.0, stop=lambda: "cancelled")
        assert launcher.wait_for_cpu_claim("any", 10.0)[:2] == (None, None)  # no claim asked: no wait
    finally:
        for c in held:
            c.close()


def test_two_lockstep_runs_of_a_sweep_with_one_cpu_free_take_turns_on_it(tmp_path, monkeypatch):
    """End to end (`auvsim sweep -j 2`, two 1 s lockstep runs), every CPU but one claimed: both
    runs go on that CPU, one after the other; neither runs unconfined, neither is refused; the one
    that waited says so in metrics.json's cpu_wait_s (and the sweep table's)."""
    import json
    import subprocess

    import yaml

    from conftest import REPO, auvsim_command
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one CPU only: no claim is taken")
    xdg = tmp_path / "xdg"
    xdg.mkdir(mode=0o700)
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(xdg))  # claims of this test's own: no other run shares them
    held = _hold_all_claims()
    held.pop().close()  # one CPU free: the lowest-numbered one, which the claims go to last
    free = {min(os.sched_getaffinity(0))}
    sweep = tmp_path / "s.yaml"
    sweep.write_text(yaml.safe_dump({"base": str(REPO / "scenarios" / "cs3_buoyancy_0.yaml"),
                                     "grid": {"duration_s": [1], "seed": [1, 2]}}, sort_keys=False))
    runs = tmp_path / "runs"
    try:
        p = subprocess.run([*auvsim_command(), "sweep", str(sweep), "--runs-dir", str(runs), "-j", "2"],
                           capture_output=True, text=True, timeout=180, stdin=subprocess.DEVNULL)
    finally:
        for c in held:
            c.close()
    assert p.returncode == 0, p.stderr
    (table,) = runs.glob("*/sweep.json")
    rows = json.loads(table.read_text())
    assert len(rows) == 2 and all(r["status"] == "ok" for r in rows), rows
    metrics = [json.loads(Path(r["run_dir"], "metrics.json").read_text()) for r in rows]
    cpus = [m["cpus"] for m in metrics]
    assert all(c != "any" and len(c) == 1 for c in cpus), cpus  # neither unconfined
    assert cpus[0] == cpus[1] and set(cpus[0]) == free, cpus
    waits = sorted(m["cpu_wait_s"] for m in metrics)
    assert waits == sorted(r["cpu_wait_s"] for r in rows)
    # the second waited while the first ran (its 1 s of simulated time at least some wall time)
    first_wall_s = min(m["wall_time_s"] for m in metrics)
    assert waits[1] >= first_wall_s > 0, (waits, first_wall_s)
