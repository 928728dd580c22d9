"""Compiles the autopilot's control core (autopilot/core) to C extension modules with mypyc.

The sources stay the one implementation: mypyc compiles the same typed Python, and
`autopilot.core` loads the sources instead of extension modules built from other sources (see
its docstring). The extension modules land next to the sources (not tracked), their C code and
objects under build/mypyc. `make setup` runs this every time; it does nothing while the
extension modules are there and were built from the sources as they are. A type error in the
core fails the build with mypy's message, as a compile error of the plant would.

    python scripts/compile_autopilot_core.py
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def main() -> int:
    os.chdir(REPO)  # mypyc and setuptools work with paths relative to the repository
    sys.path.insert(0, str(REPO))
    from autopilot.core import COMPILED_MODULES, RECORD, built_from, source_digests

    digests = source_digests()  # of the sources as mypyc is about to read them
    if built_from(digests):
        return 0
    from mypyc.build import mypycify
    from setuptools import setup

    RECORD.unlink(missing_ok=True)  # until the build succeeds, the sources are what runs
    sources = [f"autopilot/core/{name}.py" for name in COMPILED_MODULES]
    setup(name="autopilot-core", ext_modules=mypycify(sources, group_name="autopilot.core.compiled", opt_level="3",
                                                       target_dir="build/mypyc/c"),
          script_args=["--quiet", "build_ext", "--inplace", "--build-temp", "build/mypyc/temp",
                       "--build-lib", "build/mypyc/lib"])
    if source_digests() != digests:
        print("a source of the autopilot core changed during its build: run `make setup` again", file=sys.stderr)
        return 1
    RECORD.write_text(json.dumps(digests, indent=1) + "\n")
    print(f"compiled the autopilot core ({', '.join(COMPILED_MODULES)}) with mypyc")
    return 0


if __name__ == "__main__":
    sys.exit(main())
