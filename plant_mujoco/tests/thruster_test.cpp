// Unit tests of the thruster model (core/thruster.hpp): static curves, dead band, saturation,
// inverse, lags against their closed-form step responses, power law, energy, shaft speed.
#include "core/thruster.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace auvsim {
namespace {

ThrusterSpec linearSpec() {  // TSL IntegratedThruster 50 mm: 12 N forward, reduced backward slope
  ThrusterSpec s;
  s.name = "tsl50";
  s.curve = ThrustCurve::kLinear;
  s.forward_max_n = 12.0;
  s.backward_max_n = 6.0;
  s.rated_thrust_n = 12.0;
  s.rated_power_w = 100.0;
  return s;
}

ThrusterSpec quadraticSpec() {  // Gavia stern propeller law (docs/physics.md, Thrusters: an assumption): T = 60 c|c|
  ThrusterSpec s;
  s.name = "stern";
  s.curve = ThrustCurve::kQuadratic;
  s.forward_max_n = 60.0;
  s.backward_max_n = 30.0;
  s.max_rpm = 2000.0;
  s.rated_thrust_n = 60.0;
  s.rated_power_w = 300.0;
  return s;
}

ThrusterSpec tableSpec() {
  ThrusterSpec s;
  s.name = "table";
  s.curve = ThrustCurve::kTable;
  s.table_points = {{-1.0, -30.0}, {-0.5, -10.0}, {0.0, 0.0}, {0.5, 20.0}, {1.0, 50.0}};
  return s;
}

// ---------------------------------------------------------------- static curves

// T = 12 c forward, 6 c backward; commands beyond [-1, 1] are clamped. Tolerance 1e-12 N.
TEST(StaticThrust, LinearForwardAndBackwardSlopes) {
  const ThrusterSpec s = linearSpec();
  EXPECT_NEAR(staticThrust(s, 0.0), 0.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, 0.5), 6.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, 1.0), 12.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, -0.5), -3.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, -1.0), -6.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, 2.0), 12.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, -3.0), -6.0, 1e-12);
}

// Propeller law T = T_max c|c|: quarter thrust at half command, odd in c. Tolerance 1e-12 N.
TEST(StaticThrust, QuadraticPropellerLaw) {
  const ThrusterSpec s = quadraticSpec();
  EXPECT_NEAR(staticThrust(s, 0.5), 15.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, 1.0), 60.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, -0.5), -7.5, 1e-12);
  EXPECT_NEAR(staticThrust(s, -1.0), -30.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, 0.1), 0.6, 1e-12);
}

// Linear interpolation between table points: midpoints are the mean of neighbours; nodes exact.
// Tolerance 1e-12 N.
TEST(StaticThrust, TableInterpolation) {
  const ThrusterSpec s = tableSpec();
  EXPECT_NEAR(staticThrust(s, 0.5), 20.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, 0.25), 10.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, 0.75), 35.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, 0.9), 44.0, 1e-12);   // 20 + 0.8 * 30
  EXPECT_NEAR(staticThrust(s, -0.75), -20.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, -0.1), -2.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, 1.0), 50.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, -1.0), -30.0, 1e-12);
}

// Dead band db = 0.1: zero inside, and the rest rescaled, c_eff = (|c| - 0.1)/0.9, so the curve
// is continuous at the band edge and reaches full thrust at c = 1. Linear 12 N: T(0.55) =
// 12 * 0.45/0.9 = 6 N. Continuity: |T(db + d)| <= 12 d / 0.9 (+1e-15). Tolerance 1e-12 N.
TEST(StaticThrust, DeadBandZeroAndContinuousAtEdge) {
  ThrusterSpec s = linearSpec();
  s.dead_band = 0.1;
  EXPECT_EQ(staticThrust(s, 0.05), 0.0);
  EXPECT_EQ(staticThrust(s, -0.05), 0.0);
  EXPECT_EQ(staticThrust(s, 0.1), 0.0);
  EXPECT_EQ(staticThrust(s, -0.1), 0.0);
  for (double d : {1e-3, 1e-6, 1e-9}) {
    EXPECT_LE(std::abs(staticThrust(s, 0.1 + d)), 12.0 * d / 0.9 + 1e-15) << d;
    EXPECT_GT(staticThrust(s, 0.1 + d), 0.0) << d;
    EXPECT_LE(std::abs(staticThrust(s, -0.1 - d)), 6.0 * d / 0.9 + 1e-15) << d;
  }
  EXPECT_NEAR(staticThrust(s, 0.55), 6.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, 1.0), 12.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, -1.0), -6.0, 1e-12);
}

