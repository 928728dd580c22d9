// Real-time mode on a virtual machine: keeps the tick loop's CPU from halting while the loop
// sleeps between ticks. A halted virtual CPU runs again only when the hypervisor schedules it
// after its timer fires, and on the 2-vCPU test machine that was at times up to 170 ms late with
// no CPU steal counted (perf sched: the CPU "idle" while the runnable SCHED_FIFO plant waited
// 130 ms), a missed tick. A SCHED_IDLE thread spinning on that CPU keeps it running, so the timer
// interrupt is taken at once and the loop preempts the spinner. It costs that CPU (shown 100 %
// busy) and little else: a real-time thread always preempts it, and against an ordinary thread
// SCHED_IDLE gets a share of about 0.3 % (weight 3 against 1024).
#pragma once

#include <pthread.h>

#include <atomic>

namespace auvsim {

// Pins the calling thread to `cpu` (-1: the highest-numbered CPU it may run on); that CPU, or
// -1 on failure.
int pinThreadToCpu(int cpu);

class KeepAwake {
 public:
  // Starts spinning on `cpu`: a thread pinned there from its first instruction, never with the
  // creator's real-time class, that spins only once it is SCHED_IDLE. started() says it spins.
  explicit KeepAwake(int cpu);
  ~KeepAwake();  // stops and joins
  KeepAwake(const KeepAwake&) = delete;
  KeepAwake& operator=(const KeepAwake&) = delete;
  bool started() const { return started_; }

 private:
  static void* spin(void* self);
  enum State { kStarting, kSpinning, kFailed };
  std::atomic<bool> stop_{false};
  std::atomic<int> state_{kStarting};
  pthread_t thread_{};
  bool joinable_ = false;
  bool started_ = false;
};

}  // namespace auvsim
