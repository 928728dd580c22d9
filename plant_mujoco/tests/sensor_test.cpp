// Unit tests of the sensor channel (core/sensor.hpp): zero-order hold, transport delay,
// quantizer, angle wrap, validity, seeded noise, bounded memory.
#include "core/sensor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

namespace auvsim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Zero-order hold at 0.01 s with no delay, offered every 1 ms: the reading is the truth at the
// last sample instant k * 0.01 s and stays constant between instants. Tolerance exact (0): the
// reading is the very sample value.
TEST(SensorChannel, ZeroOrderHold) {
  SensorSpec spec;
  spec.sample_period_s = 0.01;
  SensorChannel channel(spec);
  std::mt19937_64 rng(1);
  double held = 0.0;
  for (int i = 0; i <= 1000; ++i) {
    const double t_s = i * 0.001;
    channel.offer(t_s, std::sin(t_s), rng);
    if (i % 10 == 0) held = std::sin(t_s);  // a sample instant
    ASSERT_TRUE(channel.valid(t_s));
    EXPECT_EQ(channel.read(t_s), held) << t_s;
  }
}

// When the simulation step does not divide the sample period (dt = 3 ms, period 10 ms), the sample
// for instant k * 10 ms is the first offer at or after it: step index i = ceil(10 k / 3).
// The truth is the time itself, so the reading says when the sample was taken. Tolerance 1e-12 s.
TEST(SensorChannel, SampleIsFirstOfferAtOrAfterEachInstant) {
  SensorSpec spec;
  spec.sample_period_s = 0.01;
  SensorChannel channel(spec);
  std::mt19937_64 rng(1);
  std::set<int> expected_steps;
  for (int k = 0; k <= 100; ++k) expected_steps.insert((10 * k + 2) / 3);  // ceil(10k/3)
  double expected_reading_s = 0.0;
  for (int i = 0; i <= 333; ++i) {
    const double t_s = i * 0.003;
    channel.offer(t_s, t_s, rng);
    if (expected_steps.count(i)) expected_reading_s = t_s;
    EXPECT_NEAR(channel.read(t_s), expected_reading_s, 1e-12) << "step " << i;
  }
}

// Transport delay 0.25 s (table 6.3), sampled at 0.01 s, truth = time: read(t) returns the sample
// taken at the last instant at or before t - 0.25 s, i.e. floor((t - 0.25)/0.01) * 0.01.
// Read also between offers. Tolerance 1e-9 s.
TEST(SensorChannel, TransportDelay) {
  SensorSpec spec;
  spec.sample_period_s = 0.01;
  spec.delay_s = 0.25;
  SensorChannel channel(spec);
  std::mt19937_64 rng(1);
  for (int i = 0; i <= 2000; ++i) {  // 2 s at 1 ms
    const double t_s = i * 0.001;
    channel.offer(t_s, t_s, rng);
    if (i >= 250) {
      const int k = (i - 250) / 10;  // integer floor of (t - 0.25)/0.01
      EXPECT_NEAR(channel.read(t_s), k * 0.01, 1e-9) << t_s;
      EXPECT_NEAR(channel.read(t_s + 0.0005), k * 0.01, 1e-9) << t_s;
    }
  }
}

// Delay without a hold (sample_period 0 = sample every call): read(t) = truth(t - delay) exactly
// on the offer grid. Tolerance 1e-12.
TEST(SensorChannel, DelayWithoutHold) {
  SensorSpec spec;
  spec.sample_period_s = 0.0;
  spec.delay_s = 0.1;
  SensorChannel channel(spec);
  std::mt19937_64 rng(1);
  for (int i = 0; i <= 500; ++i) {
    const double t_s = i * 0.002;
    channel.offer(t_s, std::cos(3.0 * t_s), rng);
    if (i >= 50) {
      EXPECT_NEAR(channel.read(t_s), std::cos(3.0 * (i - 50) * 0.002), 1e-12) << t_s;
    }
  }
}

// Nothing has come through the delay before t = delay: valid() is false and read() gives 0;
// the first sample (t = 0) arrives at exactly t = 0.25 s.
TEST(SensorChannel, InvalidBeforeFirstDelayedSample) {
  SensorSpec spec;
  spec.sample_period_s = 0.01;
  spec.delay_s = 0.25;
  SensorChannel channel(spec);
  std::mt19937_64 rng(1);
  EXPECT_FALSE(channel.valid(0.0));
  EXPECT_EQ(channel.read(0.0), 0.0);
  for (int i = 0; i < 250; ++i) {
    const double t_s = i * 0.001;
    channel.offer(t_s, 7.0 + t_s, rng);
    EXPECT_FALSE(channel.valid(t_s)) << t_s;
    EXPECT_EQ(channel.read(t_s), 0.0) << t_s;
  }
  channel.offer(0.25, 7.25, rng);
  EXPECT_TRUE(channel.valid(0.25));
  EXPECT_NEAR(channel.read(0.25), 7.0, 1e-12);  // the sample from t = 0
}

