#include "node/tick_pacer.hpp"

#include <cmath>

namespace auvsim {

TickPacer::TickPacer(double control_period_s, double realtime_factor, int detail_slots)
    : control_period_s_(control_period_s),
      realtime_factor_(realtime_factor),
      detail_slots_(detail_slots > 0 ? static_cast<std::size_t>(detail_slots) : 0) {
  missed_detail_.reserve(detail_slots_);
}

void TickPacer::waitForTick(double sim_time_s, PacingHost& host) const {
  const double target = targetWallS(sim_time_s);
  for (;;) {
    const double remaining = target - host.wallNowS();
    if (remaining <= 0.0 || host.stopRequested()) return;
    if (remaining > 0.002) {
      // Serve the bus until about 1 ms before the tick (the wait has millisecond resolution) ...
      host.serveBus(static_cast<int>((remaining - 0.001) * 1000.0));
    } else {
      // ... then sleep to the exact instant.
      host.sleepFor(remaining);
      return;
    }
  }
}

std::optional<TickPacer::LateTick> TickPacer::tickStarted(double wall_now_s, double sim_time_s) {
  tick_start_s_ = wall_now_s;
  start_late_s_.add(tick_start_s_ - targetWallS(sim_time_s));
  std::optional<LateTick> late;
  if (previous_tick_start_s_ >= 0.0) {
    const double period = wallPeriodS();
    const double deviation = tick_start_s_ - previous_tick_start_s_ - period;
    period_deviation_s_.add(std::abs(deviation));
    if (deviation > period) {  // a tick later than a whole period
      const int slot = missed_detail_.size() < detail_slots_ ? static_cast<int>(missed_detail_.size()) : -1;
      if (slot >= 0) {
        missed_detail_.push_back({tick_start_s_ - wall_start_s_, deviation + period, previous_tick_work_s_});
      }
      ++missed_ticks_;
      late = LateTick{previous_tick_start_s_, tick_start_s_, slot};
    }
  }
  previous_tick_start_s_ = tick_start_s_;
  return late;
}

void TickPacer::tickWorkDone(double wall_now_s) {
  previous_tick_work_s_ = wall_now_s - tick_start_s_;
  tick_work_s_.add(previous_tick_work_s_);
}

}  // namespace auvsim
