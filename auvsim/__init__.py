"""auvsim: launcher, scenario schema and shared bus helpers of the AUV mission simulator.

From Python (docs/running.md, *From Python*)::

    import auvsim
    result = auvsim.run_scenario("scenarios/open_loop_sway.yaml", runs_dir="runs", quiet=True)
    result.status, result.reason, result.run_dir, result.metrics["sim_time_s"]

A run started so leaves its caller as it was: the run's processes get a private network
namespace of their own, the caller's namespaces, threads, signal handlers and folder do not change.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Union

if TYPE_CHECKING:  # the launcher imports the LCM bindings: only when a run is asked for
    from auvsim.launcher import RunResult


def run_scenario(path: Union[str, Path], runs_dir: Union[str, Path] = "runs", **options) -> "RunResult":
    """Validates and runs one scenario file into a new folder under `runs_dir`, as `auvsim run`
    does; returns RunResult(run_dir, status ('ok' or 'failed'), reason, metrics: the metrics.json
    mapping). `options` are auvsim.launcher.RunOptions fields: lcm_url, channel_prefix,
    wall_timeout_s, quiet, recorder ('after', 'live', 'none'), spawn_viewer. Raises
    auvsim.schema.ScenarioError for a bad scenario and auvsim.launcher.RunRefused for a run that
    cannot start (nothing was started in either case)."""
    from auvsim.launcher import Launcher, RunOptions
    from auvsim.schema import load_scenario
    resolved = load_scenario(str(path))
    return Launcher(resolved, RunOptions(runs_dir=Path(runs_dir), **options)).run()
