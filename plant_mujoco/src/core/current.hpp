// The water current over ground at the vehicle (NED, m/s), the sum of three parts, each optional:
//   - a constant, uniform vector (environment.current_ned_m_s);
//   - a horizontal current against depth: a table of (depth, speed, direction) rows whose north
//     and east components are interpolated linearly in depth and held beyond the first and last
//     rows (environment.current_profile);
//   - a horizontal current whose speed and direction are two first-order Gauss-Markov processes,
//     each with its own mean, long-run standard deviation and rate, the same at every depth
//     (environment.current_gauss_markov).
// Pure C++ (Eigen, no MuJoCo, no LCM). docs/physics.md, "Current".
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "core/units.hpp"

namespace auvsim {

// One first-order Gauss-Markov process x with mean m, long-run standard deviation sigma and
// rate mu (correlation time 1/mu), dx = -mu (x - m) dt + sigma sqrt(2 mu) dW, and optional limits.
struct GaussMarkovSpec {
  double mean = 0.0;
  double std = 0.0;       // sigma >= 0, the stationary standard deviation (not a per-step one)
  double mu_per_s = 1.0;  // mu > 0 [1/s]
  double min = -std::numeric_limits<double>::infinity();  // the value is clamped to [min, max]
  double max = std::numeric_limits<double>::infinity();
};

// Throws std::invalid_argument naming `what` unless mu > 0, sigma >= 0, every number finite
// (limits may be infinite) and min <= mean <= max.
void checkGaussMarkov(const GaussMarkovSpec& spec, const char* what);

// The process discretised exactly: over a step dt,
//   x(k+1) = m + e^(-mu dt) (x(k) - m) + sigma sqrt(1 - e^(-2 mu dt)) n,  n ~ N(0, 1),
// which has E = m, Var = sigma^2 and autocorrelation e^(-mu |tau|) whatever the step, then
// clamped to the limits (the closed forms hold while the limits are not reached).
class GaussMarkov {
 public:
  // Starts at `initial` (clamped).
  GaussMarkov(const GaussMarkovSpec& spec, double initial);
  // One step of dt_s > 0 with the standard normal draw n; returns the new value.
  double step(double dt_s, double n);
  double value() const { return x_; }
  const GaussMarkovSpec& spec() const { return spec_; }

 private:
  GaussMarkovSpec spec_;
  double x_;
};

// One row of the table against depth: the horizontal current at depth_m.
struct CurrentProfileRow {
  double depth_m = 0.0;        // below the surface [m]; rows strictly increasing
  double speed_m_s = 0.0;      // >= 0
  double direction_rad = 0.0;  // towards which the water flows, clockwise from north
};

struct CurrentSpec {
  Vec3 constant_ned_m_s = Vec3::Zero();
  std::vector<CurrentProfileRow> profile;  // empty: no current against depth
  bool gauss_markov = false;               // the Gauss-Markov part is on
  GaussMarkovSpec speed;                   // [m/s]
  GaussMarkovSpec direction;               // [rad] towards which the water flows, clockwise from north
};

// Throws std::invalid_argument unless the profile's depths are finite and strictly increasing,
// its speeds >= 0 and finite, and the Gauss-Markov parts pass checkGaussMarkov.
void checkCurrent(const CurrentSpec& spec);

// The table's horizontal current (north, east, 0) at depth_m [m/s]: its north and east
// components interpolated linearly between the rows around depth_m, the first row's above it and
// the last row's below it; zero for an empty table.
Vec3 profileCurrentNed(const std::vector<CurrentProfileRow>& profile, double depth_m);
// d/d(depth) of profileCurrentNed at depth_m [1/s]: the slope of the segment [z_i, z_i+1) that
// holds depth_m; zero above the first and below the last row.
Vec3 profileShearNed(const std::vector<CurrentProfileRow>& profile, double depth_m);

// The horizontal vector (s cos d, s sin d, 0) of speed s and direction d (from north clockwise).
inline Vec3 horizontalNed(double speed_m_s, double direction_rad) {
  return Vec3(speed_m_s * std::cos(direction_rad), speed_m_s * std::sin(direction_rad), 0.0);
}

// The current of a CurrentSpec over a run. The Gauss-Markov part is drawn once per physics step:
// beginStep(t, dt) draws its value at t + dt (speed first, then direction, from a generator of
// its own seeded from the run's seed, so turning the current on changes no sensor's noise), and
// within the step the part goes linearly from its value at t to that one, so the water's
// acceleration is finite and the part's velocity change over the step is exactly the jump. Both
// processes start from a draw of their stationary distribution N(mean, sigma^2), so a run is
// stationary from t = 0.
class WaterCurrent {
 public:
  WaterCurrent(const CurrentSpec& spec, std::uint64_t seed);

  // The Gauss-Markov part over [t_s, t_s + dt_s]; nothing without one (no draw).
  void beginStep(double t_s, double dt_s);

  // The water's velocity over ground at time t_s and depth depth_m, NED [m/s].
  Vec3 velocityNed(double t_s, double depth_m) const;
  // The water's own acceleration there, the material derivative DU/Dt = dU/dt + U_down dU/d(depth)
  // (the profile is steady and horizontally uniform, the Gauss-Markov part uniform in space),
  // NED [m/s^2]; zero unless accelerates().
  Vec3 accelerationNed(double t_s, double depth_m) const;
  // The water accelerates somewhere: a Gauss-Markov part, or a vertical current through a profile.
  bool accelerates() const { return accelerates_; }
  // Only the constant part: velocityNed is constant_ned_m_s at every time and depth.
  bool constant() const { return !spec_.gauss_markov && spec_.profile.empty(); }

  // The Gauss-Markov part's speed [m/s] and direction [rad] at the end of the last step.
  double speedMS() const { return speed_.value(); }
  double directionRad() const { return direction_.value(); }
  const CurrentSpec& spec() const { return spec_; }

 private:
  Vec3 gaussMarkovNed(double t_s) const;

  CurrentSpec spec_;
  bool accelerates_ = false;
  // Seeded with std::seed_seq over the run seed's two 32-bit halves and a fixed stream number:
  // not the sensors' generator (seeded with the run's seed itself) nor a neighbouring seed's.
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  GaussMarkov speed_;
  GaussMarkov direction_;
  double step_start_s_ = 0.0, step_end_s_ = -1.0;  // the step being taken (none yet: end < start)
  Vec3 gm_start_ned_ = Vec3::Zero(), gm_end_ned_ = Vec3::Zero();
};

}  // namespace auvsim
