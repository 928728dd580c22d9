// Real-time pacing of the plant's tick loop and its statistics (docs/realtime.md, "How a tick
// goes"). Tick k starts at the wall instant wall_start + t_k / realtime_factor, t_k its simulated
// time: every target is counted from the start, so a late tick does not shift the ones after it
// (the loop catches up by not waiting). Pure (no LCM, no MuJoCo): the wall clock, the bus and
// sleeping are the PacingHost's, which the tests replace by a fake clock. Times in seconds; "wall"
// is the host's monotonic clock.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "node/timing_stats.hpp"

namespace auvsim {

// What the pacing wait needs from around it (the plant: steady_clock, LCM, heartbeats).
class PacingHost {
 public:
  virtual ~PacingHost() = default;
  virtual double wallNowS() = 0;
  // Handle what arrives on the bus for up to timeout_ms [ms] (and whatever else is due meanwhile).
  virtual void serveBus(int timeout_ms) = 0;
  virtual void sleepFor(double duration_s) = 0;
  virtual bool stopRequested() = 0;
};

class TickPacer {
 public:
  // control_period_s: simulated time per tick; realtime_factor: simulated seconds per wall
  // second (> 0); detail_slots: how many late ticks keep their details (missedDetail()).
  TickPacer(double control_period_s, double realtime_factor, int detail_slots);

  // The wall instant of simulated time 0.
  void start(double wall_start_s) { wall_start_s_ = wall_start_s; }
  double wallStartS() const { return wall_start_s_; }
  // The wall instant at which the tick of simulated time sim_time_s is due.
  double targetWallS(double sim_time_s) const { return wall_start_s_ + sim_time_s / realtime_factor_; }
  // The nominal wall time between two ticks.
  double wallPeriodS() const { return control_period_s_ / realtime_factor_; }

  // Waits for the tick of simulated time sim_time_s: serves the bus until about 1 ms before its
  // target instant (the bus wait has millisecond resolution), then sleeps to the instant itself.
  // Returns at once when the target has passed (a late loop catches up) or a stop is requested.
  void waitForTick(double sim_time_s, PacingHost& host) const;

  // A tick of simulated time sim_time_s starts at wall_now_s: its lateness against its target,
  // and from the second tick on the period since the previous one (the deviation from the
  // nominal period, as a magnitude). A period more than twice the nominal one is a missed tick:
  // counted, its details kept in the first detail_slots, and returned (its wall interval since
  // the previous tick's start, to look for CPU steal time in it).
  struct LateTick {
    double previous_start_s, start_s;  // wall instants of the two tick starts
    int slot;                          // index in missedDetail(), -1 when the slots were full
  };
  std::optional<LateTick> tickStarted(double wall_now_s, double sim_time_s);
  // The tick's work (publishing, the bus, the physics) ended at wall_now_s.
  void tickWorkDone(double wall_now_s);

  struct MissedTick {
    double wall_since_start_s;    // the late tick's start, since start()
    double period_s;              // its wall period since the previous tick's start
    double previous_tick_work_s;  // the previous tick's work; negative when there was none
  };
  const std::vector<MissedTick>& missedDetail() const { return missed_detail_; }
  std::int64_t missedTicks() const { return missed_ticks_; }
  // |wall period between tick starts - nominal period|, one sample per period.
  const QuantileHistogram& periodDeviationS() const { return period_deviation_s_; }
  // Each tick's start minus its target instant.
  const QuantileHistogram& startLateS() const { return start_late_s_; }
  // Each tick's work.
  const QuantileHistogram& tickWorkS() const { return tick_work_s_; }

 private:
  double control_period_s_, realtime_factor_;
  std::size_t detail_slots_;
  double wall_start_s_ = 0.0;
  double tick_start_s_ = -1.0;
  double previous_tick_start_s_ = -1.0;
  double previous_tick_work_s_ = -1.0;
  std::int64_t missed_ticks_ = 0;
  std::vector<MissedTick> missed_detail_;  // reserved up front: no allocation in the tick loop
  // In memory that does not grow with the run (timing_stats.hpp).
  QuantileHistogram period_deviation_s_, start_late_s_, tick_work_s_;
};

}  // namespace auvsim