// Saturation |T| <= max_thrust_n: 60 N curve capped at 40 N (and the 50 N backward side too).
// Tolerance 1e-12 N.
TEST(StaticThrust, Saturation) {
  ThrusterSpec s = linearSpec();
  s.forward_max_n = 60.0;
  s.backward_max_n = 50.0;
  s.max_thrust_n = 40.0;
  EXPECT_NEAR(staticThrust(s, 0.5), 30.0, 1e-12);   // below the cap: the curve
  EXPECT_NEAR(staticThrust(s, 0.8), 40.0, 1e-12);   // 48 N capped
  EXPECT_NEAR(staticThrust(s, 1.0), 40.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, -0.6), -30.0, 1e-12);
  EXPECT_NEAR(staticThrust(s, -1.0), -40.0, 1e-12);
}

// ---------------------------------------------------------------- inverse

// Round trip staticThrust(inverseStaticThrust(T)) == T over a grid of thrusts inside the range,
// for every curve, with and without dead band and saturation; the inverse stays in [-1, 1].
// Thrusts beyond the curve map to +/-1, the saturation thrust to where the curve reaches it,
// zero to 0. Tolerance 1e-9 N.
TEST(InverseStaticThrust, RoundTripAllCurvesAndSaturatesOutside) {
  std::vector<ThrusterSpec> specs;
  for (const ThrusterSpec& base : {linearSpec(), quadraticSpec(), tableSpec()}) {
    for (double dead_band : {0.0, 0.1}) {
      for (double max_thrust_n : {0.0, 9.0}) {
        ThrusterSpec s = base;
        s.dead_band = dead_band;
        s.max_thrust_n = max_thrust_n;
        specs.push_back(s);
      }
    }
  }
  for (const ThrusterSpec& s : specs) {
    SCOPED_TRACE(s.name + " db=" + std::to_string(s.dead_band) + " max=" + std::to_string(s.max_thrust_n));
    const double t_max = staticThrust(s, 1.0);
    const double t_min = staticThrust(s, -1.0);
    ASSERT_GT(t_max, 0.0);
    ASSERT_LT(t_min, 0.0);
    const int n = 400;
    for (int i = 1; i < n; ++i) {
      const double thrust_n = t_min + (t_max - t_min) * i / n;
      const double c = inverseStaticThrust(s, thrust_n);
      EXPECT_GE(c, -1.0);
      EXPECT_LE(c, 1.0);
      EXPECT_NEAR(staticThrust(s, c), thrust_n, 1e-9) << thrust_n;
    }
    EXPECT_EQ(inverseStaticThrust(s, 0.0), 0.0);
    EXPECT_NEAR(staticThrust(s, inverseStaticThrust(s, t_max)), t_max, 1e-9);
    EXPECT_NEAR(staticThrust(s, inverseStaticThrust(s, t_min)), t_min, 1e-9);
    ThrusterSpec unsaturated = s;
    unsaturated.max_thrust_n = 0.0;
    // Held at the saturation: where the curve reaches it, short of full; else the curve's end.
    if (staticThrust(unsaturated, 1.0) > t_max) {
      EXPECT_LT(inverseStaticThrust(s, t_max), 1.0);
    } else {
      EXPECT_EQ(inverseStaticThrust(s, t_max), 1.0);
      EXPECT_EQ(inverseStaticThrust(s, 1.5 * t_max), 1.0);
    }
    if (staticThrust(unsaturated, -1.0) < t_min) {
      EXPECT_GT(inverseStaticThrust(s, t_min), -1.0);
    } else {
      EXPECT_EQ(inverseStaticThrust(s, t_min), -1.0);
      EXPECT_EQ(inverseStaticThrust(s, 1.5 * t_min), -1.0);
    }
    EXPECT_EQ(inverseStaticThrust(s, 1e6), 1.0);  // beyond the curve
    EXPECT_EQ(inverseStaticThrust(s, -1e6), -1.0);
  }
}

