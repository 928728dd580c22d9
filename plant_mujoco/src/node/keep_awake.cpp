#include "node/keep_awake.hpp"

#include <pthread.h>
#include <sched.h>

namespace auvsim {

int pinToLastAllowedCpu() {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (pthread_getaffinity_np(pthread_self(), sizeof(allowed), &allowed) != 0) return -1;
  for (int cpu = CPU_SETSIZE - 1; cpu >= 0; --cpu) {
    if (!CPU_ISSET(cpu, &allowed)) continue;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    return pthread_setaffinity_np(pthread_self(), sizeof(one), &one) == 0 ? cpu : -1;
  }
  return -1;
}

KeepAwake::KeepAwake(int cpu) {
  thread_ = std::thread([this, cpu] {
    // The plant runs SCHED_FIFO and this thread inherited it: drop to SCHED_IDLE before spinning.
    sched_param idle{};
    idle.sched_priority = 0;
    pthread_setschedparam(pthread_self(), SCHED_IDLE, &idle);
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    pthread_setaffinity_np(pthread_self(), sizeof(one), &one);
    while (!stop_.load(std::memory_order_relaxed)) {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
    }
  });
}

KeepAwake::~KeepAwake() {
  stop_.store(true, std::memory_order_relaxed);
  if (thread_.joinable()) thread_.join();
}

}  // namespace auvsim
