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

double stealBetween(const StealSample* first, const StealSample* last, double from_s, double to_s) {
  const StealSample* before = nullptr;
  const StealSample* after = nullptr;
  for (const StealSample* s = first; s != last; ++s) {
    if (s->wall_s <= from_s) before = s;
    if (s->wall_s >= to_s) {
      after = s;
      break;
    }
  }
  if (!before || !after || before->steal_s < 0 || after->steal_s < 0) return -1.0;
  return after->steal_s - before->steal_s;
}

SideThread::SideThread(double steal_sample_period_s) : sample_period_s_(steal_sample_period_s) {
  for (double& s : stolen_) s = -1.0;
  thread_ = std::thread([this] { loop(); });
}

void SideThread::noteLateTick(double from_s, double to_s, int slot) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (late_.size() < kLateTicksPending) late_.push_back({from_s, to_s, slot});
}

void SideThread::resolveLateTicks(bool final) {
  if (late_.empty()) return;
  const std::vector<StealSample> samples(steal_.begin(), steal_.end());
  while (!late_.empty()) {
    const LateTick t = late_.front();
    if (!final && (samples.empty() || samples.back().wall_s < t.to_s)) return;  // its samples still to come
    late_.pop_front();
    const double stolen = samples.empty() ? -1.0 : stealBetween(&samples.front(), &samples.back() + 1, t.from_s, t.to_s);
    if (stolen > 0) ++late_with_steal_;
    if (t.slot >= 0 && t.slot < kDetailSlots) stolen_[t.slot] = stolen;
  }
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
    const StealSample sample{wallSeconds(), sample_period_s_ > 0 ? cpuStealSeconds() : -1.0};
    lock.lock();
    if (sample_period_s_ > 0) {
      steal_.push_back(sample);
      if (steal_.size() > kSamplesKept) steal_.pop_front();
      resolveLateTicks(stopping && lines_.empty());
    }
    if (stopping && lines_.empty()) return;
  }
}

}  // namespace auvsim