// Quantizer: round(x / q) * q, to the nearest level (q = 0.1 m, table 6.3). Tolerance 1e-12.
TEST(SensorChannel, QuantizerRoundsToNearestLevel) {
  SensorSpec spec;
  spec.sample_period_s = 0.0;
  spec.resolution = 0.1;
  SensorChannel channel(spec);
  std::mt19937_64 rng(1);
  const std::vector<std::pair<double, double>> cases = {
      {0.26, 0.3}, {0.24, 0.2}, {-0.26, -0.3}, {-0.24, -0.2}, {1.04, 1.0}, {12.3456, 12.3}, {0.0, 0.0}};
  double t_s = 0.0;
  for (const auto& [truth, level] : cases) {
    channel.offer(t_s, truth, rng);
    EXPECT_NEAR(channel.read(t_s), level, 1e-12) << truth;
    t_s += 0.01;
  }
}

// Heading quantized at 0.6 deg (table 6.3): 10.1 deg -> 17 levels = 10.2 deg. Tolerance 1e-12 rad.
TEST(SensorChannel, HeadingQuantizedAtPointSixDegrees) {
  SensorSpec spec;
  spec.sample_period_s = 0.0;
  spec.resolution = 0.6 * kPi / 180.0;
  spec.wrap_angle = true;
  SensorChannel channel(spec);
  std::mt19937_64 rng(1);
  channel.offer(0.0, 10.1 * kPi / 180.0, rng);
  EXPECT_NEAR(channel.read(0.0), 10.2 * kPi / 180.0, 1e-12);
}

// Angle wrap into (-pi, pi]: 3pi/2 -> -pi/2, -3pi/2 -> pi/2, 7 -> 7 - 2pi, 20 pi + 0.3 -> 0.3,
// pi stays pi and -pi becomes +pi (half-open interval). Tolerance 1e-12 rad.
TEST(SensorChannel, AngleWrap) {
  SensorSpec spec;
  spec.sample_period_s = 0.0;
  spec.wrap_angle = true;
  SensorChannel channel(spec);
  std::mt19937_64 rng(1);
  const std::vector<std::pair<double, double>> cases = {
      {1.5 * kPi, -0.5 * kPi}, {-1.5 * kPi, 0.5 * kPi}, {7.0, 7.0 - 2.0 * kPi},
      {20.0 * kPi + 0.3, 0.3}, {0.3, 0.3},          {kPi, kPi},
      {-kPi, kPi},             {-0.2, -0.2}};
  double t_s = 0.0;
  for (const auto& [truth, wrapped] : cases) {
    channel.offer(t_s, truth, rng);
    const double value = channel.read(t_s);
    EXPECT_NEAR(value, wrapped, 1e-12) << truth;
    EXPECT_GT(value, -kPi);
    EXPECT_LE(value, kPi);
    t_s += 0.01;
  }
}

// Quantizing a heading next to +/-pi lands on the level at +/-pi (the same heading); the result
// is kept inside (-pi, pi] and is within 1e-9 rad of the heading pi (angular distance, so a value
// one rounding step above -pi also counts as that heading).
TEST(SensorChannel, QuantizedHeadingStaysInHalfOpenInterval) {
  SensorSpec spec;
  spec.sample_period_s = 0.0;
  spec.resolution = 0.6 * kPi / 180.0;
  spec.wrap_angle = true;
  SensorChannel channel(spec);
  std::mt19937_64 rng(1);
  double t_s = 0.0;
  for (double truth : {-kPi + 1e-6, kPi - 1e-6, -kPi - 1e-6, kPi + 1e-6}) {
    channel.offer(t_s, truth, rng);
    const double value = channel.read(t_s);
    EXPECT_GT(value, -kPi) << truth;
    EXPECT_LE(value, kPi) << truth;
    EXPECT_NEAR(std::remainder(value - kPi, 2.0 * kPi), 0.0, 1e-9) << truth;
    t_s += 0.01;
  }
}

