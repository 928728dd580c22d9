// Work the tick loop must not do itself in real-time mode: writing to stderr (a write to a log
// file can block for tens of ms while the file system commits) and sampling the machine's CPU
// steal time (/proc/stat), which tells a late tick caused by the hypervisor from one caused by
// us. Runs as an ordinary-priority thread; the loop only hands it lines through a short lock.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace auvsim {

// CPU time stolen from this virtual machine by the hypervisor, summed over all CPUs [s]
// (/proc/stat 'cpu' line, 8th value); negative when not available.
double cpuStealSeconds();

struct StealSample {
  double wall_s;   // wallSeconds() when sampled
  double steal_s;  // cpuStealSeconds()
};

// Steal time on any CPU between two wall instants, from samples (in time order) bracketing them;
// negative when the samples do not bracket the interval.
double stealBetween(const StealSample* first, const StealSample* last, double from_s, double to_s);

class SideThread {
 public:
  // sample_period_s <= 0: no steal sampling (lockstep runs).
  explicit SideThread(double steal_sample_period_s);
  ~SideThread();
  SideThread(const SideThread&) = delete;
  SideThread& operator=(const SideThread&) = delete;

  // Queues a line for stderr (a newline is added); never blocks on I/O.
  void log(std::string line);
  // Stops the thread after writing every queued line. Idempotent.
  void stop();
  // Real time: a tick that came later than a whole period, between wall instants from_s and
  // to_s; the thread finds the CPU steal time around it once its samples bracket the interval.
  // `slot` >= 0 keeps that figure for stolenAround(slot) (the first kDetailSlots late ticks).
  void noteLateTick(double from_s, double to_s, int slot);
  static constexpr int kDetailSlots = 50;
  // After stop(): late ticks with steal time around them, and the steal around a slot's tick
  // [s] (negative: not bracketed by samples).
  long lateTicksWithSteal() const { return late_with_steal_; }
  double stolenAround(int slot) const { return slot >= 0 && slot < kDetailSlots ? stolen_[slot] : -1.0; }

 private:
  void loop();
  void resolveLateTicks(bool final);  // with mutex_ held

  struct LateTick {
    double from_s, to_s;
    int slot;
  };
  // Memory stays bounded however long the run: the newest samples only (a late tick is resolved
  // within one sample period of its end, far inside this window), and at most this many late
  // ticks waiting for their samples (more count as without steal information).
  static constexpr std::size_t kSamplesKept = 256;  // 12.8 s at 50 ms
  static constexpr std::size_t kLateTicksPending = 4096;

  double sample_period_s_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::string> lines_;
  bool stopping_ = false;
  std::deque<StealSample> steal_;
  std::deque<LateTick> late_;
  long late_with_steal_ = 0;
  double stolen_[kDetailSlots];
  std::thread thread_;
};

}  // namespace auvsim
