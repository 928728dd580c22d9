// HullSim against MuJoCo's own matrices and closed forms: the added-mass block in qM, the
// guard against adding it twice, energy conservation without damping, and the sway response
// of a yawed hull (the two failure modes PHYSICS.md measured: dropped off-diagonal terms and
// the missing rotating-frame term).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "hull/hull_sim.hpp"

namespace auvsim {
namespace {

// Gavia as tested (thesis ch. 5): 63 kg, 2.3 m x 0.2 m, added mass table values.
PlantConfig gaviaConfig() {
  PlantConfig c;
  VehicleParams& v = c.vehicle;
  v.name = "test_hull";
  v.length_m = 2.3;
  v.diameter_m = 0.2;
  v.mass_kg = 63.0;
  v.inertia_kgm2 = Vec3(0.315, 28.5, 28.5);
  v.r_cb_body_m = Vec3::Zero();
  v.net_buoyancy_n = 0.0;
  v.added_mass_method = "table";
  v.added_mass << 0.05, 59.6, 59.6, 0.0, 13.3, 13.3;
  v.damping.linear.setZero();
  v.damping.quadratic.setZero();
  v.damping.tuner.setZero();
  ThrusterSpec sway;
  sway.name = "sway";
  sway.direction_body = Vec3::UnitY();
  sway.curve = ThrustCurve::kLinear;
  sway.forward_max_n = 20.0;
  sway.backward_max_n = 20.0;
  sway.rated_thrust_n = 20.0;
  v.thrusters = {sway};
  c.initial.position_ned_m = Vec3(0, 0, 5);
  c.timestep_s = 0.005;
  c.integrator = "RK4";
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
// (C_RB and C_A do no work). PHYSICS.md measured ~1e-7 drift over 20 s with RK4.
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
// velocity nu_r (README "Physics"): M_RB nu_r' + M_A nu_r' + C_RB(nu_r) nu_r + C_A(nu_r) nu_r = 0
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

// A step in which MuJoCo finds a huge acceleration (here 1e300 N of thrust: beyond its 1e10
// limit) resets MuJoCo's state; the step says so instead of going on from the reset state.
TEST(HullSim, DivergedStepThrows) {
  PlantConfig c = gaviaConfig();
  c.vehicle.thrusters[0].forward_max_n = 1e300;
  c.vehicle.thrusters[0].rated_thrust_n = 1e300;
  HullSim sim(c);
  sim.step();  // a quiet step first
  sim.setThrusterCommands({1.0});
  EXPECT_THROW(sim.step(), SimulationDiverged);
}

}  // namespace
}  // namespace auvsim
