// Thruster model (thesis sec. 3.4.2, 5.2, 6.1): a normalized command c in [-1, 1] goes through a
// dead band and a static thrust curve (separate forward and backward slopes - the thesis's
// "propeller direction" block), saturation, then a first- or second-order lag. Electrical power
// follows momentum theory from the rated point, P = P_rated |T / T_rated|^1.5, and is integrated
// into energy. Pure C++, no MuJoCo, no LCM.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/units.hpp"

namespace auvsim {

enum class ThrustCurve {
  kLinear,     // T = forward_max_n * c (c >= 0), backward_max_n * c (c < 0)
  kQuadratic,  // T = forward_max_n * c|c| (c >= 0), backward_max_n * c|c| (c < 0): propeller law
  kTable,      // piecewise-linear through table_points (command, thrust N), sorted by command,
               // strictly increasing in both, passing through (0, 0); held at the end
               // values for commands outside the table
};

enum class ThrustLag {
  kNone,
  kFirstOrder,   // T' = (T_static - T) / time_constant_s
  kSecondOrder,  // T'' = omega_n^2 (T_static - T) - 2 zeta omega_n T'  (thesis table 5.2)
};

struct ThrusterSpec {
  std::string name;
  Vec3 position_body_m = Vec3::Zero();  // thruster site relative to CG, body frame [m]
  Vec3 direction_body = Vec3::UnitX();  // unit vector of positive thrust, body frame
  ThrustCurve curve = ThrustCurve::kLinear;
  double forward_max_n = 0.0;   // thrust at c = +1 [N] (> 0)
  double backward_max_n = 0.0;  // magnitude of thrust at c = -1 [N] (> 0); the "reduced backward slope"
  std::vector<std::pair<double, double>> table_points;  // kTable only
  double dead_band = 0.0;       // |c| below this gives zero thrust; the rest of the range is
                                // rescaled so the curve stays continuous: c_eff = sign(c)(|c|-db)/(1-db)
  double max_thrust_n = 0.0;    // saturation of |T_static| [N]; 0 = none beyond the curve
  ThrustLag lag = ThrustLag::kNone;
  double time_constant_s = 0.0;  // kFirstOrder
  double omega_n_rad_s = 0.0;    // kSecondOrder
  double zeta = 1.0;             // kSecondOrder
  double rated_thrust_n = 1.0;   // rated point for the power law [N]
  double rated_power_w = 0.0;    // electrical power at rated thrust [W]
  double max_rpm = 0.0;          // shaft speed reported at |c_eff| = 1 [rev/min]
};

// Static thrust [N] for a command, after clamping c to [-1, 1], dead band, curve and saturation.
double staticThrust(const ThrusterSpec& spec, double command);

// Inverse of staticThrust: the command in [-1, 1] that gives `thrust_n` in steady state.
// Thrust beyond what the curve can deliver maps to +/-1; a thrust held at max_thrust_n maps to
// the command where the curve reaches it. Zero thrust maps to 0.
// For thrusts inside the range, staticThrust(spec, inverseStaticThrust(spec, T)) == T.
double inverseStaticThrust(const ThrusterSpec& spec, double thrust_n);

// Electrical power [W] at thrust T: rated_power_w * |T / rated_thrust_n|^1.5.
double electricalPower(const ThrusterSpec& spec, double thrust_n);

// One thruster's dynamic state.
class Thruster {
 public:
  explicit Thruster(ThrusterSpec spec);

  // Sets the commanded value (clamped to [-1, 1]); takes effect from the next step().
  void setCommand(double command);
  // Advances the lag and the energy integral by dt_s [s].
  void step(double dt_s);

  const ThrusterSpec& spec() const { return spec_; }
  double command() const { return command_; }        // clamped command in use
  double thrust() const { return thrust_n_; }         // delivered thrust [N]
  double power() const;                               // electrical power now [W]
  double energy() const { return energy_j_; }         // energy since construction [J]
  // max_rpm * c_eff, where c_eff is the dead-band-rescaled command (see dead_band) that gives
  // thrust() in steady state; equal to the raw command when dead_band = 0. The shaft stands
  // still inside the dead band, so the reported speed goes to 0 with the thrust. [rev/min]
  double shaftSpeedRpm() const;

 private:
  ThrusterSpec spec_;
  double command_ = 0.0;
  double thrust_n_ = 0.0;
  double thrust_rate_n_s_ = 0.0;  // second-order lag state
  double energy_j_ = 0.0;
};

}  // namespace auvsim
