// Unit tests of the water current (core/current.hpp): the Gauss-Markov process against its closed
// forms (mean, variance, autocorrelation) at two steps, its exact discretisation, limits and
// checks; the table against depth; the piecewise-linear Gauss-Markov part within a step and the
// water's acceleration; determinism per seed.
#include "core/current.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

namespace auvsim {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct SampleStats {
  double mean = 0.0, variance = 0.0;
  std::vector<double> rho;  // autocorrelation at the lags asked for
};

SampleStats stats(const std::vector<double>& x, const std::vector<int>& lags) {
  SampleStats s;
  const double n = static_cast<double>(x.size());
  for (double v : x) s.mean += v;
  s.mean /= n;
  for (double v : x) s.variance += (v - s.mean) * (v - s.mean);
  s.variance /= n;
  for (int k : lags) {
    double c = 0.0;
    for (std::size_t i = 0; i + k < x.size(); ++i) c += (x[i] - s.mean) * (x[i + k] - s.mean);
    s.rho.push_back(c / n / s.variance);
  }
  return s;
}

// The sampling errors of those estimates for N samples of a stationary AR(1) with coefficient
// a = e^(-mu dt), which the exactly discretised process is (Box & Jenkins; Bartlett's formula):
//   SE(mean)^2     = sigma^2 / N (1 + a) / (1 - a)         (N (1 - a) / (1 + a) independent samples)
//   SE(variance)^2 = 2 sigma^4 / N (1 + a^2) / (1 - a^2)
//   SE(rho_k)^2    = 1 / N ((1 + a^2)(1 - a^(2k)) / (1 - a^2) - 2 k a^(2k))
// The tests allow 4 of them (a chance of about 6e-5 per check that a correct process fails; the
// seeds are fixed, so a run is the same every time).
struct Bounds {
  double mean, variance;
  std::vector<double> rho;
};

Bounds bounds(double sigma, double a, double n, const std::vector<int>& lags) {
  Bounds b;
  b.mean = 4.0 * std::sqrt(sigma * sigma / n * (1.0 + a) / (1.0 - a));
  b.variance = 4.0 * std::sqrt(2.0 * std::pow(sigma, 4) / n * (1.0 + a * a) / (1.0 - a * a));
  for (int k : lags) {
    const double a2k = std::pow(a, 2.0 * k);
    b.rho.push_back(4.0 * std::sqrt(((1.0 + a * a) * (1.0 - a2k) / (1.0 - a * a) - 2.0 * k * a2k) / n));
  }
  return b;
}

// The speed and direction of WaterCurrent's Gauss-Markov part over 20000 s (10000 and 400
// correlation times of the two) at the step dt_s, against E = mean, Var = sigma^2 and
// rho(tau) = e^(-mu tau) at tau = 0.5, 1, 2 and 4 s: the closed forms of the process
// (docs/physics.md, Current), the same whatever the step.
void expectClosedForms(double dt_s) {
  CurrentSpec spec;
  spec.gauss_markov = true;
  spec.speed = {0.3, 0.05, 0.5};                 // mean 0.3 m/s, sigma 0.05 m/s, mu 0.5 1/s
  spec.direction = {1.0, 0.2, 0.05};             // mean 1 rad, sigma 0.2 rad, mu 0.05 1/s
  WaterCurrent current(spec, 7);
  const int steps = static_cast<int>(std::lround(20000.0 / dt_s));
  std::vector<double> speed, direction;
  speed.reserve(steps + 1);
  direction.reserve(steps + 1);
  speed.push_back(current.speedMS());
  direction.push_back(current.directionRad());
  for (int i = 0; i < steps; ++i) {
    current.beginStep(i * dt_s, dt_s);
    speed.push_back(current.speedMS());
    direction.push_back(current.directionRad());
  }
  const std::vector<double> taus = {0.5, 1.0, 2.0, 4.0};
  std::vector<int> lags;
  for (double tau : taus) lags.push_back(static_cast<int>(std::lround(tau / dt_s)));
  const GaussMarkovSpec* specs[2] = {&spec.speed, &spec.direction};
  const std::vector<double>* series[2] = {&speed, &direction};
  const char* names[2] = {"speed", "direction"};
  for (int p = 0; p < 2; ++p) {
    const GaussMarkovSpec& g = *specs[p];
    const SampleStats s = stats(*series[p], lags);
    const Bounds b = bounds(g.std, std::exp(-g.mu_per_s * dt_s), static_cast<double>(series[p]->size()), lags);
    std::printf("dt %.2f s %s: mean %.5f (closed form %.5f, bound %.5f), variance %.3e (%.3e, bound %.1e)\n", dt_s,
                names[p], s.mean, g.mean, b.mean, s.variance, g.std * g.std, b.variance);
    EXPECT_NEAR(s.mean, g.mean, b.mean) << names[p] << " dt " << dt_s;
    EXPECT_NEAR(s.variance, g.std * g.std, b.variance) << names[p] << " dt " << dt_s;
    for (std::size_t k = 0; k < lags.size(); ++k) {
      const double rho = std::exp(-g.mu_per_s * lags[k] * dt_s);
      std::printf("  rho(%.1f s) %.4f (closed form %.4f, bound %.4f)\n", taus[k], s.rho[k], rho, b.rho[k]);
      EXPECT_NEAR(s.rho[k], rho, b.rho[k]) << names[p] << " dt " << dt_s << " tau " << taus[k];
    }
  }
}

TEST(GaussMarkovCurrent, ClosedFormsAtTenMillisecondSteps) { expectClosedForms(0.01); }
TEST(GaussMarkovCurrent, ClosedFormsAtHundredMillisecondSteps) { expectClosedForms(0.1); }

// The step itself: x(k+1) = m + e^(-mu dt)(x - m) + sigma sqrt(1 - e^(-2 mu dt)) n, by hand.
// Tolerance 1e-15 (a few ulps of values near 1).
TEST(GaussMarkov, StepIsTheExactDiscretisation) {
  GaussMarkov g({0.2, 0.05, 0.5}, 0.35);
  const double dt = 0.1, n = 1.3;
  const double expected = 0.2 + std::exp(-0.05) * 0.15 + 0.05 * std::sqrt(1.0 - std::exp(-0.1)) * n;
  EXPECT_NEAR(g.step(dt, n), expected, 1e-15);
  // Without noise two steps of dt are one of 2 dt: the decay to the mean, e^(-mu t), is exact.
  GaussMarkov a({0.2, 0.05, 0.5}, 0.35), b({0.2, 0.05, 0.5}, 0.35);
  a.step(dt, 0.0);
  a.step(dt, 0.0);
  EXPECT_NEAR(a.value(), b.step(2 * dt, 0.0), 1e-15);
  EXPECT_NEAR(b.value() - 0.2, 0.15 * std::exp(-0.5 * 0.2), 1e-15);
  // It decays to its mean, not to zero.
  GaussMarkov c({0.2, 0.0, 0.5}, 1.0);
  for (int i = 0; i < 1000; ++i) c.step(0.1, 0.0);  // 50 correlation times
  EXPECT_NEAR(c.value(), 0.2, 1e-15);
}

// A step so short that 1 - e^(-2 mu dt) rounds to 0 in double still gets its noise:
// sigma sqrt(2 mu dt) to first order. Relative tolerance 1e-12.
TEST(GaussMarkov, TinyStepKeepsItsNoise) {
  GaussMarkov g({0.0, 1.0, 1.0}, 0.0);
  const double dt = 1e-20;
  EXPECT_NEAR(g.step(dt, 1.0), std::sqrt(2e-20), 1e-12 * std::sqrt(2e-20));
}

TEST(GaussMarkov, LimitsClampTheValue) {
  GaussMarkovSpec s{0.1, 1.0, 0.5};
  s.min = 0.0;
  s.max = 0.3;
  GaussMarkov g(s, 0.1);
  EXPECT_EQ(g.step(0.1, -10.0), 0.0);
  EXPECT_EQ(g.step(0.1, 10.0), 0.3);
  EXPECT_EQ(GaussMarkov(s, 5.0).value(), 0.3);  // the initial value too
}

TEST(GaussMarkov, ChecksItsParameters) {
  EXPECT_NO_THROW(checkGaussMarkov({0.1, 0.0, 0.5}, "speed"));
  EXPECT_THROW(checkGaussMarkov({0.1, 0.05, 0.0}, "speed"), std::invalid_argument);   // mu = 0
  EXPECT_THROW(checkGaussMarkov({0.1, 0.05, -1.0}, "speed"), std::invalid_argument);  // mu < 0
  EXPECT_THROW(checkGaussMarkov({0.1, -0.05, 0.5}, "speed"), std::invalid_argument);  // sigma < 0
  EXPECT_THROW(checkGaussMarkov({std::nan(""), 0.05, 0.5}, "speed"), std::invalid_argument);
  GaussMarkovSpec s{0.1, 0.05, 0.5};
  s.min = 0.2;  // above the mean
  EXPECT_THROW(checkGaussMarkov(s, "speed"), std::invalid_argument);
  try {
    checkGaussMarkov({0.1, 0.05, 0.0}, "current_gauss_markov.speed");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("current_gauss_markov.speed.mu_per_s"), std::string::npos) << e.what();
  }
}

