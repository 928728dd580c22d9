"""The compiled control core (mypyc, `make setup`): it is what runs, it computes what the sources
compute, and an edited source is run instead of the extension module built before the edit."""

import importlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import autopilot.core
from autopilot.core import COMPILED_MODULES

REPO = Path(__file__).resolve().parents[2]
PROBE = ("import autopilot.core as core, autopilot.core.guidance as g, autopilot.core.allocation as a; "
         "print(core.STATE, g.__file__, a.__file__)")


def _probe(root: Path, **env: str) -> tuple[list[str], str]:
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=root, capture_output=True, text=True, timeout=60,
                         check=True, env={**os.environ, **env})
    return out.stdout.split(), out.stderr


def _copy_package(tmp_path: Path) -> Path:
    shutil.copytree(REPO / "autopilot", tmp_path / "autopilot", ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path / "autopilot" / "core"


def test_the_tests_run_the_compiled_core():
    """`make test` compiles the core before the tests: these tests exercise the modules that run."""
    assert autopilot.core.STATE == "compiled", "the control core is not compiled from these sources: run `make setup`"
    for name in COMPILED_MODULES:
        module = importlib.import_module(f"autopilot.core.{name}")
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
    record_path = REPO / "autopilot" / "core" / "compiled.json"
    assert record_path.exists(), "the control core is not compiled: run `make setup`"
    assert json.loads(record_path.read_text()) == autopilot.core.source_digests()
