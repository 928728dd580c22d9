// Real-time clock statistics in bounded memory: the plant times every tick of a run that may
// last for days, so it keeps a fixed histogram per quantity instead of every sample.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace auvsim {

// Quantiles of a stream of times [s] in a fixed histogram: bins 1 us wide below 100 us and
// geometric, 1 % wide, from 100 us up to 1e4 s, for either sign (a sample beyond 1e4 s counts in
// the last bin). Count, min and max are exact. A quantile is the value of rank round(q (n - 1))
// in the sorted samples (the nearest rank, as a sorted copy would give), to within resolution():
// it is the centre of that sample's bin (the geometric centre above 100 us), kept within
// [min, max] (the extremes exact). No allocation after construction; the size does not depend on the sample count.
class QuantileHistogram {
 public:
  static constexpr double kLinearBinS = 1e-6;     // bin width below kLinearLimitS
  static constexpr double kLinearLimitS = 100e-6;
  static constexpr double kLogRatio = 1.01;       // upper / lower edge of a bin above kLinearLimitS
  static constexpr double kRangeS = 1e4;          // beyond this, the last bin
  static constexpr int kLinearBins = 100;
  static constexpr int kLogBins = 1852;           // ceil(ln(kRangeS / kLinearLimitS) / ln(kLogRatio))
  static constexpr int kBins = kLinearBins + kLogBins;

  void add(double x_s);
  std::int64_t count() const { return count_; }
  double min() const { return count_ ? min_ : 0.0; }
  double max() const { return count_ ? max_ : 0.0; }
  // 0 when empty; q in [0, 1].
  double quantile(double q) const;
  // The largest error of quantile() for a true value x: max(0.5 us, 0.5 % of |x|).
  static double resolution(double x_s);

 private:
  static int binOf(double magnitude_s);
  static double centreOf(int bin);
  std::array<std::int64_t, kBins> positive_{};  // [0, ...)
  std::array<std::int64_t, kBins> negative_{};  // magnitudes of values < 0
  std::int64_t count_ = 0;
  double min_ = 0.0, max_ = 0.0;
};

}  // namespace auvsim
