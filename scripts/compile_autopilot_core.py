"""Compiles the autopilot's control core (autopilot/core) and the pure modules of the bus library
it works on every control period (auvbus: angles, contract, values) to C extension modules with
mypyc, in one build of two groups: "auvbus.compiled" and "autopilot.core.compiled", each with its
shared library in its package, the core's compiled against auvbus's native classes.

The sources stay the one implementation: mypyc compiles the same typed Python, and each package
loads its sources instead of extension modules built from other sources (auvbus.compiled_guard).
The extension modules land next to the sources (not tracked), their C code and objects under
build/mypyc; each replaces the one before by a rename, so a running process keeps the library it
loaded. `make setup` runs this every time; it does nothing while both groups are there and were
built from the sources as they are. A type error fails the build with mypy's message, as a
compile error of the plant would.

    python scripts/compile_autopilot_core.py
"""
from __future__ import annotations

import json
import os
import sys
import sysconfig
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BUILD = Path("build/mypyc")  # C code, objects and built libraries, relative to the repository


def main() -> int:
    os.chdir(REPO)  # mypyc and setuptools work with paths relative to the repository
    sys.path.insert(0, str(REPO))
    import auvbus
    import autopilot.core

    groups = (auvbus.COMPILED, autopilot.core.COMPILED)  # the core is built against auvbus's group
    digests = [group.source_digests() for group in groups]  # of the sources as mypyc is about to read them
    if all(group.built_from(d) for group, d in zip(groups, digests)):
        return 0
    from mypyc.build import mypycify
    from setuptools import setup

    for group in groups:  # until the build succeeds, the sources are what runs
        Path(group.record).unlink(missing_ok=True)
    sources = [[os.path.relpath(path, REPO) for path in group.source_paths()] for group in groups]
    extensions = mypycify([path for paths in sources for path in paths], opt_level="3", target_dir=str(BUILD / "c"),
                          separate=[(paths, group.group) for paths, group in zip(sources, groups)])
    setup(name="autopilot-core", ext_modules=extensions,
          script_args=["--quiet", "build_ext", "--build-temp", str(BUILD / "temp"), "--build-lib", str(BUILD / "lib")])
    if [group.source_digests() for group in groups] != digests:
        print("a source of the autopilot core or of auvbus changed during its build: run `make setup` again",
              file=sys.stderr)
        return 1
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    for extension in extensions:  # e.g. auvbus.values, auvbus.compiled__mypyc
        relative = Path(*extension.name.split(".")).with_suffix("")
        built, installed = BUILD / "lib" / f"{relative}{suffix}", Path(f"{relative}{suffix}")
        _replace(installed, built.read_bytes())
    for group, group_digests in zip(groups, digests):
        _replace(Path(group.record), (json.dumps(group_digests, indent=1) + "\n").encode())
        print(f"compiled {group.package} ({', '.join(group.modules)}) with mypyc")
    return 0


def _replace(path: Path, data: bytes) -> None:
    """Writes `path` anew by a rename: a process that has loaded the file before keeps it."""
    temporary = path.with_name(f".{path.name}.new")
    temporary.write_bytes(data)
    os.chmod(temporary, 0o755 if path.suffix == ".so" else 0o644)
    os.replace(temporary, path)


if __name__ == "__main__":
    sys.exit(main())
