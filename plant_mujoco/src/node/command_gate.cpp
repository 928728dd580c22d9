#include "node/command_gate.hpp"

#include <algorithm>
#include <cmath>

namespace auvsim {

CommandGate::CommandGate(const std::vector<std::string>& thruster_names, double watchdog_timeout_s)
    : watchdog_timeout_s_(watchdog_timeout_s),
      commanded_(thruster_names.size(), 0.0),
      zeros_(thruster_names.size(), 0.0) {
  for (std::size_t i = 0; i < thruster_names.size(); ++i) index_[thruster_names[i]] = static_cast<int>(i);
  updates_.reserve(thruster_names.size());
}

bool CommandGate::offer(std::int32_t num_thrusters, const std::vector<std::string>& names,
                        const std::vector<double>& values, std::int64_t seq, double sim_time_s) {
  // Check the whole message first: it is applied entirely or not at all.
  bool valid = num_thrusters >= 0 && static_cast<std::size_t>(num_thrusters) == names.size() &&
               names.size() == values.size();
  updates_.clear();
  bool clamped = false;
  for (std::size_t i = 0; valid && i < names.size(); ++i) {
    const auto it = index_.find(names[i]);
    const double c = values[i];
    if (it == index_.end() || !std::isfinite(c)) {
      valid = false;
      break;
    }
    if (c > 1.0 || c < -1.0) clamped = true;
    updates_.emplace_back(it->second, std::clamp(c, -1.0, 1.0));
  }
  if (!valid) {
    ++invalid_;
    return false;
  }
  if (clamped) ++clamped_;
  ++accepted_;
  last_accepted_seq_ = std::max(last_accepted_seq_, seq);
  for (const auto& [idx, c] : updates_) commanded_[idx] = c;
  last_command_time_s_ = sim_time_s;
  return true;
}

CommandGate::Watchdog CommandGate::updateWatchdog(double sim_time_s) {
  const double since_s = last_command_time_s_ < 0.0 ? 0.0 : last_command_time_s_;
  // 1e-9 s: a command exactly one timeout old (a whole number of ticks) is not yet stale.
  const bool stale = sim_time_s - since_s > watchdog_timeout_s_ + 1e-9;
  const Watchdog w{stale, stale && !tripped_};
  tripped_ = stale;
  return w;
}

}  // namespace auvsim
