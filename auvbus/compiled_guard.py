"""The rule for modules compiled with mypyc (`make setup`, scripts/compile_autopilot_core.py): an
extension module is used only while it was built from the sources as they are now.

mypyc compiles a package's modules as one group: a small extension module per module
(`values.cpython-311-x86_64-linux-gnu.so` beside `values.py`) and the group's shared library
(`compiled__mypyc.*.so`, the compiled code of them all). After a build succeeded it writes the
group's record (`compiled.json`): the SHA-256 of every source the group was compiled from, and of
the sources of the groups it was compiled against, by module name. A package describes its
compiled modules with a `CompiledModules` and installs it as an import finder; the extension
modules are used (state "compiled") while
- the record holds the digests of the sources as they are now and every extension module is there,
- every group they were compiled against is compiled and used too (compiled code reaches into the
  native classes of those groups: it cannot run over their sources),
- and AUVSIM_CORE_SOURCES is not "1" (state "sources", silently).
Otherwise the finder loads the sources, ahead of the extension modules; when there are extension
modules that may not be used ("stale", e.g. after an edit) it says so once per process on stderr.

The state is decided at the first import of a compiled module (or when `state` is read), not when
the package is imported: importing `auvbus` reads no file.
"""
from __future__ import annotations

import os
import sys
from importlib.machinery import EXTENSION_SUFFIXES, ModuleSpec
from importlib.util import spec_from_file_location

SOURCES_ENV = "AUVSIM_CORE_SOURCES"  # "1": run the sources even where the compiled modules are fresh
RECORD_NAME = "compiled.json"
GROUP_LIBRARY = "compiled__mypyc"  # the shared library of the group "<package>.compiled", in the package
_note_given = [False]  # one note per process, however many groups are stale


class CompiledModules:
    """The modules of one package that the build compiles with mypyc, as one group, and the finder
    that loads their sources when the extension modules may not be used."""

    def __init__(self, package: str, directory: str, modules: tuple[str, ...],
                 built_against: tuple[CompiledModules, ...] = ()) -> None:
        self.package = package  # e.g. "auvbus"
        self.directory = directory  # the package's folder: sources, extension modules, record
        self.modules = modules  # module names within the package
        self.built_against = built_against  # the compiled groups these modules use
        self.group = f"{package}.compiled"  # mypyc's group name (its shared library: GROUP_LIBRARY)
        self.record = os.path.join(directory, RECORD_NAME)
        self._names = frozenset(f"{package}.{name}" for name in modules)
        self._state: str | None = None
        self._why = ""  # what makes them stale, for the note

    def source_paths(self) -> list[str]:
        return [os.path.join(self.directory, f"{name}.py") for name in self.modules]

    def source_digests(self) -> dict[str, str]:
        """{module: SHA-256 of its source} of these modules and of the groups they are built against."""
        import hashlib

        digests: dict[str, str] = {}
        for group in self.built_against:
            digests.update(group.source_digests())
        for name, path in zip(self.modules, self.source_paths()):
            with open(path, "rb") as f:
                digests[f"{self.package}.{name}"] = hashlib.sha256(f.read()).hexdigest()
        return digests

    def _missing_extensions(self) -> list[str]:
        return [name for name in (*self.modules, GROUP_LIBRARY)
                if not any(os.path.exists(os.path.join(self.directory, name + suffix)) for suffix in EXTENSION_SUFFIXES)]

    def _recorded(self) -> dict[str, str] | None:
        import json

        try:
            with open(self.record, encoding="utf-8") as f:
                return json.load(f)
        except (OSError, ValueError):
            return None

    def built_from(self, digests: dict[str, str]) -> bool:
        """Whether every extension module is there and the record holds these digests."""
        return self._recorded() == digests and not self._missing_extensions()

    @property
    def state(self) -> str:
        """"compiled", "sources" (none built, or AUVSIM_CORE_SOURCES=1) or "stale"."""
        if self._state is None:
            self._state, self._why = self._decide()
        return self._state

    def _decide(self) -> tuple[str, str]:
        if os.environ.get(SOURCES_ENV) == "1":
            return "sources", ""
        missing = self._missing_extensions()
        if len(missing) == len(self.modules) + 1:
            return "sources", ""  # never compiled: nothing to bypass
        if missing:
            return "stale", f"are incomplete (no {', '.join(missing)})"
        recorded, digests = self._recorded(), self.source_digests()
        if recorded is None:
            return "stale", "have no record of a finished build"
        changed = sorted(name for name in digests.keys() | recorded.keys() if recorded.get(name) != digests.get(name))
        if changed:
            return "stale", f"were built from other sources (changed since: {', '.join(changed)})"
        not_used = [group.package for group in self.built_against if group.state != "compiled"]
        if not_used:
            return "stale", f"were built against the compiled {', '.join(not_used)} modules, which do not run"
        return "compiled", ""

    def find_spec(self, fullname: str, path: object = None, target: object = None) -> ModuleSpec | None:
        """The source's spec for one of these modules unless they run compiled (then the usual
        finders load the extension module, which they take ahead of the source)."""
        if fullname not in self._names or self.state == "compiled":
            return None
        if self.state == "stale" and not _note_given[0]:
            _note_given[0] = True
            print(f"{self.package}: the compiled modules {self._why}; running the sources "
                  "(`make setup` compiles them again)", file=sys.stderr)
        return spec_from_file_location(fullname, os.path.join(self.directory, fullname.rpartition(".")[2] + ".py"))

    def install(self) -> None:
        """Puts the finder first, so that it is asked before the extension modules are found."""
        sys.meta_path.insert(0, self)  # type: ignore[arg-type]  # a finder by its find_spec