// ---------------------------------------------------------------- power and energy

// Momentum theory: P = P_rated |T/T_rated|^1.5. TSL 100 mm: 300 W at 56 N (thesis sec. 6.1).
//   P(56) = 300, P(-56) = 300, P(28) = 300 / 2^1.5 = 106.06601717798213, P(112) = 300 * 2^1.5 =
//   848.5281374238571, P(0) = 0.  Tolerance 1e-9 W.
TEST(ElectricalPower, MomentumTheoryPowerLaw) {
  ThrusterSpec s;
  s.rated_thrust_n = 56.0;
  s.rated_power_w = 300.0;
  EXPECT_NEAR(electricalPower(s, 56.0), 300.0, 1e-9);
  EXPECT_NEAR(electricalPower(s, -56.0), 300.0, 1e-9);
  EXPECT_NEAR(electricalPower(s, 28.0), 106.06601717798213, 1e-9);
  EXPECT_NEAR(electricalPower(s, -28.0), 106.06601717798213, 1e-9);
  EXPECT_NEAR(electricalPower(s, 112.0), 848.5281374238571, 1e-9);
  EXPECT_EQ(electricalPower(s, 0.0), 0.0);
}

// Constant thrust: TSL 50 mm (100 W at 12 N) held at c = 0.5 -> T = 6 N, P = 100 / 2^1.5 =
// 35.35533905932738 W; over 20 s the energy is P t = 707.1067811865476 J. No lag, so the thrust
// is constant from the first step. Tolerance 1e-9 relative.
TEST(Thruster, EnergyOfConstantThrustRunIsPowerTimesTime) {
  Thruster thruster(linearSpec());
  thruster.setCommand(0.5);
  const double dt_s = 0.005;
  const int steps = 4000;  // 20 s
  for (int i = 0; i < steps; ++i) thruster.step(dt_s);
  EXPECT_NEAR(thruster.thrust(), 6.0, 1e-12);
  EXPECT_NEAR(thruster.power(), 35.35533905932738, 1e-9);
  EXPECT_NEAR(thruster.energy(), 707.1067811865476, 1e-9 * 707.1067811865476);
}

// Energy is non-decreasing and zero before any step; a zero command costs nothing. Exact.
TEST(Thruster, EnergyStartsAtZeroAndNeverDecreases) {
  ThrusterSpec spec = quadraticSpec();
  spec.lag = ThrustLag::kFirstOrder;
  spec.time_constant_s = 0.3;
  Thruster thruster(spec);
  EXPECT_EQ(thruster.energy(), 0.0);
  for (int i = 0; i < 100; ++i) thruster.step(0.01);  // command 0
  EXPECT_EQ(thruster.energy(), 0.0);
  double previous_j = 0.0;
  for (int i = 0; i < 1000; ++i) {
    thruster.setCommand(std::sin(0.01 * i));
    thruster.step(0.01);
    EXPECT_GE(thruster.energy(), previous_j);
    previous_j = thruster.energy();
  }
}

// ---------------------------------------------------------------- lags

// First-order lag, exact discretization x += (1 - exp(-dt/tau))(u - x): the unit step response
// is 1 - exp(-t/tau). 60 N step, tau = 0.5 s, dt = 0.005 s, over 5 tau; tolerance 0.5 % of the
// step amplitude at every sample.
TEST(Thruster, FirstOrderLagStepResponse) {
  ThrusterSpec spec = quadraticSpec();
  spec.lag = ThrustLag::kFirstOrder;
  spec.time_constant_s = 0.5;
  Thruster thruster(spec);
  thruster.setCommand(1.0);
  EXPECT_EQ(thruster.thrust(), 0.0);  // takes effect from the next step()
  const double dt_s = 0.005, amplitude_n = 60.0;
  for (int k = 1; k <= 500; ++k) {
    thruster.step(dt_s);
    const double t_s = k * dt_s;
    EXPECT_NEAR(thruster.thrust(), amplitude_n * (1.0 - std::exp(-t_s / 0.5)), 0.005 * amplitude_n) << t_s;
  }
}

