// Real-time mode on a virtual machine: keeps the tick loop's CPU from halting while the loop
// sleeps between ticks. A halted virtual CPU runs again only when the hypervisor schedules it
// after its timer fires, and on the 2-vCPU test machine that was at times 30-140 ms late with no
// CPU steal counted (perf sched: the CPU "idle" while the runnable SCHED_FIFO plant waited), a
// missed tick. A SCHED_IDLE thread spinning on that CPU keeps it running, so the timer interrupt
// is taken at once and the loop preempts the spinner. It costs that CPU (shown 100 % busy) and
// nothing else: SCHED_IDLE runs only when no other thread wants the CPU.
#pragma once

#include <atomic>
#include <thread>

namespace auvsim {

// Pins the calling thread to the highest-numbered CPU it may run on; that CPU, or -1 on failure.
int pinToLastAllowedCpu();

class KeepAwake {
 public:
  explicit KeepAwake(int cpu);  // starts spinning on `cpu`
  ~KeepAwake();                 // stops and joins
  KeepAwake(const KeepAwake&) = delete;
  KeepAwake& operator=(const KeepAwake&) = delete;

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace auvsim
