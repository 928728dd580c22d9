// The water current: constant part, table against depth, Gauss-Markov speed and direction.
#include "core/current.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace auvsim {
namespace {

constexpr std::uint32_t kCurrentStream = 0x63757272;  // "curr": the current's generator stream

double clamp(double x, const GaussMarkovSpec& s) { return std::min(std::max(x, s.min), s.max); }

[[noreturn]] void bad(const std::string& what, const std::string& expected) {
  throw std::invalid_argument(what + ": expected " + expected);
}

}  // namespace

void checkGaussMarkov(const GaussMarkovSpec& s, const char* what) {
  const std::string w(what);
  if (!std::isfinite(s.mean)) bad(w + ".mean", "a finite number");
  if (!std::isfinite(s.std) || s.std < 0.0) bad(w + ".std", "a finite number >= 0");
  if (!std::isfinite(s.mu_per_s) || !(s.mu_per_s > 0.0)) bad(w + ".mu_per_s", "a finite number > 0");
  if (std::isnan(s.min) || std::isnan(s.max) || s.min > s.mean || s.max < s.mean) {
    bad(w + ".min/max", "limits around the mean (min <= mean <= max)");
  }
}

GaussMarkov::GaussMarkov(const GaussMarkovSpec& spec, double initial) : spec_(spec), x_(clamp(initial, spec)) {}

double GaussMarkov::step(double dt_s, double n) {
  if (!(dt_s > 0.0)) throw std::invalid_argument("GaussMarkov::step: dt_s must be > 0");
  const double a = std::exp(-spec_.mu_per_s * dt_s);
  // sqrt(1 - a^2) as -expm1(-2 mu dt), exact also for mu dt far below the double's epsilon.
  const double b = spec_.std * std::sqrt(-std::expm1(-2.0 * spec_.mu_per_s * dt_s));
  x_ = clamp(spec_.mean + a * (x_ - spec_.mean) + b * n, spec_);
  return x_;
}

void checkCurrent(const CurrentSpec& spec) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(spec.constant_ned_m_s[i])) bad("current_ned_m_s", "finite numbers");
  }
  for (std::size_t i = 0; i < spec.profile.size(); ++i) {
    const CurrentProfileRow& r = spec.profile[i];
    const std::string row = "current_profile[" + std::to_string(i) + "]";
    if (!std::isfinite(r.depth_m)) bad(row + ".depth_m", "a finite number");
    if (!std::isfinite(r.speed_m_s) || r.speed_m_s < 0.0) bad(row + ".speed_m_s", "a finite number >= 0");
    if (!std::isfinite(r.direction_rad)) bad(row + ".direction_rad", "a finite number");
    if (i > 0 && !(r.depth_m > spec.profile[i - 1].depth_m)) bad(row + ".depth_m", "depths strictly increasing");
  }
  if (spec.gauss_markov) {
    checkGaussMarkov(spec.speed, "current_gauss_markov.speed");
    checkGaussMarkov(spec.direction, "current_gauss_markov.direction");
  }
}

Vec3 profileCurrentNed(const std::vector<CurrentProfileRow>& profile, double depth_m) {
  if (profile.empty()) return Vec3::Zero();
  auto at = [](const CurrentProfileRow& r) { return horizontalNed(r.speed_m_s, r.direction_rad); };
  if (depth_m <= profile.front().depth_m) return at(profile.front());
  if (depth_m >= profile.back().depth_m) return at(profile.back());
  // The first row deeper than depth_m; the one before it is at or above.
  const auto hi = std::upper_bound(profile.begin(), profile.end(), depth_m,
                                   [](double z, const CurrentProfileRow& r) { return z < r.depth_m; });
  const auto lo = hi - 1;
  const double w = (depth_m - lo->depth_m) / (hi->depth_m - lo->depth_m);
  return (1.0 - w) * at(*lo) + w * at(*hi);
}

