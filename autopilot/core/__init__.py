"""Pure control core of the autopilot (no LCM, no I/O): PID, reference models, thrust
allocation, guidance and the per-period Autopilot that composes them.

`make setup` compiles these modules with mypyc (scripts/compile_autopilot_core.py): the same
typed sources as C extension modules. They take a control step from about 28 us to about 5 us
(`make bench`, replaying a run's navigation), and they suffer less than the interpreter when the
plant has pushed the working set out of the CPU's caches between ticks. For mypyc's sake the
per-period values are plain classes (a dataclass's generated __init__ would run interpreted) and
module constants are Final.

The extension modules are used only while they were built from the sources as they are now
(RECORD holds the digests of the sources they were built from): after an edit, or with
AUVSIM_CORE_SOURCES=1 in the environment, the sources are loaded instead (after an edit with a
note on stderr), so an edit is never shadowed by an older build.
"""
from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import sys
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path

COMPILED_MODULES = ("pid", "reference_models", "guidance", "allocation", "autopilot")
_GROUP_LIBRARY = "compiled__mypyc"  # the shared library of mypyc's group "autopilot.core.compiled"
_HERE = Path(__file__).resolve().parent
RECORD = _HERE / "compiled.json"  # {module: sha256 of its source} of the compiled build
SOURCES_ENV = "AUVSIM_CORE_SOURCES"  # "1": run the sources even when the compiled modules are fresh


def source_digests() -> dict[str, str]:
    return {name: hashlib.sha256((_HERE / f"{name}.py").read_bytes()).hexdigest() for name in COMPILED_MODULES}


def _has_extension(name: str) -> bool:
    return any((_HERE / f"{name}{suffix}").exists() for suffix in EXTENSION_SUFFIXES)


def built_from(digests: dict[str, str]) -> bool:
    """Whether every extension module is there and was built from sources with these digests."""
    try:
        built = json.loads(RECORD.read_text())
    except (OSError, ValueError):
        return False
    return built == digests and all(_has_extension(name) for name in (*COMPILED_MODULES, _GROUP_LIBRARY))


def _compiled_state() -> str:
    if os.environ.get(SOURCES_ENV) == "1":
        return "sources"
    if built_from(source_digests()):
        return "compiled"
    if not any(_has_extension(name) for name in (*COMPILED_MODULES, _GROUP_LIBRARY)):
        return "sources"  # never compiled: nothing to bypass
    return "stale"


class _SourceFinder:
    """Finds the core's modules as sources, ahead of their extension modules (and, when those are
    stale, says so once, when the first is imported)."""

    note = False

    @classmethod
    def find_spec(cls, fullname: str, path=None, target=None):
        package, _, name = fullname.rpartition(".")
        if package != __name__ or name not in COMPILED_MODULES:
            return None
        if cls.note:
            cls.note = False
            print("autopilot.core: the compiled modules were built from other sources; running the sources "
                  "(`make setup` compiles them again)", file=sys.stderr)
        return importlib.util.spec_from_file_location(fullname, _HERE / f"{name}.py")


STATE = _compiled_state()  # "compiled", "sources" (none built, or AUVSIM_CORE_SOURCES=1) or "stale"
if STATE != "compiled":
    _SourceFinder.note = STATE == "stale"
    sys.meta_path.insert(0, _SourceFinder)
