"""The test lanes (tests/conftest.py): the unit lane's guard refuses every way to start a process
or join a network bus, it is on while a unit test runs and off in the integration lane, and the
lane rules (folder, markers, --strict-markers) fail a collection they cannot place."""
from __future__ import annotations

import importlib.util
import multiprocessing
import os
import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parents[1]
EXECUTE_CHILD_AT_IMPORT = subprocess.Popen._execute_child  # collection runs outside any test: unguarded


def _lanes():
    """tests/conftest.py as a module of its own (the name `conftest` belongs to whichever folder's
    conftest pytest imported last)."""
    spec = importlib.util.spec_from_file_location("tests_lanes", TESTS / "conftest.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _fork_and_exit() -> None:
    if os.fork() == 0:  # should the guard let it through: the child leaves at once
        os._exit(0)
    os.wait()


def _spawn_true() -> None:
    pid = os.posix_spawn("/bin/true", ["true"], dict(os.environ))
    os.waitpid(pid, 0)


def _multiprocessing(method: str) -> None:
    process = multiprocessing.get_context(method).Process(target=int)
    process.start()
    process.join(10)


def _lcm(url):
    import lcm
    return lcm.LCM(url) if url else lcm.LCM()


STARTS = {
    "subprocess.run": lambda: subprocess.run(["true"], timeout=10),
    "subprocess.Popen": lambda: subprocess.Popen(["true"]).wait(10),
    "os.fork": _fork_and_exit,
    "os.posix_spawn": _spawn_true,
    "os.system": lambda: os.system("true"),
    "os.popen": lambda: os.popen("true").close(),
    "multiprocessing fork": lambda: _multiprocessing("fork"),
    "multiprocessing spawn": lambda: _multiprocessing("spawn"),
    "lcm udpm": lambda: _lcm("udpm://239.255.76.67:7667?ttl=0"),
}


@pytest.mark.parametrize("start", STARTS)
def test_the_guard_refuses_to_start_a_process_or_a_bus(start, monkeypatch):
    guard = _lanes().ProcessGuard(f"probe[{start}]")
    guard.install()
    try:
        with pytest.raises(pytest.fail.Exception, match=r"probe\[.*\] is in the unit lane.*mark it integration"):
            STARTS[start]()
    finally:
        guard.uninstall()
    assert len(guard.refused) == 1, guard.refused


def test_the_guard_refuses_lcms_default_url(monkeypatch):
    monkeypatch.delenv("LCM_DEFAULT_URL", raising=False)
    guard = _lanes().ProcessGuard("probe")
    guard.install()
    try:
        with pytest.raises(pytest.fail.Exception, match=r"lcm\.LCM\(.udpm://"):
            _lcm(None)
    finally:
        guard.uninstall()


def test_the_guard_lets_the_in_process_bus_through():
    import lcm
    guard = _lanes().ProcessGuard("probe")
    guard.install()
    try:
        lc = lcm.LCM("memq://")
        lc.publish("PROBE", b"x")
        assert isinstance(lc, lcm.LCM)
    finally:
        guard.uninstall()
    assert guard.refused == []


def test_the_guard_is_on_while_a_unit_test_runs():
    assert subprocess.Popen._execute_child is not EXECUTE_CHILD_AT_IMPORT
    assert os.fork.__qualname__.startswith("ProcessGuard")


@pytest.mark.integration
def test_the_guard_is_off_in_the_integration_lane():
    """Marked integration though it starts nothing: it shows that lane runs unguarded."""
    assert subprocess.Popen._execute_child is EXECUTE_CHILD_AT_IMPORT
    assert not os.fork.__qualname__.startswith("ProcessGuard")


def test_every_folder_of_tests_has_a_lane():
    folders = {p.name for p in TESTS.iterdir() if p.is_dir() and any(p.glob("test_*.py"))}
    assert folders == set(_lanes().FOLDER_LANES), "a folder of tests without a lane, or a lane without a folder"


def _pytest(pytester, files: dict[str, str], *args: str):
    """Runs pytest ARGS on a small tree laid out as tests/ is, under this suite's conftest.py and
    pytest configuration, in this process."""
    pytester.makefile(".toml", pyproject=(TESTS.parent / "pyproject.toml").read_text())
    tests = pytester.path / "tests"
    tests.mkdir(exist_ok=True)
    (tests / "conftest.py").write_text((TESTS / "conftest.py").read_text())
    for name, text in files.items():
        path = tests / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return pytester.runpytest_inprocess("-q", "-p", "no:cacheprovider", *args)


def _collect(pytester, files: dict[str, str], *args: str):
    return _pytest(pytester, files, "--collect-only", *args)


def test_a_test_takes_its_folders_lane_unless_it_is_marked(pytester):
    files = {"unit/test_a.py": "import pytest\ndef test_pure(): pass\n"
                               "@pytest.mark.integration\ndef test_starts(): pass\n",
             "scenario/test_b.py": "import pytest\ndef test_run(): pass\n"
                                   "@pytest.mark.unit\ndef test_check(): pass\n"}
    result = _collect(pytester, files, "-m", "unit")
    result.stdout.fnmatch_lines(["tests/scenario/test_b.py::test_check", "tests/unit/test_a.py::test_pure",
                                 "2/4 tests collected (2 deselected)*"])
    result = _collect(pytester, files, "-m", "integration")
    result.stdout.fnmatch_lines(["tests/scenario/test_b.py::test_run", "tests/unit/test_a.py::test_starts",
                                 "2/4 tests collected (2 deselected)*"])


@pytest.mark.parametrize("files, message", [
    ({"unit/test_a.py": "import pytest\npytestmark = pytest.mark.unit\n"
                        "@pytest.mark.integration\ndef test_both(): pass\n"}, "*marked both unit and integration*"),
    ({"elsewhere/test_a.py": "def test_x(): pass\n"}, "*tests/elsewhere has no lane*"),
    ({"unit/test_a.py": "import pytest\n@pytest.mark.integraton\ndef test_typo(): pass\n"},
     "*'integraton' not found in `markers` configuration option*"),
], ids=["both_lanes", "folder_without_a_lane", "misspelt_marker"])
def test_a_test_the_lanes_cannot_place_fails_the_collection(pytester, files, message):
    result = _collect(pytester, files)
    assert result.ret != pytest.ExitCode.OK
    (result.stdout.fnmatch_lines if "integraton" in message else result.stderr.fnmatch_lines)([message])


def test_a_unit_test_that_swallows_the_refusal_fails_all_the_same(pytester):
    files = {"unit/test_a.py": "import subprocess\n"
                               "def test_hides():\n"
                               "    try:\n"
                               "        subprocess.run(['true'])\n"
                               "    except BaseException:\n"
                               "        pass\n"}
    result = _pytest(pytester, files)
    result.assert_outcomes(failed=1)
    result.stdout.re_match_lines([r".*test_hides is in the unit lane.*subprocess\.Popen\(\['true'\]\).*"])
