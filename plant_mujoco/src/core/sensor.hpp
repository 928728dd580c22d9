// A simple sensor channel (thesis sec. 3.4.5, fig. 3.12; table 6.3): zero-order hold at the
// sample rate, transport delay, quantizer, and optional Gaussian noise from a seeded generator.
// Pure C++, no MuJoCo, no LCM.
#pragma once

#include <cstddef>
#include <deque>
#include <random>
#include <utility>

namespace auvsim {

struct SensorSpec {
  double sample_period_s = 0.01;  // zero-order hold period [s] (table 6.3: 0.01 s); 0 = every call
  double delay_s = 0.0;           // transport delay [s] (table 6.3: 0.25 s)
  double resolution = 0.0;        // quantizer step in the quantity's unit (0.1 m, 0.6 deg in rad); 0 = none
  double noise_std = 0.0;         // standard deviation of additive Gaussian noise; 0 = none
  bool wrap_angle = false;        // result wrapped into (-pi, pi] (headings)
  bool enabled = true;            // false: the vehicle has no such sensor; never valid
};

class SensorChannel {
 public:
  explicit SensorChannel(SensorSpec spec = {});

  // Offers the true value at simulation time t_s (non-decreasing across calls). A sample is
  // taken when t_s has reached the next sample instant (k * sample_period_s): noise is drawn from
  // `rng` only then, and the value is quantized: round(x / resolution) * resolution (then
  // wrapped if wrap_angle). Samples that no read at t >= t_s can return any more are dropped,
  // so memory stays bounded (at most about delay_s / sample_period_s + 2 samples).
  void offer(double t_s, double truth, std::mt19937_64& rng);

  // True once a sample taken at or before t_s - delay_s exists (never for a disabled sensor).
  bool valid(double t_s) const;
  // The newest sample taken at or before t_s - delay_s (0 if none yet, see valid()).
  // Meant for t_s at or after the last offered time: older samples may have been pruned.
  double read(double t_s) const;

  const SensorSpec& spec() const { return spec_; }
  // Number of samples held in the delay buffer (for tests of the memory bound).
  std::size_t bufferedSampleCount() const { return samples_.size(); }

 private:
  SensorSpec spec_;
  long next_sample_index_ = 0;
  std::deque<std::pair<double, double>> samples_;  // (sample time [s], measured value)
};

}  // namespace auvsim
