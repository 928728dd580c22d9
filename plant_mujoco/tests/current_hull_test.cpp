// HullSim in water that moves (core/current.hpp): a neutral hull at rest in the water moves with a
// Gauss-Markov current (the added mass on the water-relative acceleration and the pressure
// gradient that accelerates the water), a hull released in a current against depth takes on the
// table's current at its depth with the linear-drag closed form, the truth reports the current at
// the CG, and the plant config's current keys are read and refused by name.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "gavia_tested_hull.hpp"
#include "hull/hull_sim.hpp"

namespace auvsim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The tested Gavia, neutral with the CB at the CG, linear damping only (thesis tables 5.3, 5.5:
// X_u 9 kg/s, Y_v = Z_w 12 kg/s; N_r 12 kg m^2/s).
PlantConfig neutralGavia() {
  PlantConfig c = gaviaTestedHull();
  c.vehicle.damping.linear << 9.0, 12.0, 12.0, 0.0, 12.0, 12.0;
  return c;
}

void setWorldVelocity(HullSim& sim, const Vec3& v_ned) {
  for (int i = 0; i < 3; ++i) sim.data()->qvel[i] = v_ned[i];
  mj_forward(sim.model(), sim.data());
}

// A neutral hull (m = rho V) starting with the water's velocity in a Gauss-Markov current of
// sigma 0.2 m/s, 0.5 rad, mu 0.5 1/s: its equation of motion (m + M_A) v' = (M_A + rho V) a_w - D (v - V_c)
// keeps v = V_c exactly, so the water-relative velocity stays zero (1e-9 m/s over 20 s: RK4 is
// exact for the piecewise-constant a_w; the bound leaves room for rounding) while the hull moves
// over ground as the water does (the current changes by far more: checked > 0.1 m/s).
// Without the pressure-gradient term the hull would lag the water by rho V / (m + M_A) of its
// change (half of it here), without the added-mass one by M_A / (m + M_A).
TEST(HullSimCurrent, NeutralHullMovesWithAGaussMarkovCurrent) {
  PlantConfig c = neutralGavia();
  c.environment.current_gauss_markov = true;
  c.environment.current_speed = {0.3, 0.2, 0.5};
  c.environment.current_direction = {1.0, 0.5, 0.5};
  c.seed = 5;
  HullSim sim(c);
  setWorldVelocity(sim, sim.currentNed());
  const Vec3 start = sim.currentNed();
  double max_relative = 0.0, max_change = 0.0;
  for (int i = 0; i < 4000; ++i) {
    sim.step();
    max_relative = std::max(max_relative, sim.nuWaterBody().head<3>().norm());
    max_change = std::max(max_change, (sim.currentNed() - start).norm());
  }
  EXPECT_LT(max_relative, 1e-9);
  EXPECT_GT(max_change, 0.1);
  EXPECT_LT(sim.nuBody().tail<3>().norm(), 1e-9);  // no rotation either
}

// After every step the truth's current is the Gauss-Markov part's value at the step's end plus
// the constant part: the very sample the statistics are about.
TEST(HullSimCurrent, CurrentAtTheCgIsTheProcessSample) {
  PlantConfig c = neutralGavia();
  c.environment.current_ned_m_s = Vec3(0.0, 0.05, 0.0);
  c.environment.current_gauss_markov = true;
  c.environment.current_speed = {0.3, 0.05, 0.5};
  c.environment.current_direction = {1.0, 0.2, 0.05};
  HullSim sim(c);
  for (int i = 0; i < 10; ++i) {
    sim.step();
    const Vec3 expected = Vec3(0.0, 0.05, 0.0) + horizontalNed(sim.current().speedMS(), sim.current().directionRad());
    EXPECT_LT((sim.currentNed() - expected).cwiseAbs().maxCoeff(), 1e-15);
  }
}

// A neutral hull at rest at 5 m in the table {0 m: 0.2 m/s north, 10 m: 0.4 m/s east}, which gives
// (0.1, 0.2) m/s at 5 m: with linear drag alone each axis takes on the current as
// v(t) = V (1 - exp(-d t / (m + m_a))) (surge: X_u 9 kg/s, 63.05 kg; sway: Y_v 12 kg/s, 122.6 kg),
// and the depth stays 5 m. Tolerance 0.5 % of the current (the scenario tests' default) at
// 2, 5 and 10 s.
TEST(HullSimCurrent, HullTakesOnTheCurrentAtItsDepth) {
  PlantConfig c = neutralGavia();
  c.environment.current_profile = {{0.0, 0.2, 0.0}, {10.0, 0.4, kPi / 2}};
  HullSim sim(c);
  int steps = 0;
  for (double t : {2.0, 5.0, 10.0}) {
    while (steps < std::lround(t / c.timestep_s)) {
      sim.step();
      ++steps;
    }
    const Vec6 nu = sim.nuBody();
    EXPECT_NEAR(nu[0], 0.1 * (1.0 - std::exp(-9.0 * t / 63.05)), 0.005 * 0.1) << t;
    EXPECT_NEAR(nu[1], 0.2 * (1.0 - std::exp(-12.0 * t / 122.6)), 0.005 * 0.2) << t;
    EXPECT_NEAR(sim.positionNed().z(), 5.0, 1e-9);
    EXPECT_LT((sim.currentNed() - Vec3(0.1, 0.2, 0.0)).cwiseAbs().maxCoeff(), 1e-12);
  }
}

nlohmann::json plantJson() {
  nlohmann::json j = {
      {"environment", {{"water_density_kg_m3", 1000.0}, {"gravity_m_s2", 9.81}, {"current_ned_m_s", {0.0, 0.0, 0.0}},
                       {"seabed_depth_m", 50.0}}},
      {"vehicle",
       {{"name", "v"},
        {"hull", {{"length_m", 2.3}, {"diameter_m", 0.2}}},
        {"mass_kg", 63.0},
        {"inertia_kgm2", {{"roll", 0.3}, {"pitch", 28.5}, {"yaw", 28.5}}},
        {"centre_of_buoyancy_body_m", {0.0, 0.0, -0.01}},
        {"net_buoyancy_n", 0.0},
        {"added_mass", {{"method", "ellipse"}}},
        {"damping",
         {{"surge", nlohmann::json::object()}, {"sway", nlohmann::json::object()}, {"heave", nlohmann::json::object()},
          {"roll", nlohmann::json::object()}, {"pitch", nlohmann::json::object()}, {"yaw", nlohmann::json::object()}}},
        {"thrusters", nlohmann::json::array()}}},
      {"initial_state",
       {{"position_ned_m", {0.0, 0.0, 1.0}}, {"rpy_rad", {0.0, 0.0, 0.0}}, {"velocity_body_m_s", {0.0, 0.0, 0.0}},
        {"angular_velocity_body_rad_s", {0.0, 0.0, 0.0}}}},
      {"physics", {{"timestep_s", 0.005}, {"integrator", "RK4"}}},
      {"clock", {{"mode", "lockstep"}, {"control_period_s", 0.01}, {"realtime_factor", 1.0}, {"ack_timeout_s", 10.0}}},
      {"duration_s", 1.0},
      {"watchdog_timeout_s", 0.5},
      {"seed", 1}};
  nlohmann::json sensors;
  for (const char* s : {"position", "depth", "altitude", "attitude", "heading", "velocity", "angular_velocity"}) {
    sensors[s] = nlohmann::json::object();
  }
  j["sensors"] = sensors;
  return j;
}

std::string parseError(const nlohmann::json& j) {
  try {
    parsePlantConfig(j, "plant_config.json");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(PlantConfigCurrent, ReadsTheVaryingCurrent) {
  nlohmann::json j = plantJson();
  EXPECT_EQ(parseError(j), "");
  const PlantConfig plain = parsePlantConfig(j, "p");
  EXPECT_TRUE(plain.environment.current_profile.empty());
  EXPECT_FALSE(plain.environment.current_gauss_markov);
  j["environment"]["current_profile"] = {{{"depth_m", 0.0}, {"speed_m_s", 0.2}, {"direction_rad", 0.5}},
                                         {{"depth_m", 10.0}, {"speed_m_s", 0.1}, {"direction_rad", 1.5}}};
  j["environment"]["current_gauss_markov"] = {
      {"speed", {{"mean_m_s", 0.1}, {"std_m_s", 0.02}, {"mu_per_s", 0.01}, {"min_m_s", 0.0}, {"max_m_s", nullptr}}},
      {"direction", {{"mean_rad", 1.0}, {"std_rad", 0.1}, {"mu_per_s", 0.02}}}};
  const PlantConfig c = parsePlantConfig(j, "p");
  ASSERT_EQ(c.environment.current_profile.size(), 2u);
  EXPECT_EQ(c.environment.current_profile[1].depth_m, 10.0);
  EXPECT_EQ(c.environment.current_profile[1].direction_rad, 1.5);
  EXPECT_TRUE(c.environment.current_gauss_markov);
  EXPECT_EQ(c.environment.current_speed.mu_per_s, 0.01);
  EXPECT_EQ(c.environment.current_speed.min, 0.0);
  EXPECT_TRUE(std::isinf(c.environment.current_speed.max));
  EXPECT_EQ(c.environment.current_direction.std, 0.1);
}

TEST(PlantConfigCurrent, RefusesBadCurrentsByName) {
  nlohmann::json j = plantJson();
  j["environment"]["current_profile"] = {{{"depth_m", 5.0}, {"speed_m_s", 0.2}, {"direction_rad", 0.0}},
                                         {{"depth_m", 5.0}, {"speed_m_s", 0.1}, {"direction_rad", 0.0}}};
  EXPECT_NE(parseError(j).find("environment.current_profile[1].depth_m"), std::string::npos) << parseError(j);
  j = plantJson();
  j["environment"]["current_gauss_markov"] = {{"speed", {{"mean_m_s", 0.1}, {"std_m_s", 0.02}, {"mu_per_s", 0.0}}},
                                              {"direction", {{"mean_rad", 1.0}, {"std_rad", 0.1}, {"mu_per_s", 0.02}}}};
  EXPECT_NE(parseError(j).find("environment.current_gauss_markov.speed.mu_per_s"), std::string::npos) << parseError(j);
  j["environment"]["current_gauss_markov"]["speed"]["mu_per_s"] = 0.1;
  j["environment"]["current_gauss_markov"]["direction"]["std_rad"] = -0.1;
  EXPECT_NE(parseError(j).find("environment.current_gauss_markov.direction.std_rad"), std::string::npos)
      << parseError(j);
}

}  // namespace
}  // namespace auvsim
