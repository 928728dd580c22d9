"""The test lanes of the whole suite, and the guard that keeps the unit lane free of processes.

Every test is in exactly one lane, named by a marker (registered in pyproject.toml; pytest runs
with --strict-markers, so a misspelt marker fails):

- `unit`: starts no process and joins no network bus (LCM's in-process `memq://` is allowed):
  the pure cores, the schema, the bad-input checks run in-process. `make test-unit` runs this
  lane alone (`pytest -m unit tests`).
- `integration`: starts processes (the plant, the launcher, `auvsim` itself, probes) or a bus.

A test's lane is the lane marker it carries (on the test, its class, or its module's
`pytestmark`), else the lane of its folder (FOLDER_LANES below). A test carrying both markers,
or none in a folder the table does not name, fails the collection: a new folder picks its lane
here. `slow` may be added on top of a lane (`-m "not slow"` leaves those out).

While a `unit` test runs (its fixtures' set-up too; not the teardown, where a module's fixtures
that an earlier integration test started may be stopped) a guard refuses to start a
process (subprocess, os.fork, os.posix_spawn, os.system, os.exec*, multiprocessing) or to open an
LCM bus other than `memq://`: the test fails naming the call. So the unit lane starts no process
whichever command runs it, and a test that needs one has to be marked `integration`.
"""
from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import Callable, Optional

import pytest

pytest_plugins = ["pytester"]  # tests/unit/test_lanes.py collects small trees under these rules

TESTS = Path(__file__).resolve().parent
LANES = ("unit", "integration")
FOLDER_LANES = {  # tests/<folder> -> the lane of its tests that carry no lane marker
    "unit": "unit",
    "scenario": "integration",
    "bus": "integration",
    "links": "integration",
    "viz": "integration",
}


def lane_of(item: pytest.Item) -> str:
    """The lane of a collected test (see the module docstring); a usage error if it has none or two."""
    marked = {m.name for m in item.iter_markers() if m.name in LANES}
    if len(marked) == 2:
        raise pytest.UsageError(f"{item.nodeid}: marked both unit and integration: give it one lane (a test "
                                f"marked otherwise than its module's pytestmark belongs in another file)")
    if marked:
        return marked.pop()
    try:
        folder = Path(item.path).resolve().relative_to(TESTS).parts[0]
    except (ValueError, IndexError):
        folder = ""
    if folder not in FOLDER_LANES:
        raise pytest.UsageError(f"{item.nodeid}: tests/{folder} has no lane: add it to FOLDER_LANES in "
                                f"tests/conftest.py, or mark its tests unit or integration")
    return FOLDER_LANES[folder]


@pytest.hookimpl(tryfirst=True)  # before `-m` deselects by marker
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        lane = lane_of(item)
        if item.get_closest_marker(lane) is None:
            item.add_marker(lane)


# ------------------------------------------------------------------------------ the unit-lane guard

class ProcessGuard:
    """Replaces the ways to start a process or join a network bus with calls that fail the test
    (pytest.fail raises an exception no `except Exception` of the code under test swallows; a
    refusal is also remembered, so a test that catches even that still fails)."""

    def __init__(self, nodeid: str) -> None:
        self.nodeid = nodeid
        self.refused: list[str] = []
        self._saved: list[tuple[object, str, object]] = []

    def refuse(self, what: str) -> None:
        message = (f"{self.nodeid} is in the unit lane, which starts no process and joins no bus, but it "
                   f"called {what}: mark it integration (tests/conftest.py)")
        self.refused.append(message)
        pytest.fail(message, pytrace=True)

    def _replace(self, owner: object, name: str, make: Callable[[object], object]) -> None:
        original = getattr(owner, name, None)
        if original is None:
            return
        self._saved.append((owner, name, original))
        setattr(owner, name, make(original))

    def _refusing(self, label: str) -> Callable[[object], object]:
        def make(original):
            def refused(*args, **kwargs):
                shown = ", ".join(repr(a)[:200] for a in args[:2])
                self.refuse(f"{label}({shown})")
            return refused
        return make

    def install(self) -> None:
        import _posixsubprocess

        def execute_child(original):
            def refused(popen, args, *rest, **kwargs):
                self.refuse(f"subprocess.Popen({args!r:.300})")
            return refused
        self._replace(subprocess.Popen, "_execute_child", execute_child)  # run, call, check_output, Popen
        self._replace(_posixsubprocess, "fork_exec", self._refusing("_posixsubprocess.fork_exec"))  # multiprocessing
        for name in ("fork", "forkpty", "posix_spawn", "posix_spawnp", "system", "execv", "execve"):
            self._replace(os, name, self._refusing(f"os.{name}"))  # os.spawn*, os.exec*p, pty, os.popen go by these
        try:
            import lcm
        except ImportError:
            return
        guard = self

        def guarded_lcm(original):
            class UnitLaneLCM(original):
                """lcm.LCM on memq:// only: an in-process queue, no socket."""

                def __init__(self, url: Optional[str] = None, *args, **kwargs) -> None:
                    target = url or os.environ.get("LCM_DEFAULT_URL") or "udpm:// (LCM's default)"
                    if not str(target).startswith("memq://"):
                        guard.refuse(f"lcm.LCM({target!r})")
                    super().__init__(*((url,) if url is not None else ()), *args, **kwargs)
            UnitLaneLCM.__name__ = UnitLaneLCM.__qualname__ = "LCM"
            return UnitLaneLCM
        self._replace(lcm, "LCM", guarded_lcm)

    def uninstall(self) -> None:
        while self._saved:
            owner, name, original = self._saved.pop()
            setattr(owner, name, original)


def _guarded(item: pytest.Item):
    """Runs one phase of a test (set-up or call) under the guard if the test is a unit test."""
    if item.get_closest_marker("unit") is None:
        return (yield)
    guard = ProcessGuard(item.nodeid)
    guard.install()
    try:
        result = yield
    finally:
        guard.uninstall()
    if guard.refused:  # the code under test caught the failure: the test fails all the same
        pytest.fail(guard.refused[0], pytrace=False)
    return result


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item: pytest.Item):
    return (yield from _guarded(item))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item: pytest.Item):
    return (yield from _guarded(item))
