"""Compiles the autopilot's control core (autopilot/core) to C extension modules with mypyc.

The sources stay the one implementation: mypyc compiles the same typed Python, and
`autopilot.core` loads the sources instead of extension modules built from other sources (see
its docstring). The extension modules land next to the sources (not tracked), their C code and
objects under build/mypyc. `make setup` runs this when a core source changes.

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
    from setuptools import setup
    from mypyc.build import mypycify

    from autopilot.core import COMPILED_MODULES, RECORD, source_digests

    RECORD.unlink(missing_ok=True)  # until the build succeeds, the sources are what runs
    sources = [f"autopilot/core/{name}.py" for name in COMPILED_MODULES]
    setup(name="autopilot-core", ext_modules=mypycify(sources, group_name="autopilot.core.compiled", opt_level="3",
                                                       target_dir="build/mypyc/c"),
          script_args=["--quiet", "build_ext", "--inplace", "--build-temp", "build/mypyc/temp",
                       "--build-lib", "build/mypyc/lib"])
    RECORD.write_text(json.dumps(source_digests(), indent=1) + "\n")
    print(f"compiled the autopilot core ({', '.join(COMPILED_MODULES)}) with mypyc")
    return 0


if __name__ == "__main__":
    sys.exit(main())
