// The plant's configuration: the resolved plant config (JSON) that the launcher writes into
// the run folder from the scenario and the vehicle file. It is the plant's single source of
// truth; derived coefficients (added mass from geometry, drag from C_D) are computed here and
// written back out by coefficientsJson() for the run folder. All values SI, frames NED / FRD.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/current.hpp"
#include "core/hydrodynamics.hpp"
#include "core/sensor.hpp"
#include "core/thruster.hpp"

namespace auvsim {

struct VehicleParams {
  std::string name;
  double length_m = 0.0;
  double diameter_m = 0.0;
  double mass_kg = 0.0;
  Vec3 inertia_kgm2 = Vec3::Zero();       // principal moments about CG [I_x, I_y, I_z]
  Vec3 r_cb_body_m = Vec3::Zero();        // centre of buoyancy relative to CG, body frame
  double net_buoyancy_n = 0.0;            // B - W when fully submerged [N]
  std::string added_mass_method;          // "table" | "ellipse" | "strip"
  Vec6 added_mass = Vec6::Zero();         // resolved magnitudes [kg, kg m^2]
  bool added_mass_coriolis = false;       // apply -C_A(nu_r) nu_r (Munk terms)
  DampingCoefficients damping;            // resolved (drag coefficients turned into magnitudes)
  // Surface heave damping, the fraction of critical of the heave mode at the waterline [-]
  // (surfaceHeaveDampingCoefficient); 0: none.
  double surface_heave_damping_ratio = 1.0;
  std::vector<ThrusterSpec> thrusters;
};

struct EnvironmentParams {
  double rho_kg_m3 = 1000.0;
  double gravity_m_s2 = 9.81;
  Vec3 current_ned_m_s = Vec3::Zero();    // constant water velocity over ground, NED
  // Added to it (core/current.hpp): the horizontal current against depth (empty: none) and the
  // Gauss-Markov speed [m/s] and direction [rad, towards which the water flows, from north] (off: none).
  std::vector<CurrentProfileRow> current_profile;
  bool current_gauss_markov = false;
  GaussMarkovSpec current_speed;
  GaussMarkovSpec current_direction;
  double seabed_depth_m = 50.0;           // depth of the flat seabed below the surface
  double seabed_friction = 0.5;           // sliding friction coefficient hull-seabed [-] (MuJoCo contact)
};

struct InitialState {
  Vec3 position_ned_m = Vec3::Zero();
  Vec3 rpy_rad = Vec3::Zero();            // roll, pitch, yaw (ZYX)
  Vec3 velocity_body_m_s = Vec3::Zero();
  Vec3 angular_velocity_body_rad_s = Vec3::Zero();
};

struct SensorsParams {
  SensorSpec position;          // north, east [m]
  SensorSpec depth;             // [m]
  SensorSpec altitude;          // [m]
  SensorSpec attitude;          // roll, pitch [rad]
  SensorSpec heading;           // yaw [rad], wrapped
  SensorSpec velocity;          // DVL u, v, w [m/s]
  SensorSpec angular_velocity;  // gyro p, q, r [rad/s]
};

struct ClockParams {
  bool lockstep = true;
  double control_period_s = 0.01;
  double realtime_factor = 1.0;     // real-time mode only
  double ack_timeout_s = 10.0;      // wall time a lockstep participant may take to answer
  bool keep_cpu_awake = true;       // real-time mode: pin the loop to a CPU a spinner keeps from halting
};

struct PlantConfig {
  VehicleParams vehicle;
  EnvironmentParams environment;
  InitialState initial;
  SensorsParams sensors;
  ClockParams clock;
  double timestep_s = 0.005;        // MuJoCo physics step
  std::string integrator = "RK4";   // "RK4" | "Euler"
  double duration_s = 60.0;
  double watchdog_timeout_s = 0.5;  // commands older than this (simulation time) -> thrusters zero
  std::uint64_t seed = 1;
};

// Parses a resolved plant config. Throws std::runtime_error naming the file and the JSON
// path of the first missing or invalid field.
PlantConfig loadPlantConfig(const std::string& path);
PlantConfig parsePlantConfig(const nlohmann::json& j, const std::string& source_name);

// The resolved coefficients as the plant uses them (added mass, damping, buoyancy, thrusters).
nlohmann::json coefficientsJson(const PlantConfig& cfg);

// The current of an environment, its three parts together (core/current.hpp).
CurrentSpec currentSpec(const EnvironmentParams& env);

// Buoyancy of the fully submerged hull: W + (B - W) [N].
inline double fullBuoyancyN(const PlantConfig& cfg) {
  return cfg.vehicle.mass_kg * cfg.environment.gravity_m_s2 + cfg.vehicle.net_buoyancy_n;
}

}  // namespace auvsim