// Rows at 0 m (0.2 m/s towards north) and 10 m (0.4 m/s towards east): linear in the north and
// east components between them, the end rows' values beyond them. Tolerance 1e-15.
TEST(CurrentProfile, InterpolatesComponentsAndHoldsBeyondTheEnds) {
  const std::vector<CurrentProfileRow> table = {{0.0, 0.2, 0.0}, {10.0, 0.4, kPi / 2}, {20.0, 0.4, kPi / 2}};
  auto near = [](const Vec3& a, const Vec3& b) { return (a - b).cwiseAbs().maxCoeff() < 1e-15; };
  EXPECT_TRUE(near(profileCurrentNed(table, 0.0), Vec3(0.2, 0.0, 0.0)));
  EXPECT_TRUE(near(profileCurrentNed(table, -3.0), Vec3(0.2, 0.0, 0.0)));   // above the first row
  EXPECT_TRUE(near(profileCurrentNed(table, 2.5), Vec3(0.15, 0.1, 0.0)));   // 3/4 of row 0, 1/4 of row 1
  EXPECT_TRUE(near(profileCurrentNed(table, 5.0), Vec3(0.1, 0.2, 0.0)));
  EXPECT_TRUE(near(profileCurrentNed(table, 10.0), Vec3(0.0, 0.4, 0.0)));
  EXPECT_TRUE(near(profileCurrentNed(table, 15.0), Vec3(0.0, 0.4, 0.0)));
  EXPECT_TRUE(near(profileCurrentNed(table, 80.0), Vec3(0.0, 0.4, 0.0)));   // below the last row
  EXPECT_TRUE(near(profileShearNed(table, 5.0), Vec3(-0.02, 0.04, 0.0)));    // (row 1 - row 0) / 10 m
  EXPECT_TRUE(near(profileShearNed(table, 15.0), Vec3::Zero()));
  EXPECT_TRUE(near(profileShearNed(table, -1.0), Vec3::Zero()));
  EXPECT_TRUE(near(profileShearNed(table, 25.0), Vec3::Zero()));
  // One row: the same current at every depth; none: zero.
  EXPECT_TRUE(near(profileCurrentNed({{5.0, 0.3, kPi}}, 40.0), Vec3(-0.3, 0.0, 0.0)));
  EXPECT_TRUE(near(profileCurrentNed({}, 4.0), Vec3::Zero()));
}

