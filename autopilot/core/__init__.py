"""Pure control core of the autopilot (no LCM, no I/O): PID, reference models, thrust
allocation, guidance and the per-period Autopilot that composes them.

`make setup` compiles these modules with mypyc (scripts/compile_autopilot_core.py): the same
typed sources as C extension modules. They take a control step from about 28 us to about 5 us
(`make bench`, replaying a run's navigation), and they suffer less than the interpreter when the
plant has pushed the working set out of the CPU's caches between ticks. For mypyc's sake the
per-period values are plain classes (a dataclass's generated __init__ would run interpreted) and
module constants are Final. The extension modules are used only while they were built
from the sources as they are now (RECORD holds the sources' digests); after an edit the sources
are loaded until the next `make setup`, with a note on stderr, so an edit is never shadowed.
"""
from __future__ import annotations

import hashlib
import importlib.util
import json
import sys
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path

COMPILED_MODULES = ("angles", "pid", "reference_models", "guidance", "allocation", "autopilot")
_HERE = Path(__file__).resolve().parent
RECORD = _HERE / "compiled.json"  # {module: sha256 of its source} of the compiled build


def source_digests() -> dict[str, str]:
    return {name: hashlib.sha256((_HERE / f"{name}.py").read_bytes()).hexdigest() for name in COMPILED_MODULES}


def _has_extension(name: str) -> bool:
    return any((_HERE / f"{name}{suffix}").exists() for suffix in EXTENSION_SUFFIXES)


def _compiled_state() -> str:
    if not any(_has_extension(name) for name in COMPILED_MODULES):
        return "sources"
    try:
        built = json.loads(RECORD.read_text())
    except (OSError, ValueError):
        built = None
    if built == source_digests() and all(_has_extension(name) for name in COMPILED_MODULES):
        return "compiled"
    return "stale"


class _SourceFinder:
    """Finds the core's modules as sources, ahead of their stale extension modules (and says so
    once, when the first is imported)."""

    noted = False

    @classmethod
    def find_spec(cls, fullname: str, path=None, target=None):
        package, _, name = fullname.rpartition(".")
        if package != __name__ or name not in COMPILED_MODULES:
            return None
        if not cls.noted:
            cls.noted = True
            print("autopilot.core: the compiled modules were built from other sources; running the sources "
                  "(`make setup` compiles them again)", file=sys.stderr)
        return importlib.util.spec_from_file_location(fullname, _HERE / f"{name}.py")


STATE = _compiled_state()  # "compiled", "sources" (none built) or "stale" (built from other sources)
COMPILED = STATE == "compiled"
if STATE == "stale":
    sys.meta_path.insert(0, _SourceFinder)
