#include "node/side_thread.hpp"

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>

namespace auvsim {

double wallSeconds();  // plant_node.cpp

double cpuStealSeconds() {
  std::ifstream stat("/proc/stat");
  std::string label;
  if (!(stat >> label) || label != "cpu") return -1.0;
  // user nice system idle iowait irq softirq steal
  long long v[8] = {0};
  for (long long& x : v) {
    if (!(stat >> x)) return -1.0;
  }
  static const double ticks_per_s = static_cast<double>(sysconf(_SC_CLK_TCK));
  return static_cast<double>(v[7]) / ticks_per_s;
}

SideThread::SideThread(double steal_sample_period_s) : sample_period_s_(steal_sample_period_s) {
  thread_ = std::thread([this] { loop(); });
}

SideThread::~SideThread() { stop(); }

void SideThread::log(std::string line) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    lines_.push_back(std::move(line));
  }
  wake_.notify_one();
}

void SideThread::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_ && !thread_.joinable()) return;
    stopping_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
}

void SideThread::loop() {
  // The plant may run SCHED_FIFO; this thread inherited the class and gives it up.
  sched_param normal{};
  normal.sched_priority = 0;
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
  const auto period = std::chrono::duration<double>(sample_period_s_ > 0 ? sample_period_s_ : 1.0);
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait_for(lock, period, [this] { return stopping_ || !lines_.empty(); });
    std::deque<std::string> batch;
    batch.swap(lines_);
    const bool stopping = stopping_;
    lock.unlock();
    for (const auto& l : batch) std::cerr << l << "\n";
    if (!batch.empty()) std::cerr << std::flush;
    if (sample_period_s_ > 0) steal_.push_back({wallSeconds(), cpuStealSeconds()});
    lock.lock();
    if (stopping && lines_.empty()) return;
  }
}

}  // namespace auvsim
