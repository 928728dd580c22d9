// The real-time clock statistics: quantiles from the fixed histogram against the exact nearest-
// rank quantiles of a sorted copy, within the resolution the histogram states, and no memory
// that grows with the number of samples.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>
#include <vector>

#include "node/timing_stats.hpp"

// Counts heap allocations in this test binary (a histogram must make none while it takes samples).
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace auvsim {
namespace {

double exactQuantile(std::vector<double> v, double q) {  // nearest rank, as the histogram defines it
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

void expectQuantilesWithinResolution(const std::vector<double>& samples) {
  QuantileHistogram h;
  for (double x : samples) h.add(x);
  ASSERT_EQ(h.count(), static_cast<std::int64_t>(samples.size()));
  EXPECT_EQ(h.max(), *std::max_element(samples.begin(), samples.end()));  // exact
  EXPECT_EQ(h.min(), *std::min_element(samples.begin(), samples.end()));
  for (double q : {0.0, 0.01, 0.1, 0.5, 0.9, 0.99, 0.999, 1.0}) {
    const double exact = exactQuantile(samples, q);
    // The stated resolution, plus rounding of the bin index at a bin's edge (1e-12 relative).
    const double tolerance = QuantileHistogram::resolution(exact) * (1.0 + 1e-9) + 1e-12 * std::abs(exact);
    EXPECT_NEAR(h.quantile(q), exact, tolerance) << "q = " << q;
  }
}

// Period deviations of a loop with 50 us jitter and rare late wake-ups of milliseconds: a
// half-normal body (1 us bins) and an exponential tail (1 % bins), 200 000 samples.
TEST(QuantileHistogram, QuantilesOfJitterWithATail) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> jitter(0.0, 50e-6);
  std::exponential_distribution<double> tail(1.0 / 5e-3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> v;
  for (int i = 0; i < 200000; ++i) v.push_back(u(rng) < 0.02 ? tail(rng) : std::abs(jitter(rng)));
  expectQuantilesWithinResolution(v);
}

// Signed values (a tick's start against its target can be early): uniform on [-3 ms, 40 ms].
TEST(QuantileHistogram, QuantilesOfSignedValues) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> d(-3e-3, 40e-3);
  std::vector<double> v;
  for (int i = 0; i < 100000; ++i) v.push_back(d(rng));
  expectQuantilesWithinResolution(v);
}

// A value far beyond the range counts in the last bin; the maximum stays exact and the
// quantiles stay within [min, max].
TEST(QuantileHistogram, OutOfRangeValueKeepsExactMaximum) {
  QuantileHistogram h;
  h.add(1e-3);
  h.add(5e6);
  EXPECT_EQ(h.max(), 5e6);
  EXPECT_EQ(h.quantile(1.0), 5e6);
  EXPECT_NEAR(h.quantile(0.0), 1e-3, QuantileHistogram::resolution(1e-3));
  QuantileHistogram empty;
  EXPECT_EQ(empty.quantile(0.5), 0.0);
  EXPECT_EQ(empty.max(), 0.0);
}

// Memory does not depend on the sample count: the histogram lives in a fixed array (under 64 KB)
// and takes ten million samples without a single heap allocation.
TEST(QuantileHistogram, MemoryIndependentOfSampleCount) {
  static_assert(sizeof(QuantileHistogram) < 64 * 1024, "a fixed, small footprint");
  auto* h = new QuantileHistogram;
  std::mt19937_64 rng(3);
  std::exponential_distribution<double> d(1.0 / 1e-4);
  const long before = g_allocations.load();
  for (int i = 0; i < 10000000; ++i) h->add(d(rng));
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_EQ(h->count(), 10000000);
  delete h;
}

}  // namespace
}  // namespace auvsim
