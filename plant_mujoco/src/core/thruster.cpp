// Thruster model: dead band, static thrust curve, saturation, first/second-order lag, power and
// energy (Helgason 2012 sec. 3.4.2, 5.2, 6.1). See thruster.hpp for the contract.
//
// Integration: both lags are advanced with their EXACT discretization for a static thrust held
// constant over the step (zero-order hold), so the result does not depend on dt:
//   first order:  T += (1 - exp(-dt/tau)) (T_static - T)
//   second order: [T - T_static, T'] propagated by the 2x2 matrix exponential exp(A dt),
//                 A = [0 1; -omega_n^2 -2 zeta omega_n].
// Energy is the trapezoidal integral of power over the step (exact for constant thrust);
// without lag the new thrust holds for the whole step, so the rectangle rule with it is used.
#include "core/thruster.hpp"

#include <algorithm>
#include <cmath>

namespace auvsim {
namespace {

double clampCommand(double command) {
  if (std::isnan(command)) return 0.0;
  return std::clamp(command, -1.0, 1.0);
}

// Dead band in [0, 1); a value >= 1 would leave no usable range.
double deadBand(const ThrusterSpec& spec) { return std::max(0.0, spec.dead_band); }

// c_eff = sign(c) (|c| - db) / (1 - db) for |c| > db, else 0.
double effectiveCommand(const ThrusterSpec& spec, double command) {
  const double c = clampCommand(command);
  const double db = deadBand(spec);
  if (db >= 1.0 || std::abs(c) <= db) return 0.0;
  const double magnitude = (std::abs(c) - db) / (1.0 - db);
  return std::copysign(magnitude, c);
}

// Inverse of effectiveCommand for c_eff in [-1, 1] (0 maps to 0, not to the band edge).
double commandFromEffective(const ThrusterSpec& spec, double c_eff) {
  if (c_eff == 0.0) return 0.0;
  const double db = std::min(deadBand(spec), 1.0);
  return std::copysign(db + std::abs(c_eff) * (1.0 - db), c_eff);
}

// Piecewise-linear table, held at its end values outside the tabulated commands.
double tableThrust(const ThrusterSpec& spec, double c_eff) {
  const auto& pts = spec.table_points;
  if (pts.empty()) return 0.0;
  if (c_eff <= pts.front().first) return pts.front().second;
  if (c_eff >= pts.back().first) return pts.back().second;
  const auto hi = std::upper_bound(pts.begin(), pts.end(), c_eff,
                                   [](double c, const std::pair<double, double>& p) {
                                     return c < p.first;
                                   });
  const auto lo = hi - 1;
  const double s = (c_eff - lo->first) / (hi->first - lo->first);
  return lo->second + s * (hi->second - lo->second);
}

double tableCommand(const ThrusterSpec& spec, double thrust_n) {
  const auto& pts = spec.table_points;
  if (pts.empty()) return 0.0;
  if (thrust_n <= pts.front().second) return pts.front().first;
  if (thrust_n >= pts.back().second) return pts.back().first;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    if (thrust_n <= pts[i].second) {
      const auto& lo = pts[i - 1];
      const auto& hi = pts[i];
      const double s = (thrust_n - lo.second) / (hi.second - lo.second);
      return lo.first + s * (hi.first - lo.first);
    }
  }
  return pts.back().first;
}

// Unsaturated curve thrust [N] at an effective command.
double curveThrust(const ThrusterSpec& spec, double c_eff) {
  const double slope_n = c_eff >= 0.0 ? spec.forward_max_n : spec.backward_max_n;
  switch (spec.curve) {
    case ThrustCurve::kLinear:
      return slope_n * c_eff;
    case ThrustCurve::kQuadratic:
      return slope_n * c_eff * std::abs(c_eff);
    case ThrustCurve::kTable:
      return tableThrust(spec, c_eff);
  }
  return 0.0;
}

// Effective command that gives `thrust_n` on the unsaturated curve (thrust inside its range).
double curveCommand(const ThrusterSpec& spec, double thrust_n) {
  const double slope_n = thrust_n >= 0.0 ? spec.forward_max_n : spec.backward_max_n;
  switch (spec.curve) {
    case ThrustCurve::kLinear:
      return slope_n > 0.0 ? thrust_n / slope_n : 0.0;
    case ThrustCurve::kQuadratic:
      return slope_n > 0.0 ? std::copysign(std::sqrt(std::abs(thrust_n) / slope_n), thrust_n) : 0.0;
    case ThrustCurve::kTable:
      return tableCommand(spec, thrust_n);
  }
  return 0.0;
}

// Elements of exp(M t) = C I + S t M for a 2x2 M with M^2 = q2 I (Cayley-Hamilton):
// C = cosh(q t), S = sinh(q t)/(q t), continued to cos / sin for q2 < 0 and by series near 0.
void coshSinhc(double q2_t2, double* c, double* s) {
  if (std::abs(q2_t2) < 1e-8) {
    *c = 1.0 + 0.5 * q2_t2;
    *s = 1.0 + q2_t2 / 6.0;
  } else if (q2_t2 > 0.0) {
    const double x = std::sqrt(q2_t2);
    *c = std::cosh(x);
    *s = std::sinh(x) / x;
  } else {
    const double x = std::sqrt(-q2_t2);
    *c = std::cos(x);
    *s = std::sin(x) / x;
  }
}

}  // namespace

