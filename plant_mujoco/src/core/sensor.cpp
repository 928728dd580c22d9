// Sensor channel: zero-order hold, transport delay, quantizer, seeded Gaussian noise
// (Helgason 2012 sec. 3.4.5, table 6.3). See sensor.hpp for the contract.
#include "core/sensor.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "core/units.hpp"  // kPi

namespace auvsim {
namespace {

// Slack on time comparisons [s], so that t = k * dt accumulated in floating point still reaches
// the sample instant k' * sample_period_s and the delayed read time it is meant to hit.
constexpr double kTimeEps_s = 1e-9;

// Wraps an angle [rad] into (-pi, pi].
double wrapAngle(double angle_rad) {
  double wrapped = std::remainder(angle_rad, 2.0 * kPi);  // in [-pi, pi]
  if (wrapped <= -kPi) wrapped += 2.0 * kPi;
  return wrapped;
}

}  // namespace

SensorChannel::SensorChannel(SensorSpec spec) : spec_(spec) {}

void SensorChannel::offer(double t_s, double truth, std::mt19937_64& rng) {
  if (!spec_.enabled) return;  // no samples, and no noise drawn
  const double period_s = std::max(0.0, spec_.sample_period_s);
  if (period_s > 0.0) {
    const double reached = std::floor((t_s + kTimeEps_s) / period_s);
    if (reached < static_cast<double>(next_sample_index_)) return;  // between sample instants
    next_sample_index_ = static_cast<long>(reached) + 1;
  }

  double value = truth;
  if (spec_.noise_std > 0.0) {
    std::normal_distribution<double> noise(0.0, spec_.noise_std);
    value += noise(rng);
  }
  if (spec_.wrap_angle) value = wrapAngle(value);
  if (spec_.resolution > 0.0) value = std::round(value / spec_.resolution) * spec_.resolution;
  if (spec_.wrap_angle) value = wrapAngle(value);  // quantizing may step just past +/-pi
  samples_.emplace_back(t_s, value);

  // Reads happen at t >= t_s, so of the samples at or before t_s - delay only the newest can
  // still be returned; drop the older ones.
  const double cut_s = t_s - spec_.delay_s + kTimeEps_s;
  while (samples_.size() >= 2 && samples_[1].first <= cut_s) samples_.pop_front();
}

bool SensorChannel::valid(double t_s) const {
  return !samples_.empty() && samples_.front().first <= t_s - spec_.delay_s + kTimeEps_s;
}

double SensorChannel::read(double t_s) const {
  const double cut_s = t_s - spec_.delay_s + kTimeEps_s;
  // First sample taken after the cut; the one before it is the newest readable sample.
  const auto after = std::upper_bound(
      samples_.begin(), samples_.end(), cut_s,
      [](double t, const std::pair<double, double>& sample) { return t < sample.first; });
  if (after == samples_.begin()) return 0.0;
  return std::prev(after)->second;
}

}  // namespace auvsim
