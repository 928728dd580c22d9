#include "node/timing_stats.hpp"

#include <algorithm>
#include <cmath>

namespace auvsim {

int QuantileHistogram::binOf(double magnitude_s) {
  if (!(magnitude_s < kLinearLimitS)) {
    if (!(magnitude_s < kRangeS)) return kBins - 1;  // also NaN
    const int j = static_cast<int>(std::floor(std::log(magnitude_s / kLinearLimitS) / std::log(kLogRatio)));
    return kLinearBins + std::clamp(j, 0, kLogBins - 1);
  }
  return std::clamp(static_cast<int>(magnitude_s / kLinearBinS), 0, kLinearBins - 1);
}

double QuantileHistogram::centreOf(int bin) {
  if (bin < kLinearBins) return (bin + 0.5) * kLinearBinS;
  return kLinearLimitS * std::pow(kLogRatio, bin - kLinearBins + 0.5);
}

double QuantileHistogram::resolution(double x_s) { return std::max(0.5 * kLinearBinS, 0.005 * std::abs(x_s)); }

void QuantileHistogram::add(double x_s) {
  if (x_s < 0.0) {
    ++negative_[binOf(-x_s)];
  } else {
    ++positive_[binOf(x_s)];
  }
  if (count_ == 0) {
    min_ = max_ = x_s;
  } else {
    min_ = std::min(min_, x_s);
    max_ = std::max(max_, x_s);
  }
  ++count_;
}

double QuantileHistogram::quantile(double q) const {
  if (count_ == 0) return 0.0;
  const auto rank = static_cast<std::int64_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(count_ - 1) + 0.5);
  if (rank == 0) return min_;  // the extremes are kept exactly
  if (rank == count_ - 1) return max_;
  std::int64_t seen = 0;
  double value = max_;
  bool found = false;
  // Ascending: the negative bins from the largest magnitude down, then the positive bins up.
  for (int b = kBins - 1; b >= 0 && !found; --b) {
    seen += negative_[b];
    if (seen > rank) {
      value = -centreOf(b);
      found = true;
    }
  }
  for (int b = 0; b < kBins && !found; ++b) {
    seen += positive_[b];
    if (seen > rank) {
      value = centreOf(b);
      found = true;
    }
  }
  return std::clamp(value, min_, max_);
}

}  // namespace auvsim
