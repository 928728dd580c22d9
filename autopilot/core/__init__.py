"""Pure control core of the autopilot (no LCM, no I/O): PID, reference models, thrust
allocation, guidance and the per-period Autopilot that composes them.

`make setup` compiles these modules with mypyc (scripts/compile_autopilot_core.py): the same
typed sources as C extension modules, built against the compiled pure modules of auvbus (`Nav`,
`Reference`, `wrap_angle`, the contract's constants), which the same build compiles as their own
group. They take a control step from about 28 us to about 5 us (`make bench`, replaying a run's
navigation), and they suffer less than the interpreter when the plant has pushed the working set
out of the CPU's caches between ticks. For mypyc's sake the per-period values are plain classes
(a dataclass's generated __init__ would run interpreted) and module constants are Final.

The extension modules are used only while they were built from the sources as they are now, this
package's and auvbus's, and auvbus's compiled modules run too (`COMPILED`, auvbus.compiled_guard:
RECORD holds the digests of the sources they were built from). After an edit, or with
AUVSIM_CORE_SOURCES=1 in the environment, the sources are loaded instead (after an edit with a
note on stderr), so an edit is never shadowed by an older build.
"""
from __future__ import annotations

import os
from pathlib import Path

import auvbus
from auvbus.compiled_guard import SOURCES_ENV, CompiledModules

COMPILED = CompiledModules(__name__, os.path.dirname(os.path.abspath(__file__)),
                           ("pid", "reference_models", "guidance", "allocation", "autopilot"),
                           built_against=(auvbus.COMPILED,))
COMPILED_MODULES = COMPILED.modules
RECORD = Path(COMPILED.record)  # {module: sha256 of its source} of the compiled build, auvbus's with them
source_digests = COMPILED.source_digests
built_from = COMPILED.built_from

STATE = COMPILED.state  # "compiled", "sources" (none built, or AUVSIM_CORE_SOURCES=1) or "stale"
COMPILED.install()

__all__ = ["COMPILED", "COMPILED_MODULES", "RECORD", "SOURCES_ENV", "STATE", "built_from", "source_digests"]