// Second-order lag of thesis table 5.2, omega_n = 0.2 rad/s, zeta = 1 (critically damped):
// unit step response 1 - (1 + w t) e^{-w t}. 60 N step, dt = 0.005 s, 60 s; tolerance 0.5 % of
// the step amplitude. It must not overshoot (critical damping).
TEST(Thruster, SecondOrderLagCriticallyDampedStepResponse) {
  ThrusterSpec spec = quadraticSpec();
  spec.lag = ThrustLag::kSecondOrder;
  spec.omega_n_rad_s = 0.2;
  spec.zeta = 1.0;
  Thruster thruster(spec);
  thruster.setCommand(1.0);
  const double dt_s = 0.005, amplitude_n = 60.0, w = 0.2;
  for (int k = 1; k <= 12000; ++k) {
    thruster.step(dt_s);
    const double t_s = k * dt_s;
    const double expected = amplitude_n * (1.0 - (1.0 + w * t_s) * std::exp(-w * t_s));
    EXPECT_NEAR(thruster.thrust(), expected, 0.005 * amplitude_n) << t_s;
    EXPECT_LE(thruster.thrust(), amplitude_n * (1.0 + 1e-12));
  }
}

// Under- and over-damped second-order lags against their closed forms, unit step:
//   zeta < 1: 1 - e^{-zeta w t} (cos(w_d t) + zeta/sqrt(1 - zeta^2) sin(w_d t)), w_d = w sqrt(1 - zeta^2)
//   zeta > 1: 1 - (l2 e^{l1 t} - l1 e^{l2 t}) / (l2 - l1),  l1,2 = -zeta w +/- w sqrt(zeta^2 - 1)
// w = 2 rad/s, dt = 0.005 s, 10 s; tolerance 0.5 % of the amplitude.
TEST(Thruster, SecondOrderLagUnderAndOverDamped) {
  const double w = 2.0, dt_s = 0.005, amplitude_n = 60.0;
  for (double zeta : {0.3, 2.0}) {
    SCOPED_TRACE(zeta);
    ThrusterSpec spec = quadraticSpec();
    spec.lag = ThrustLag::kSecondOrder;
    spec.omega_n_rad_s = w;
    spec.zeta = zeta;
    Thruster thruster(spec);
    thruster.setCommand(1.0);
    for (int k = 1; k <= 2000; ++k) {
      thruster.step(dt_s);
      const double t = k * dt_s;
      double unit = 0.0;
      if (zeta < 1.0) {
        const double wd = w * std::sqrt(1.0 - zeta * zeta);
        unit = 1.0 - std::exp(-zeta * w * t) *
                         (std::cos(wd * t) + zeta / std::sqrt(1.0 - zeta * zeta) * std::sin(wd * t));
      } else {
        const double root = w * std::sqrt(zeta * zeta - 1.0);
        const double l1 = -zeta * w + root, l2 = -zeta * w - root;
        unit = 1.0 - (l2 * std::exp(l1 * t) - l1 * std::exp(l2 * t)) / (l2 - l1);
      }
      EXPECT_NEAR(thruster.thrust(), amplitude_n * unit, 0.005 * amplitude_n) << t;
    }
  }
}

// The exact discretization makes the response independent of the step size: after 4 s the
// thrust is the same with dt = 0.1 s and dt = 0.001 s, for both lags. Tolerance 1e-9 N.
TEST(Thruster, LagDiscretizationIsExactForAnyStep) {
  for (ThrustLag lag : {ThrustLag::kFirstOrder, ThrustLag::kSecondOrder}) {
    ThrusterSpec spec = quadraticSpec();
    spec.lag = lag;
    spec.time_constant_s = 0.7;
    spec.omega_n_rad_s = 1.3;
    spec.zeta = 0.6;
    Thruster coarse(spec), fine(spec);
    coarse.setCommand(0.8);
    fine.setCommand(0.8);
    for (int i = 0; i < 40; ++i) coarse.step(0.1);
    for (int i = 0; i < 4000; ++i) fine.step(0.001);
    EXPECT_NEAR(coarse.thrust(), fine.thrust(), 1e-9);
  }
}

