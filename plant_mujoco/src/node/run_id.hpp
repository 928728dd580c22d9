// The run id (docs/bus.md, "Run id"): a nonzero nonce that the plant stamps on every SIM_CLOCK and
// that acks, thruster commands and references carry back, so that two runs on one bus, or a
// stray tool, cannot disturb each other. It protects against mistakes, not against an attacker:
// LCM has no authentication, and anyone who hears a SIM_CLOCK can copy its run id.
// Pure functions (no LCM) for the plant and the bus logger, and their unit tests.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace auvsim {

// A message's run id against ours: equal (run id 0, "untagged", is another run: a sender that
// does not carry the run id cannot join a run).
inline bool runIdAccepted(std::int64_t message_run_id, std::int64_t ours) { return message_run_id == ours; }

// A random run id in [1, 2^63 - 1] (std::random_device).
std::int64_t randomRunId();

// "--run-id" and AUVSIM_RUN_ID: a whole number in [1, 2^63 - 1], or "random" (randomRunId());
// nullopt for anything else (0, negative, beyond int64, trailing characters, empty).
std::optional<std::int64_t> parseRunId(const std::string& text);

// Whether the plant applies a thruster command (else it counts it in commands_foreign): its run
// id must be accepted, and its seq the tick being answered in lockstep (`current_seq`, the tick
// whose acks the plant waits for), or in real time neither newer than the current tick nor older
// than the newest command accepted so far (`last_accepted_seq`, -1 before the first).
bool commandAdmitted(std::int64_t run_id, std::int64_t seq, std::int64_t our_run_id, bool lockstep,
                     std::int64_t current_seq, std::int64_t last_accepted_seq);

}  // namespace auvsim
