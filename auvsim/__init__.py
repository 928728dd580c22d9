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
    from auvsim.schema import ResolvedScenario


def run_scenario(path_or_resolved: Union[str, Path, "ResolvedScenario"], runs_dir: Union[str, Path] = "runs",
                 **options) -> "RunResult":
    """Runs one scenario into a new folder under `runs_dir`, as `auvsim run` does; returns
    RunResult(run_dir, status ('ok' or 'failed'), reason, metrics: the metrics.json mapping).

    `path_or_resolved`: a scenario file, validated first (auvsim.schema.ScenarioError for a bad
    one), or a scenario already resolved (auvsim.schema.ResolvedScenario: a sweep's variant, say),
    run as it is. `options` are auvsim.launcher.RunOptions fields: lcm_url, channel_prefix,
    wall_timeout_s, quiet, recorder ('after', 'live', 'none'), spawn_viewer, plots (False: no
    summary plot), claim_wait_s (a lockstep run on one CPU waits up to this long for a free one;
    auvsim.launcher.RunCancelled when stop_file appears or a signal comes first), stop_file,
    started_file (touched once the run holds its CPU and starts). Raises auvsim.launcher.RunRefused for a run that cannot start. Nothing was
    started when either is raised."""
    from auvsim.launcher import Launcher, RunOptions
    from auvsim.schema import ResolvedScenario, load_scenario
    if isinstance(path_or_resolved, ResolvedScenario):
        resolved = path_or_resolved
    elif isinstance(path_or_resolved, (str, Path)):
        resolved = load_scenario(str(path_or_resolved))
    else:
        raise TypeError(f"run_scenario: expected a scenario file (str or Path) or an auvsim.schema.ResolvedScenario, "
                        f"got {type(path_or_resolved).__name__}")
    return Launcher(resolved, RunOptions(runs_dir=Path(runs_dir), **options)).run()
