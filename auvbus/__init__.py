"""The bus library: what every process of a run shares about the LCM bus, below all of them
(lcmtypes -> auvbus -> process cores -> process nodes; docs/bus.md, docs/layout.md).

Pure modules (no LCM; the process cores may import them):
- `angles`: `wrap_angle`, the one angle wrapping of the tree.
- `contract`: the constants of the generated LCM types (nav_t VALID_* bits, autopilot_reference_t
  MODE_* and HEADING_* as `Mode` and `HeadingPolicy`, mission_status_t PHASE_* as `Phase`),
  taken from the types, never retyped.
- `values`: `Nav` and `Reference`, navigation and reference as the cores see them.
- `channels`: the channel names, the default LCM URL and `BusConfig`. The URL is defined once,
  in lcmtypes/default_lcm_url.txt, which CMake reads for the C++ programs and this package at
  import.
- `runid`: the run id rules (`run_id_accepted`, the environment variable, the range).
- `cli`: the bus command-line options, the participant's parser and JSON config.
- `compiled_guard`: the rule for modules compiled with mypyc (used only while they were built from
  the sources as they are), for `angles`, `contract` and `values` here and for the autopilot core.

On LCM:
- `participant`: `LockstepParticipant` (the lockstep loop on the plant's clock, heartbeats, the
  handshake, the run id) and `Latched` (inputs from earlier ticks only).
- `eventlog`: reading a run's event log (`iter_events`, `read_log` and its filters of messages
  that are not the run's, `raw_channel`, `CHANNEL_TYPES`).

`make setup` compiles `angles`, `contract` and `values` with mypyc (the autopilot's compiled core
works on them every control period; scripts/compile_autopilot_core.py): `COMPILED` loads their
sources instead while the extension modules were built from other sources, or with
AUVSIM_CORE_SOURCES=1. Both run the same; the other processes work with either.

This file imports only `compiled_guard` (no LCM, and it reads no file at import).
"""
import os as _os

from .compiled_guard import CompiledModules as _CompiledModules

COMPILED = _CompiledModules(__name__, _os.path.dirname(_os.path.abspath(__file__)), ("angles", "contract", "values"))
COMPILED.install()
