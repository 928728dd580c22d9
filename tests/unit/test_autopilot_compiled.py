"""The compiled control core and the compiled pure modules of auvbus it is built against (mypyc,
`make setup`): they are what runs, the core computes what the sources compute, and an edited
source, the core's or auvbus's, is run instead of the extension modules built before the edit."""

import importlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import autopilot.core
import auvbus
from autopilot.core import COMPILED_MODULES

REPO = Path(__file__).resolve().parents[2]
PROBE = ("import autopilot.core as core, autopilot.core.guidance as g, autopilot.core.allocation as a; "
         "print(core.STATE, g.__file__, a.__file__)")
BUS_PROBE = ("import auvbus, auvbus.values as v, auvbus.angles as angles; "  # as the planner, viz, links import it
             "print(auvbus.COMPILED.state, v.__file__, angles.__file__)")


def _probe(root: Path, probe: str = PROBE, **env: str) -> tuple[list[str], str]:
    out = subprocess.run([sys.executable, "-c", probe], cwd=root, capture_output=True, text=True, timeout=60,
                         check=True, env={**os.environ, **env})
    return out.stdout.split(), out.stderr


def _copy_package(tmp_path: Path) -> Path:
    """The autopilot and auvbus with their extension modules, in a folder the probes run in."""
    for package in ("autopilot", "auvbus"):
        shutil.copytree(REPO / package, tmp_path / package, ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path / "autopilot" / "core"


def test_the_tests_run_the_compiled_core():
    """`make test` compiles the core before the tests: these tests exercise the modules that run."""
    assert autopilot.core.STATE == "compiled", "the control core is not compiled from these sources: run `make setup`"
    assert auvbus.COMPILED.state == "compiled"
    for name in (*(f"autopilot.core.{name}" for name in COMPILED_MODULES),
                 *(f"auvbus.{name}" for name in auvbus.COMPILED.modules)):
        module = importlib.import_module(name)
        assert not module.__file__.endswith(".py"), module.__file__


@pytest.mark.integration  # starts interpreters
def test_an_edited_source_runs_instead_of_its_stale_extension_module(tmp_path):
    core = _copy_package(tmp_path)
    (state, guidance, allocation), stderr = _probe(tmp_path)
    assert state == "compiled" and not guidance.endswith(".py") and stderr == ""

    with (core / "guidance.py").open("a") as f:
        f.write("\n# an edit made after the last compile\n")
    (state, guidance, allocation), stderr = _probe(tmp_path)
    assert state == "stale"
    assert guidance == str(core / "guidance.py") and allocation == str(core / "allocation.py")  # all of them
    assert "make setup" in stderr


@pytest.mark.integration  # starts interpreters
def test_an_edited_auvbus_source_runs_auvbus_and_the_core_from_sources(tmp_path):
    """The compiled core works on auvbus's native classes: it runs only over the compiled auvbus
    it was built against. One note on stderr, in the autopilot and in a process without it."""
    core = _copy_package(tmp_path)
    (state, values, angles), stderr = _probe(tmp_path, BUS_PROBE)
    assert state == "compiled" and not values.endswith(".py") and not angles.endswith(".py") and stderr == ""

    with (tmp_path / "auvbus" / "values.py").open("a") as f:
        f.write("\n# an edit made after the last compile\n")
    (state, values, angles), stderr = _probe(tmp_path, BUS_PROBE)
    assert state == "stale" and values == str(tmp_path / "auvbus" / "values.py") and angles.endswith(".py")
    assert stderr.count("make setup") == 1 and "auvbus.values" in stderr
    (state, guidance, allocation), stderr = _probe(tmp_path)
    assert state == "stale" and guidance == str(core / "guidance.py") and allocation.endswith(".py")
    assert stderr.count("make setup") == 1 and "auvbus.values" in stderr


@pytest.mark.integration  # starts interpreters
def test_the_core_does_not_run_over_auvbus_sources(tmp_path):
    """auvbus's shared library gone: auvbus runs its sources, and so the core, fresh as it is, too."""
    core = _copy_package(tmp_path)
    (library,) = (tmp_path / "auvbus").glob("compiled__mypyc.*")
    library.unlink()
    (state, guidance, _), stderr = _probe(tmp_path)
    assert state == "stale" and guidance == str(core / "guidance.py")
    assert stderr.count("make setup") == 1 and "auvbus" in stderr
    (state, values, _), stderr = _probe(tmp_path, BUS_PROBE)
    assert state == "stale" and values.endswith(".py")


@pytest.mark.integration  # starts an interpreter
def test_importing_auvbus_reads_no_record():
    """The state is decided at the first import of a compiled module: `import auvbus` alone (as
    every process does) hashes nothing and loads neither hashlib nor json."""
    out = subprocess.run([sys.executable, "-c", "import sys, auvbus; print(auvbus.COMPILED._state, "
                          "'hashlib' in sys.modules, 'json' in sys.modules)"],
                         cwd=REPO, capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.split() == ["None", "False", "False"]


@pytest.mark.integration  # starts interpreters
def test_a_missing_record_means_the_extension_modules_are_not_trusted(tmp_path):
    """The record is written only after a build succeeded: a build that failed half way leaves none."""
    core = _copy_package(tmp_path)
    (core / "compiled.json").unlink()
    (state, guidance, _), _ = _probe(tmp_path)
    assert state == "stale" and guidance.endswith(".py")


@pytest.mark.integration  # starts interpreters
def test_a_missing_shared_library_means_the_extension_modules_are_not_trusted(tmp_path):
    """mypyc puts the compiled code of all the modules in one shared library beside them."""
    core = _copy_package(tmp_path)
    (library,) = core.glob("compiled__mypyc.*")
    library.unlink()
    (state, guidance, _), stderr = _probe(tmp_path)
    assert state == "stale" and guidance.endswith(".py") and "make setup" in stderr


@pytest.mark.integration  # starts interpreters
def test_asking_for_the_sources_runs_them_without_a_note(tmp_path):
    _copy_package(tmp_path)
    (state, guidance, _), stderr = _probe(tmp_path, AUVSIM_CORE_SOURCES="1")
    assert state == "sources" and guidance.endswith(".py") and stderr == ""
    (state, values, angles), stderr = _probe(tmp_path, BUS_PROBE, AUVSIM_CORE_SOURCES="1")
    assert state == "sources" and values.endswith(".py") and angles.endswith(".py") and stderr == ""


@pytest.mark.integration  # starts interpreters
def test_the_compiled_core_computes_what_the_sources_compute():
    """6000 control periods on both shipped thruster layouts, every mode and reference model, a nav
    delay, a command period, cleared valid bits and saturated thrusters (tests/unit/core_sequence.py):
    the outputs' repr is the same to the last digit."""
    def run(**env: str) -> list[str]:
        out = subprocess.run([sys.executable, str(REPO / "tests" / "unit" / "core_sequence.py")], cwd=REPO,
                             capture_output=True, text=True, timeout=120, check=True, env={**os.environ, **env})
        return out.stdout.split()

    compiled, sources = run(), run(AUVSIM_CORE_SOURCES="1")
    assert compiled[0] == "compiled" and sources[0] == "sources"
    assert compiled[1] == sources[1]


def test_the_record_holds_the_digests_of_the_compiled_sources():
    """The core's record names auvbus's sources too: the core was compiled against them."""
    for package, group in (("autopilot/core", autopilot.core.COMPILED), ("auvbus", auvbus.COMPILED)):
        record_path = REPO / package / "compiled.json"
        assert record_path.exists(), f"{package} is not compiled: run `make setup`"
        assert json.loads(record_path.read_text()) == group.source_digests()
    assert {f"auvbus.{name}" for name in auvbus.COMPILED.modules} < autopilot.core.source_digests().keys()