// ---------------------------------------------------------------- command and shaft speed

TEST(Thruster, CommandIsClamped) {
  Thruster thruster(linearSpec());
  thruster.setCommand(3.0);
  EXPECT_EQ(thruster.command(), 1.0);
  thruster.setCommand(-2.0);
  EXPECT_EQ(thruster.command(), -1.0);
  thruster.setCommand(0.25);
  EXPECT_EQ(thruster.command(), 0.25);
}

// RPM = max_rpm * c: with the propeller law T = 60 c|c| and 2000 rpm at full command, c = 0.5
// gives 15 N and 1000 rpm; c = -0.5 gives -7.5 N (reduced backward slope) and -1000 rpm, i.e. the
// shaft speed carries the thrust sign. Tolerance 1e-9 rpm.
TEST(Thruster, ShaftSpeedSignAndMagnitude) {
  Thruster thruster(quadraticSpec());
  EXPECT_EQ(thruster.shaftSpeedRpm(), 0.0);
  thruster.setCommand(0.5);
  thruster.step(0.01);
  EXPECT_NEAR(thruster.thrust(), 15.0, 1e-12);
  EXPECT_NEAR(thruster.shaftSpeedRpm(), 1000.0, 1e-9);
  thruster.setCommand(-0.5);
  thruster.step(0.01);
  EXPECT_NEAR(thruster.thrust(), -7.5, 1e-12);
  EXPECT_NEAR(thruster.shaftSpeedRpm(), -1000.0, 1e-9);
  thruster.setCommand(-1.0);
  thruster.step(0.01);
  EXPECT_NEAR(thruster.shaftSpeedRpm(), -2000.0, 1e-9);
}

// With a dead band the shaft speed follows the effective command (header contract): the shaft
// stands still inside the band, and c = 0.55 with db = 0.1 is c_eff = 0.5 -> 1000 rpm. During a
// first-order lag the speed follows the delivered thrust, so it rises monotonically. Tol 1e-9 rpm.
TEST(Thruster, ShaftSpeedWithDeadBandAndLag) {
  ThrusterSpec spec = quadraticSpec();
  spec.dead_band = 0.1;
  Thruster thruster(spec);
  thruster.setCommand(0.05);
  thruster.step(0.01);
  EXPECT_EQ(thruster.shaftSpeedRpm(), 0.0);
  thruster.setCommand(0.55);
  thruster.step(0.01);
  EXPECT_NEAR(thruster.shaftSpeedRpm(), 1000.0, 1e-9);

  spec.lag = ThrustLag::kFirstOrder;
  spec.time_constant_s = 0.5;
  Thruster lagged(spec);
  lagged.setCommand(0.55);
  double previous_rpm = 0.0;
  for (int i = 0; i < 1000; ++i) {
    lagged.step(0.01);
    EXPECT_GT(lagged.shaftSpeedRpm(), previous_rpm - 1e-12);
    EXPECT_LE(lagged.shaftSpeedRpm(), 1000.0 + 1e-9);
    previous_rpm = lagged.shaftSpeedRpm();
  }
  EXPECT_NEAR(lagged.shaftSpeedRpm(), 1000.0, 1e-3);  // 20 tau: e^-20 ~ 2e-9 of the way left
}

// Saturated (max_thrust_n = 15 N on the 60 c|c| curve): full command delivers 15 N, which the
// curve gives at c = 0.5, so the shaft turns at 1000 rpm, not at the 2000 rpm of the full
// command: the speed follows the thrust. Tolerance 1e-9 rpm.
TEST(Thruster, ShaftSpeedFollowsASaturatedThrust) {
  ThrusterSpec spec = quadraticSpec();
  spec.max_thrust_n = 15.0;
  Thruster thruster(spec);
  thruster.setCommand(1.0);
  thruster.step(0.01);
  EXPECT_NEAR(thruster.thrust(), 15.0, 1e-12);
  EXPECT_NEAR(thruster.shaftSpeedRpm(), 1000.0, 1e-9);
  EXPECT_NEAR(staticThrust(spec, inverseStaticThrust(spec, 15.0)), 15.0, 1e-12);
}

}  // namespace
}  // namespace auvsim