Vec3 profileShearNed(const std::vector<CurrentProfileRow>& profile, double depth_m) {
  if (profile.size() < 2 || depth_m < profile.front().depth_m || depth_m >= profile.back().depth_m) {
    return Vec3::Zero();
  }
  const auto hi = std::upper_bound(profile.begin(), profile.end(), depth_m,
                                   [](double z, const CurrentProfileRow& r) { return z < r.depth_m; });
  const auto lo = hi - 1;
  return (horizontalNed(hi->speed_m_s, hi->direction_rad) - horizontalNed(lo->speed_m_s, lo->direction_rad)) /
         (hi->depth_m - lo->depth_m);
}

WaterCurrent::WaterCurrent(const CurrentSpec& spec, std::uint64_t seed)
    : spec_(spec), speed_(spec.speed, spec.speed.mean), direction_(spec.direction, spec.direction.mean) {
  checkCurrent(spec_);
  std::seed_seq seq{static_cast<std::uint32_t>(seed & 0xffffffffu), static_cast<std::uint32_t>(seed >> 32),
                    kCurrentStream};
  rng_.seed(seq);
  if (spec_.gauss_markov) {
    // Stationary from the start: x(0) ~ N(mean, sigma^2) (clamped).
    const double n_speed = normal_(rng_);
    const double n_direction = normal_(rng_);
    speed_ = GaussMarkov(spec_.speed, spec_.speed.mean + spec_.speed.std * n_speed);
    direction_ = GaussMarkov(spec_.direction, spec_.direction.mean + spec_.direction.std * n_direction);
    gm_start_ned_ = gm_end_ned_ = horizontalNed(speed_.value(), direction_.value());
  }
  accelerates_ = spec_.gauss_markov || (spec_.constant_ned_m_s.z() != 0.0 && spec_.profile.size() >= 2);
}

void WaterCurrent::beginStep(double t_s, double dt_s) {
  if (!spec_.gauss_markov) return;
  const double n_speed = normal_(rng_);
  const double n_direction = normal_(rng_);
  gm_start_ned_ = gm_end_ned_;
  speed_.step(dt_s, n_speed);
  direction_.step(dt_s, n_direction);
  gm_end_ned_ = horizontalNed(speed_.value(), direction_.value());
  step_start_s_ = t_s;
  step_end_s_ = t_s + dt_s;
}

Vec3 WaterCurrent::gaussMarkovNed(double t_s) const {
  // Before the first step and from the end of the step on: the value at the step's end.
  if (step_end_s_ < step_start_s_ || t_s >= step_end_s_) return gm_end_ned_;
  if (t_s <= step_start_s_) return gm_start_ned_;
  const double w = (t_s - step_start_s_) / (step_end_s_ - step_start_s_);
  return gm_start_ned_ + w * (gm_end_ned_ - gm_start_ned_);
}

Vec3 WaterCurrent::velocityNed(double t_s, double depth_m) const {
  if (constant()) return spec_.constant_ned_m_s;
  Vec3 v = spec_.constant_ned_m_s;
  if (!spec_.profile.empty()) v += profileCurrentNed(spec_.profile, depth_m);
  if (spec_.gauss_markov) v += gaussMarkovNed(t_s);
  return v;
}

Vec3 WaterCurrent::accelerationNed(double t_s, double depth_m) const {
  Vec3 a = Vec3::Zero();
  if (!accelerates_) return a;
  // The Gauss-Markov part's slope over the step that holds t_s (its ends included: MuJoCo's RK4
  // evaluates both); none before the first step.
  if (spec_.gauss_markov && step_end_s_ > step_start_s_ && t_s >= step_start_s_ - 1e-12 &&
      t_s <= step_end_s_ + 1e-12) {
    a += (gm_end_ned_ - gm_start_ned_) / (step_end_s_ - step_start_s_);
  }
  if (spec_.profile.size() >= 2) a += spec_.constant_ned_m_s.z() * profileShearNed(spec_.profile, depth_m);
  return a;
}

}  // namespace auvsim
