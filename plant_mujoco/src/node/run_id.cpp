#include "node/run_id.hpp"

#include <cerrno>
#include <cstdlib>
#include <random>

namespace auvsim {

std::int64_t randomRunId() {
  std::random_device rd;
  for (;;) {
    const std::uint64_t bits = (static_cast<std::uint64_t>(rd()) << 32) ^ static_cast<std::uint64_t>(rd());
    const auto id = static_cast<std::int64_t>(bits >> 1);  // 63 bits: positive
    if (id != 0) return id;
  }
}

std::optional<std::int64_t> parseRunId(const std::string& text) {
  if (text == "random") return randomRunId();
  if (text.empty() || text[0] < '0' || text[0] > '9') return std::nullopt;  // no sign, no blanks
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (errno == ERANGE || *end != '\0' || v <= 0) return std::nullopt;
  return static_cast<std::int64_t>(v);
}

bool commandAdmitted(std::int64_t run_id, std::int64_t seq, std::int64_t our_run_id, bool lockstep,
                     std::int64_t current_seq, std::int64_t last_accepted_seq) {
  if (!runIdAccepted(run_id, our_run_id)) return false;
  if (lockstep) return seq == current_seq;
  return seq <= current_seq && seq >= last_accepted_seq;
}

}  // namespace auvsim