TEST(CurrentProfile, DepthsMustIncrease) {
  CurrentSpec spec;
  spec.profile = {{0.0, 0.1, 0.0}, {10.0, 0.1, 0.0}, {10.0, 0.2, 0.0}};
  EXPECT_THROW(checkCurrent(spec), std::invalid_argument);
  spec.profile = {{0.0, 0.1, 0.0}, {10.0, -0.1, 0.0}};
  EXPECT_THROW(checkCurrent(spec), std::invalid_argument);
  spec.profile = {{0.0, 0.1, 0.0}, {10.0, 0.1, 0.0}};
  EXPECT_NO_THROW(checkCurrent(spec));
}

// The three parts add: constant + table at the depth + Gauss-Markov vector.
TEST(WaterCurrent, PartsAdd) {
  CurrentSpec spec;
  spec.constant_ned_m_s = Vec3(0.01, 0.02, 0.03);
  spec.profile = {{0.0, 0.2, 0.0}, {10.0, 0.4, kPi / 2}};
  spec.gauss_markov = true;
  spec.speed = {0.3, 0.05, 0.5};
  spec.direction = {1.0, 0.2, 0.05};
  WaterCurrent c(spec, 3);
  c.beginStep(0.0, 0.01);
  const Vec3 expected = spec.constant_ned_m_s + Vec3(0.1, 0.2, 0.0) + horizontalNed(c.speedMS(), c.directionRad());
  EXPECT_LT((c.velocityNed(0.01, 5.0) - expected).cwiseAbs().maxCoeff(), 1e-15);
}

