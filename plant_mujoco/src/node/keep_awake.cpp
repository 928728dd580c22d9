#include "node/keep_awake.hpp"

#include <sched.h>

#include <chrono>
#include <thread>

namespace auvsim {

int pinThreadToCpu(int cpu) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (pthread_getaffinity_np(pthread_self(), sizeof(allowed), &allowed) != 0) return -1;
  for (int c = CPU_SETSIZE - 1; cpu < 0 && c >= 0; --c) {
    if (CPU_ISSET(c, &allowed)) cpu = c;
  }
  if (cpu < 0 || cpu >= CPU_SETSIZE) return -1;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  return pthread_setaffinity_np(pthread_self(), sizeof(one), &one) == 0 ? cpu : -1;
}

KeepAwake::KeepAwake(int cpu) {
  // Created SCHED_OTHER (never with the creator's real-time class; glibc's attributes do not take
  // SCHED_IDLE) and pinned; the thread drops itself to SCHED_IDLE before it spins, or ends.
  pthread_attr_t attr;
  if (pthread_attr_init(&attr) != 0) return;
  sched_param normal{};
  normal.sched_priority = 0;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  const bool configured = pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED) == 0 &&
                          pthread_attr_setschedpolicy(&attr, SCHED_OTHER) == 0 &&
                          pthread_attr_setschedparam(&attr, &normal) == 0 &&
                          pthread_attr_setaffinity_np(&attr, sizeof(one), &one) == 0;
  const bool created = configured && pthread_create(&thread_, &attr, &KeepAwake::spin, this) == 0;
  pthread_attr_destroy(&attr);
  if (!created) return;
  joinable_ = true;
  for (int ms = 0; ms < 1000 && state_.load() == kStarting; ++ms) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  started_ = state_.load() == kSpinning;
  if (!started_) stop_.store(true);  // not spinning within 1 s: it ends as soon as it runs
}

void* KeepAwake::spin(void* self) {
  auto* keep = static_cast<KeepAwake*>(self);
  sched_param idle{};
  idle.sched_priority = 0;
  if (pthread_setschedparam(pthread_self(), SCHED_IDLE, &idle) != 0) {
    keep->state_.store(kFailed);
    return nullptr;
  }
  keep->state_.store(kSpinning);
  while (!keep->stop_.load(std::memory_order_relaxed)) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  return nullptr;
}

KeepAwake::~KeepAwake() {
  stop_.store(true, std::memory_order_relaxed);
  if (joinable_) pthread_join(thread_, nullptr);
}

}  // namespace auvsim