// Reproducibility: the same seed gives bit-identical measurement sequences (tolerance 0); another
// seed gives a different one.
TEST(SensorChannel, SameSeedSameNoise) {
  SensorSpec spec;
  spec.sample_period_s = 0.01;
  spec.noise_std = 0.3;
  spec.resolution = 0.01;
  SensorChannel a(spec), b(spec), c(spec);
  std::mt19937_64 rng_a(42), rng_b(42), rng_c(43);
  int differing = 0;
  for (int i = 0; i < 2000; ++i) {
    const double t_s = i * 0.005;
    a.offer(t_s, std::sin(t_s), rng_a);
    b.offer(t_s, std::sin(t_s), rng_b);
    c.offer(t_s, std::sin(t_s), rng_c);
    EXPECT_EQ(a.read(t_s), b.read(t_s)) << t_s;
    if (a.read(t_s) != c.read(t_s)) ++differing;
  }
  EXPECT_GT(differing, 1000);
}

// Gaussian noise statistics over 20000 samples of a zero truth, noise_std = 0.5: the sample
// standard deviation is within 5 % of 0.5 (its own standard error is 1/sqrt(2N) = 0.5 %), and the
// mean within 5 standard errors, 5 * 0.5 / sqrt(20000) = 0.0177.
TEST(SensorChannel, NoiseStandardDeviation) {
  SensorSpec spec;
  spec.sample_period_s = 0.0;
  spec.noise_std = 0.5;
  SensorChannel channel(spec);
  std::mt19937_64 rng(2024);
  const int n = 20000;
  double sum = 0.0, sum_sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const double t_s = i * 0.01;
    channel.offer(t_s, 0.0, rng);
    const double x = channel.read(t_s);
    sum += x;
    sum_sq += x * x;
  }
  const double mean = sum / n;
  const double std_dev = std::sqrt((sum_sq - n * mean * mean) / (n - 1));
  EXPECT_NEAR(std_dev, 0.5, 0.05 * 0.5);
  EXPECT_NEAR(mean, 0.0, 5.0 * 0.5 / std::sqrt(static_cast<double>(n)));
}

// Noise is drawn only at sample instants: offers between instants leave the generator untouched
// (its state compares equal), offers at instants advance it. Exact state comparison.
TEST(SensorChannel, NoiseDrawnOnlyAtSampleInstants) {
  SensorSpec spec;
  spec.sample_period_s = 0.01;
  spec.noise_std = 0.1;
  SensorChannel channel(spec);
  std::mt19937_64 rng(5);
  for (int i = 0; i <= 500; ++i) {
    const std::mt19937_64 before = rng;
    channel.offer(i * 0.001, 1.0, rng);
    if (i % 10 == 0) {
      EXPECT_NE(rng, before) << "step " << i;
    } else {
      EXPECT_EQ(rng, before) << "step " << i;
    }
  }
}

// Without noise the generator is never used. Exact state comparison.
TEST(SensorChannel, NoNoiseLeavesGeneratorUntouched) {
  SensorChannel channel(SensorSpec{});
  std::mt19937_64 rng(5);
  const std::mt19937_64 before = rng;
  for (int i = 0; i <= 500; ++i) channel.offer(i * 0.001, 1.0, rng);
  EXPECT_EQ(rng, before);
}

// A disabled sensor (a vehicle without it) is never valid, holds nothing and, noisy or not,
// never draws from the shared generator, so it cannot shift another channel's noise.
TEST(SensorChannel, DisabledNeverReportsNorDrawsNoise) {
  SensorSpec spec;
  spec.noise_std = 0.1;
  spec.enabled = false;
  SensorChannel channel(spec);
  std::mt19937_64 rng(5);
  const std::mt19937_64 before = rng;
  for (int i = 0; i <= 500; ++i) {
    channel.offer(i * 0.001, 1.0, rng);
    EXPECT_FALSE(channel.valid(i * 0.001));
  }
  EXPECT_EQ(channel.bufferedSampleCount(), 0u);
  EXPECT_EQ(rng, before);
}

// Memory stays bounded: 100 s at 1 ms with 10 ms sampling and 0.25 s delay keeps at most
// delay/period + 2 = 27 samples, and the delayed reading is still right at the end (1e-9 s).
TEST(SensorChannel, BufferStaysBounded) {
  SensorSpec spec;
  spec.sample_period_s = 0.01;
  spec.delay_s = 0.25;
  SensorChannel channel(spec);
  std::mt19937_64 rng(1);
  std::size_t max_size = 0;
  const int steps = 100000;
  for (int i = 0; i <= steps; ++i) {
    const double t_s = i * 0.001;
    channel.offer(t_s, t_s, rng);
    max_size = std::max(max_size, channel.bufferedSampleCount());
  }
  EXPECT_LE(max_size, 27u);
  EXPECT_GE(max_size, 25u);  // it does hold the whole delay line
  EXPECT_NEAR(channel.read(steps * 0.001), 100.0 - 0.25, 1e-9);
}

}  // namespace
}  // namespace auvsim
