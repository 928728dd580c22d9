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
  // Steal samples taken so far (call after stop()).
  const std::vector<StealSample>& stealSamples() const { return steal_; }

 private:
  void loop();

  double sample_period_s_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::string> lines_;
  bool stopping_ = false;
  std::vector<StealSample> steal_;
  std::thread thread_;
};

}  // namespace auvsim