double staticThrust(const ThrusterSpec& spec, double command) {
  const double thrust_n = curveThrust(spec, effectiveCommand(spec, command));
  if (spec.max_thrust_n > 0.0) {
    return std::clamp(thrust_n, -spec.max_thrust_n, spec.max_thrust_n);
  }
  return thrust_n;
}

double inverseStaticThrust(const ThrusterSpec& spec, double thrust_n) {
  if (std::isnan(thrust_n) || thrust_n == 0.0) return 0.0;
  // The curve's own ends, not the saturation's: a thrust held at max_thrust_n comes from the
  // command where the curve reaches it (so the shaft speed follows the thrust, not the command).
  const double max_forward_n = curveThrust(spec, 1.0);
  const double max_backward_n = curveThrust(spec, -1.0);  // negative
  if (thrust_n >= max_forward_n) return 1.0;
  if (thrust_n <= max_backward_n) return -1.0;
  const double c_eff = std::clamp(curveCommand(spec, thrust_n), -1.0, 1.0);
  return commandFromEffective(spec, c_eff);
}

double electricalPower(const ThrusterSpec& spec, double thrust_n) {
  if (!(spec.rated_thrust_n > 0.0)) return 0.0;
  return spec.rated_power_w * std::pow(std::abs(thrust_n / spec.rated_thrust_n), 1.5);
}

Thruster::Thruster(ThrusterSpec spec) : spec_(std::move(spec)) {}

void Thruster::setCommand(double command) { command_ = clampCommand(command); }

void Thruster::step(double dt_s) {
  if (!(dt_s > 0.0)) return;
  const double target_n = staticThrust(spec_, command_);
  const double power_before_w = power();
  bool instantaneous = false;

  switch (spec_.lag) {
    case ThrustLag::kNone:
      instantaneous = true;
      break;
    case ThrustLag::kFirstOrder:
      if (spec_.time_constant_s > 0.0) {
        thrust_n_ += (1.0 - std::exp(-dt_s / spec_.time_constant_s)) * (target_n - thrust_n_);
      } else {
        instantaneous = true;
      }
      break;
    case ThrustLag::kSecondOrder:
      if (spec_.omega_n_rad_s > 0.0) {
        const double w = spec_.omega_n_rad_s;
        const double zw = spec_.zeta * w;
        // exp(A dt) = exp(s dt) (C I + S dt (A - s I)), s = -zeta w, (A - s I)^2 = w^2(zeta^2-1) I.
        double c = 1.0;
        double s = 1.0;
        coshSinhc(w * w * (spec_.zeta * spec_.zeta - 1.0) * dt_s * dt_s, &c, &s);
        const double decay = std::exp(-zw * dt_s);
        const double sdt = s * dt_s;
        const double err_n = thrust_n_ - target_n;
        const double rate_n_s = thrust_rate_n_s_;
        thrust_n_ = target_n + decay * ((c + sdt * zw) * err_n + sdt * rate_n_s);
        thrust_rate_n_s_ = decay * (-sdt * w * w * err_n + (c - sdt * zw) * rate_n_s);
      } else {
        instantaneous = true;
      }
      break;
  }

  if (instantaneous) {
    thrust_n_ = target_n;
    thrust_rate_n_s_ = 0.0;
    energy_j_ += power() * dt_s;
  } else {
    energy_j_ += 0.5 * (power_before_w + power()) * dt_s;
  }
}

double Thruster::power() const { return electricalPower(spec_, thrust_n_); }

double Thruster::shaftSpeedRpm() const {
  return spec_.max_rpm * effectiveCommand(spec_, inverseStaticThrust(spec_, thrust_n_));
}

}  // namespace auvsim
