"""Rerun's usage analytics, turned off before any Rerun code runs.

rerun-sdk 0.41 reads no environment variable that turns analytics off (its binaries know only
FORCE_RERUN_ANALYTICS, which forces them on, and CI). The documented opt-out is
`rerun analytics disable`, which writes `analytics_enabled: false` into Rerun's per-user config
(`$XDG_CONFIG_HOME/rerun/analytics.json`, else `~/.config/rerun/analytics.json`); the SDK and
every viewer read it at start-up. `disable()` removes FORCE_RERUN_ANALYTICS from this process's
environment (children inherit that), sets RERUN_ANALYTICS=0 (the variable some Rerun READMEs
document; 0.41 ignores it), and runs the bundled `rerun analytics disable` unless the config
already says disabled. It never raises: a failure is reported on stderr.
"""
from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Optional


def config_file() -> Path:
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "rerun" / "analytics.json"


def is_disabled() -> bool:
    try:
        return json.loads(config_file().read_text()).get("analytics_enabled") is False
    except (OSError, ValueError, AttributeError):
        return False


def rerun_cli() -> Optional[Path]:
    """The `rerun` binary shipped in the rerun-sdk wheel (package `rerun_cli`), found without importing Rerun."""
    spec = importlib.util.find_spec("rerun_cli")
    if spec is None or not spec.origin:
        return None
    exe = Path(spec.origin).parent / "rerun"
    return exe if exe.exists() else None


def disable() -> bool:
    """Makes sure Rerun's analytics are off for this user; True when the config says so."""
    os.environ.pop("FORCE_RERUN_ANALYTICS", None)
    os.environ["RERUN_ANALYTICS"] = "0"
    if is_disabled():
        return True
    exe = rerun_cli()
    if exe is not None:
        try:
            subprocess.run([str(exe), "analytics", "disable"], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, timeout=30, check=False)
        except (OSError, subprocess.TimeoutExpired):
            pass
    ok = is_disabled()
    if not ok:
        print(f"viz: could not turn Rerun analytics off (run `rerun analytics disable`; config {config_file()})",
              file=sys.stderr)
    return ok