// Only the constant part: the very vector at every time and depth (the plant's results without a
// varying current stay what they were to the bit), and the water never accelerates.
TEST(WaterCurrent, ConstantPartAloneIsExactlyIt) {
  CurrentSpec spec;
  spec.constant_ned_m_s = Vec3(0.1, -0.3, 0.02);
  WaterCurrent c(spec, 1);
  EXPECT_TRUE(c.constant());
  EXPECT_FALSE(c.accelerates());
  for (double t : {0.0, 1.0, 100.0}) {
    c.beginStep(t, 0.005);
    for (double z : {-1.0, 0.0, 7.0}) {
      EXPECT_EQ(c.velocityNed(t, z), spec.constant_ned_m_s);
      EXPECT_EQ(c.accelerationNed(t, z), Vec3::Zero());
    }
  }
}

// Within a step the Gauss-Markov part goes linearly from its value at the step's start to the
// one drawn for its end, so the water's acceleration is the jump over dt and integrates to it.
TEST(WaterCurrent, StepIsPiecewiseLinearWithItsAcceleration) {
  CurrentSpec spec;
  spec.gauss_markov = true;
  spec.speed = {0.3, 0.05, 0.5};
  spec.direction = {1.0, 0.2, 0.05};
  WaterCurrent c(spec, 11);
  const double dt = 0.005;
  c.beginStep(0.0, dt);
  c.beginStep(dt, dt);  // the second step: [5 ms, 10 ms]
  const Vec3 start = c.velocityNed(dt, 0.0), end = c.velocityNed(2 * dt, 0.0);
  EXPECT_LT((end - horizontalNed(c.speedMS(), c.directionRad())).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_GT((end - start).norm(), 0.0);
  const Vec3 middle = c.velocityNed(1.5 * dt, 0.0);
  EXPECT_LT((middle - 0.5 * (start + end)).cwiseAbs().maxCoeff(), 1e-15);
  const Vec3 a = c.accelerationNed(1.5 * dt, 3.0);
  EXPECT_LT((a * dt - (end - start)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(c.accelerationNed(2 * dt, 3.0), a);  // the step's end (RK4's last stage) has its slope
  EXPECT_EQ(a.z(), 0.0);                          // horizontal
}

// A vertical current through a shear: the water's acceleration is U_down dU/d(depth) (the
// advective part of the material derivative). Tolerance 1e-15.
TEST(WaterCurrent, VerticalCurrentThroughAShearAccelerates) {
  CurrentSpec spec;
  spec.constant_ned_m_s = Vec3(0.0, 0.0, 0.05);
  spec.profile = {{0.0, 0.2, 0.0}, {10.0, 0.0, 0.0}};
  WaterCurrent c(spec, 1);
  EXPECT_TRUE(c.accelerates());
  EXPECT_LT((c.accelerationNed(0.0, 4.0) - Vec3(0.05 * -0.02, 0.0, 0.0)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(c.accelerationNed(0.0, 12.0), Vec3::Zero());
}

// Same seed, same current to the bit; another seed, another one. The first values are draws of
// the stationary distribution: over 4000 seeds their mean is the process's mean within 4 standard
// errors (sigma / sqrt(4000)) and their variance sigma^2 within 4 (sigma^2 sqrt(2 / 4000)).
TEST(WaterCurrent, DeterministicPerSeedAndStationaryFromTheStart) {
  CurrentSpec spec;
  spec.gauss_markov = true;
  spec.speed = {0.3, 0.05, 0.5};
  spec.direction = {1.0, 0.2, 0.05};
  WaterCurrent a(spec, 42), b(spec, 42), other(spec, 43);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    a.beginStep(i * 0.01, 0.01);
    b.beginStep(i * 0.01, 0.01);
    other.beginStep(i * 0.01, 0.01);
    ASSERT_EQ(a.speedMS(), b.speedMS());
    ASSERT_EQ(a.directionRad(), b.directionRad());
    differs = differs || a.speedMS() != other.speedMS();
  }
  EXPECT_TRUE(differs);
  const int seeds = 4000;
  double sum = 0.0, sum2 = 0.0;
  for (int s = 0; s < seeds; ++s) {
    const double x = WaterCurrent(spec, static_cast<std::uint64_t>(s)).speedMS();
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / seeds, var = sum2 / seeds - mean * mean;
  EXPECT_NEAR(mean, 0.3, 4.0 * 0.05 / std::sqrt(seeds));
  EXPECT_NEAR(var, 0.05 * 0.05, 4.0 * 0.05 * 0.05 * std::sqrt(2.0 / seeds));
}

}  // namespace
}  // namespace auvsim
