// HullSim against MuJoCo's own matrices and closed forms: the added-mass block in qM, the
// guard against adding it twice, energy conservation without damping, and the sway response
// of a yawed hull (the two failure modes docs/physics.md, Added mass, names: dropped off-diagonal terms and
// the missing rotating-frame term).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "gavia_tested_hull.hpp"
#include "hull/hull_sim.hpp"

namespace auvsim {
namespace {

// The tested Gavia with one sway thruster of 20 N.
PlantConfig gaviaConfig() {
  PlantConfig c = gaviaTestedHull();
  VehicleParams& v = c.vehicle;
  ThrusterSpec sway;
  sway.name = "sway";
  sway.direction_body = Vec3::UnitY();
  sway.curve = ThrustCurve::kLinear;
  sway.forward_max_n = 20.0;
  sway.backward_max_n = 20.0;
  sway.rated_thrust_n = 20.0;
  v.thrusters = {sway};
  return c;
}

Mat6 fullM(HullSim& sim) {
  std::vector<mjtNum> dense(36);
  mj_fullM(sim.model(), dense.data(), sim.data()->qM);
  Mat6 M;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) M(i, j) = dense[6 * i + j];
  return M;
}

Mat6 rigidBodyJointSpace(const PlantConfig& c) {
  Vec6 d;
  d << c.vehicle.mass_kg, c.vehicle.mass_kg, c.vehicle.mass_kg, c.vehicle.inertia_kgm2;
  return d.asDiagonal();
}

TEST(HullSim, MassMatrixHoldsRotatedAddedMass) {
  PlantConfig c = gaviaConfig();
  c.initial.rpy_rad = Vec3(0.2, -0.3, 0.9);
  HullSim sim(c);
  mj_forward(sim.model(), sim.data());
  const Mat6 expected = rigidBodyJointSpace(c) + sim.addedMassJointSpace();
  // The rotated block has off-diagonal terms of order 60 kg * sin: they must be there.
  EXPECT_GT(std::abs(expected(0, 1)), 10.0);
  EXPECT_LT((fullM(sim) - expected).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(HullSim, AddedMassNotAddedTwiceWithoutFreshMassMatrix) {
  PlantConfig c = gaviaConfig();
  c.initial.rpy_rad = Vec3(0.0, 0.0, 0.7);
  HullSim sim(c);
  mj_forward(sim.model(), sim.data());
  // Velocity stage again without recomputing M: the passive callback runs on the summed qM.
  mj_forwardSkip(sim.model(), sim.data(), mjSTAGE_POS, 0);
  const Mat6 expected = rigidBodyJointSpace(c) + sim.addedMassJointSpace();
  EXPECT_LT((fullM(sim) - expected).cwiseAbs().maxCoeff(), 1e-9);
}

// With no damping, no restoring moment and no thrust, 0.5 nu^T (M_RB + M_A) nu is conserved
// (C_RB and C_A do no work). docs/physics.md, Closed forms the tests check.
void expectEnergyConserved(bool coriolis) {
  PlantConfig c = gaviaConfig();
  c.vehicle.added_mass_coriolis = coriolis;
  c.initial.velocity_body_m_s = Vec3(0.5, 0.3, -0.2);
  c.initial.angular_velocity_body_rad_s = Vec3(0.4, 0.2, -0.3);
  HullSim sim(c);
  const double e0 = sim.kineticEnergy();
  double worst = 0.0;
  for (int i = 0; i < 4000; ++i) {  // 20 s
    sim.step();
    worst = std::max(worst, std::abs(sim.kineticEnergy() - e0) / e0);
  }
  EXPECT_LT(worst, 1e-6) << "coriolis=" << coriolis;
}

TEST(HullSim, KineticEnergyConservedWithoutDamping) { expectEnergyConserved(false); }
TEST(HullSim, KineticEnergyConservedWithoutDampingWithMunkTerms) { expectEnergyConserved(true); }

// In a constant, uniform current the equation of motion is the same in the water-relative
// velocity nu_r (docs/physics.md, Equation of motion): M_RB nu_r' + M_A nu_r' + C_RB(nu_r) nu_r + C_A(nu_r) nu_r = 0
// without damping, thrust or restoring loads, so 0.5 nu_r^T (M_RB + M_A) nu_r is the conserved
// quantity, whatever the current. Tolerance 1e-6 relative over 20 s, the bound of the test without
// a current above: the current changes nothing the integrator sees in nu_r (RK4, 5 ms, rates
// below 0.6 rad/s), while an energy mixing ground and water velocities drifts by order one
// (0.27 relative with this current).
void expectEnergyConservedInACurrent(bool coriolis) {
  PlantConfig c = gaviaConfig();
  c.vehicle.added_mass_coriolis = coriolis;
  c.environment.current_ned_m_s = Vec3(0.3, -0.2, 0.1);
  c.initial.velocity_body_m_s = Vec3(0.5, 0.3, -0.2);
  c.initial.angular_velocity_body_rad_s = Vec3(0.4, 0.2, -0.3);
  HullSim sim(c);
  const Vec6 nu_r0 = sim.nuWaterBody();
  Vec6 m_total;
  m_total << c.vehicle.mass_kg, c.vehicle.mass_kg, c.vehicle.mass_kg, c.vehicle.inertia_kgm2;
  double expected = 0.0;
  for (int i = 0; i < 6; ++i) expected += 0.5 * (m_total[i] + c.vehicle.added_mass[i]) * nu_r0[i] * nu_r0[i];
  const double e0 = sim.kineticEnergy();
  EXPECT_NEAR(e0, expected, 1e-12 * expected);  // the definition: water-relative, both inertias
  double worst = 0.0;
  for (int i = 0; i < 4000; ++i) {  // 20 s
    sim.step();
    worst = std::max(worst, std::abs(sim.kineticEnergy() - e0) / e0);
  }
  EXPECT_LT(worst, 1e-6) << "coriolis=" << coriolis;
  {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", worst);
    ::testing::Test::RecordProperty("worst_relative_drift", text);
  }
}

TEST(HullSim, WaterRelativeKineticEnergyConservedInACurrent) { expectEnergyConservedInACurrent(false); }
TEST(HullSim, WaterRelativeKineticEnergyConservedInACurrentWithMunkTerms) { expectEnergyConservedInACurrent(true); }

// Constant sway force F with linear damping Y_v on a hull yawed 30 deg:
// v(t) = F / Y_v (1 - exp(-Y_v t / (m + Y_vdot'))) in the body frame, whatever the heading.
TEST(HullSim, SwayStepOnYawedHullMatchesClosedForm) {
  PlantConfig c = gaviaConfig();
  c.initial.rpy_rad = Vec3(0.0, 0.0, kPi / 6);
  c.vehicle.damping.linear[kSway] = 12.0;
  HullSim sim(c);
  sim.setThrusterCommands({0.5});  // 10 N, no lag
  const double F = 10.0, Yv = 12.0, M = 63.0 + 59.6;
  for (int i = 1; i <= 4000; ++i) {
    sim.step();
    if (i % 400 == 0) {
      const double t = sim.time();
      const double v_expected = F / Yv * (1.0 - std::exp(-Yv * t / M));
      EXPECT_NEAR(sim.nuBody()[kSway], v_expected, 1e-4 * F / Yv) << "t=" << t;
      EXPECT_NEAR(sim.nuBody()[kSurge], 0.0, 1e-9);
    }
  }
}

// A compass without an attitude sensor: the navigation's attitude is valid (the heading vouched
// for) with roll and pitch 0, as the link bridge sends it; an attitude sensor without its first
// delayed sample leaves it invalid until then. Ideal sensors otherwise; heading 30 deg, roll 10 deg.
TEST(HullSim, HeadingAloneMakesAValidLevelAttitude) {
  PlantConfig c = gaviaConfig();
  c.initial.rpy_rad = Vec3(kPi / 18, 0.0, kPi / 6);
  c.sensors.attitude.enabled = false;
  HullSim compass(c);
  NavMeasurement m = compass.measure();
  EXPECT_TRUE(m.valid_mask & 8);
  EXPECT_EQ(m.rpy_rad.x(), 0.0);
  EXPECT_EQ(m.rpy_rad.y(), 0.0);
  EXPECT_NEAR(m.rpy_rad.z(), kPi / 6, 1e-12);

  c.sensors.attitude.enabled = true;
  c.sensors.attitude.delay_s = 0.05;
  HullSim ahrs(c);
  EXPECT_FALSE(ahrs.measure().valid_mask & 8);  // roll and pitch not yet reported
  for (int i = 0; i < 12; ++i) ahrs.step();     // 0.06 s
  m = ahrs.measure();
  EXPECT_TRUE(m.valid_mask & 8);
  EXPECT_NEAR(m.rpy_rad.x(), kPi / 18, 1e-3);

  c.sensors.heading.enabled = false;
  HullSim no_heading(c);
  for (int i = 0; i < 12; ++i) no_heading.step();
  EXPECT_FALSE(no_heading.measure().valid_mask & 8);
}

// Surface heave damping (docs/physics.md, Buoyancy and the surface): a buoyant hull with no other damping at all, released
// level 0.5 m below the surface, rises and bobs at the surface. Level, the waterline is at the
// depth where the wet cap holds the share W/B of the volume, and small heave motions about it are
// the mode of stiffness rho g A_wp (A_wp = pi L D / 4 (1 - s^2) at the waterline) and mass m + Z_w'.
// With the default damping ratio 1 (critical) that mode, linearised, decays as (1 + w t) e^(-w t):
// from the rise's speed (about 0.35 m/s, 20 N on 122.6 kg over 0.43 m) its excursion peaks at
// v0 / (w e) = 4 cm and falls below 1 cm in 0.65 periods. The bound allows 3 natural periods after
// the top first breaks the surface (the stiffness and the damping change with the depth, and the
// hull enters from below with no damping until then), then 1 cm for 10 more periods. Without the
// term (ratio 0) the same hull still bobs by more than 5 cm then.
double surfaceExcursionAfter(double damping_ratio, double* period_out) {
  PlantConfig c = gaviaConfig();
  c.vehicle.net_buoyancy_n = 20.0;
  c.vehicle.surface_heave_damping_ratio = damping_ratio;
  c.initial.position_ned_m = Vec3(0, 0, 0.5);
  const double g = c.environment.gravity_m_s2, rho = c.environment.rho_kg_m3;
  const double weight = c.vehicle.mass_kg * g, buoyancy = weight + c.vehicle.net_buoyancy_n;
  double lo = 0.0, hi = 2.0;  // wet cap height w of the unit ball: w^2 (3 - w) / 4 = W / B
  for (int i = 0; i < 200; ++i) {
    const double w = 0.5 * (lo + hi);
    (w * w * (3.0 - w) / 4.0 < weight / buoyancy ? lo : hi) = w;
  }
  const double s_eq = 0.5 * (lo + hi) - 1.0;
  const double z_eq = s_eq * c.vehicle.diameter_m / 2;  // about 0.08 m: the top 2 cm dry
  const double a_wp = kPi / 4 * c.vehicle.length_m * c.vehicle.diameter_m * (1.0 - s_eq * s_eq);
  const double heave_mass = c.vehicle.mass_kg + c.vehicle.added_mass[kHeave];
  const double period = 2 * kPi / std::sqrt(rho * g * a_wp / heave_mass);  // about 1.9 s
  *period_out = period;
  HullSim sim(c);
  double t_break = -1.0, worst = 0.0;
  while (sim.time() < 60.0) {
    sim.step();
    if (t_break < 0 && sim.submergedFraction() < 1.0) t_break = sim.time();
    if (t_break >= 0 && sim.time() >= t_break + 3 * period) {
      worst = std::max(worst, std::abs(sim.positionNed().z() - z_eq));
      if (sim.time() >= t_break + 13 * period) break;
    }
  }
  EXPECT_GT(t_break, 0.0) << "the hull never reached the surface";
  EXPECT_LT(std::abs(sim.rpy().x()) + std::abs(sim.rpy().y()), 1e-9);  // level throughout (symmetric)
  return worst;
}

TEST(HullSim, SurfaceDampingSettlesABuoyantHullAtItsWaterline) {
  double period = 0.0;
  const double damped = surfaceExcursionAfter(1.0, &period);
  EXPECT_LT(damped, 0.01);
  EXPECT_GT(period, 1.0);
  const double undamped = surfaceExcursionAfter(0.0, &period);
  EXPECT_GT(undamped, 0.05);  // the check can fail: without the term, it bobs
  char text[80];
  std::snprintf(text, sizeof text, "period %.3f s, excursion %.2g m damped, %.3g m without", period, damped, undamped);
  ::testing::Test::RecordProperty("figures", text);
}

// A hull all under water has no waterplane: the surface damping adds nothing, and its motion
// (every DOF moving, in a current, with thrust) is the same to the bit with or without it.
TEST(HullSim, SurfaceDampingLeavesASubmergedHullUnchangedToTheBit) {
  auto run = [](double ratio) {
    PlantConfig c = gaviaConfig();
    c.vehicle.surface_heave_damping_ratio = ratio;
    c.vehicle.net_buoyancy_n = 3.0;
    c.vehicle.damping.linear << 5, 12, 12, 0.5, 3, 3;
    c.environment.current_ned_m_s = Vec3(0.2, -0.1, 0.05);
    c.initial.velocity_body_m_s = Vec3(0.3, 0.2, -0.1);
    c.initial.angular_velocity_body_rad_s = Vec3(0.2, 0.1, -0.2);
    auto sim = std::make_unique<HullSim>(c);
    sim->setThrusterCommands({0.4});
    for (int i = 0; i < 2000; ++i) sim->step();  // 10 s, it stays below 2 m depth
    EXPECT_EQ(sim->submergedFraction(), 1.0);
    std::vector<mjtNum> out(sim->data()->qpos, sim->data()->qpos + 7);
    out.insert(out.end(), sim->data()->qvel, sim->data()->qvel + 6);
    return out;
  };
  const std::vector<mjtNum> with = run(1.0), without = run(0.0);
  ASSERT_EQ(with.size(), without.size());
  EXPECT_EQ(0, std::memcmp(with.data(), without.data(), with.size() * sizeof(mjtNum)));
}

// A step in which MuJoCo finds a huge acceleration (here 1e300 N of thrust: beyond its mjMAXVAL,
// 1e10) resets MuJoCo's state; the step says so instead of going on from the reset state.
TEST(HullSim, DivergedStepThrows) {
  PlantConfig c = gaviaConfig();
  c.vehicle.thrusters[0].forward_max_n = 1e300;
  c.vehicle.thrusters[0].rated_thrust_n = 1e300;
  HullSim sim(c);
  sim.step();  // a quiet step first
  sim.setThrusterCommands({1.0});
  try {
    sim.step();
    FAIL() << "the step with 1e300 N of thrust did not throw";
  } catch (const SimulationDiverged& e) {
    EXPECT_EQ(e.warning(), mjWARN_BADQACC);
    EXPECT_EQ(e.dof(), 1);  // the thrust is along body y, the hull level at heading 0: world east, qvel[1]
    EXPECT_NEAR(e.time_s(), 0.005, 1e-12);  // the second step starts after one timestep
    EXPECT_NE(std::string(e.what()).find("unstable at t = 0.005 s (MuJoCo: Nan, Inf or huge value in QACC at "
                                         "DOF 1, the hull's east velocity)"),
              std::string::npos)
        << e.what();
  }
}

// The warnings MuJoCo finds at the start of a step: a velocity beyond mjMAXVAL (1e10) in heave
// and a NaN in a position. Each is named, with its DOF and the time, and the HullSim refuses
// every later step without stepping the model MuJoCo reset (its time stays that of the warning).
TEST(HullSim, BadVelocityAndPositionStopTheSimulation) {
  struct Case {
    int warning;
    int index;
    const char* text;
  };
  for (const Case& k : {Case{mjWARN_BADQVEL, 2, "(MuJoCo: Nan, Inf or huge value in QVEL at DOF 2, the hull's down "
                                                "velocity)"},
                        Case{mjWARN_BADQPOS, 0, "(MuJoCo: Nan, Inf or huge value in QPOS at DOF 0, the hull's north "
                                                "position)"}}) {
    HullSim sim(gaviaConfig());
    for (int i = 0; i < 4; ++i) sim.step();  // 0.02 s of a quiet hull
    if (k.warning == mjWARN_BADQVEL) {
      sim.data()->qvel[k.index] = 2e10;
    } else {
      sim.data()->qpos[k.index] = std::nan("");
    }
    int thrown = 0;
    for (int i = 0; i < 3; ++i) {
      try {
        sim.step();
      } catch (const SimulationDiverged& e) {
        ++thrown;
        EXPECT_EQ(e.warning(), k.warning);
        EXPECT_EQ(e.dof(), k.index);
        EXPECT_NEAR(e.time_s(), 0.02, 1e-12);
        EXPECT_NE(std::string(e.what()).find(std::string("unstable at t = 0.02 s ") + k.text), std::string::npos)
            << e.what();
      }
      EXPECT_NEAR(sim.time(), 0.02, 1e-12);  // the time of the warning, not the reset model's
      EXPECT_EQ(sim.data()->warning[k.warning].number, 1);  // MuJoCo stepped (and warned) only once
    }
    EXPECT_EQ(thrown, 3);
  }
}

// A user's -1e9 N of net buoyancy, here on a hull with quadratic heave damping Z_w|w| = 276 kg/m
// through the Euler integrator (the force of a step from its starting velocity). The closed form,
// with m + Z_w' = 63 + 59.6 kg: the first step gains w1 = 1e9 / 122.6 * 0.005 = 4.08e4 m/s down;
// the second's acceleration, (1e9 - 276 w1^2) / 122.6 = -3.7e9 m/s^2, is still below mjMAXVAL
// (1e10) and leaves w2 = -1.86e7 m/s; the third's, 276 w2^2 / 122.6 = 7.8e14 m/s^2, is not:
// MuJoCo's BADQACC in heave (qvel[2], world down) at t = 0.01 s, where the plant now stops.
TEST(HullSim, HugeNegativeBuoyancyStopsWhereTheDampingOverflows) {
  PlantConfig c = gaviaConfig();
  c.vehicle.net_buoyancy_n = -1e9;
  c.vehicle.damping.quadratic << 0.0, 0.0, 276.0, 0.0, 0.0, 0.0;
  c.vehicle.damping.tuner.setOnes();
  c.integrator = "Euler";
  HullSim sim(c);
  int steps = 0;
  try {
    for (; steps < 100; ++steps) sim.step();
    FAIL() << "100 steps of -1e9 N net buoyancy did not go unstable";
  } catch (const SimulationDiverged& e) {
    EXPECT_EQ(steps, 2) << e.what();
    EXPECT_EQ(e.warning(), mjWARN_BADQACC) << e.what();
    EXPECT_EQ(e.dof(), 2) << e.what();
    EXPECT_NEAR(e.time_s(), 0.01, 1e-12) << e.what();
  }
}

}  // namespace
}  // namespace auvsim
