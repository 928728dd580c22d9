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

On LCM:
- `participant`: `LockstepParticipant` (the lockstep loop on the plant's clock, heartbeats, the
  handshake, the run id) and `Latched` (inputs from earlier ticks only).
- `eventlog`: reading a run's event log (`iter_events`, `read_log` and its filters of messages
  that are not the run's, `raw_channel`, `CHANNEL_TYPES`).

This file imports nothing, so importing a pure module loads no LCM.
"""
