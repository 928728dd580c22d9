// The tested Gavia's hull for the hull tests: 63 kg, 2.3 m x 0.2 m, the thesis's table added mass
// (Helgason 2012, ch. 5; docs/physics.md), neutral with the CB at the CG, no damping and no
// thrusters, starting at 5 m depth, RK4 at 5 ms. Each test adds what it needs.
#pragma once

#include "hull/vehicle_config.hpp"

namespace auvsim {

inline PlantConfig gaviaTestedHull() {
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
  c.initial.position_ned_m = Vec3(0, 0, 5);
  c.timestep_s = 0.005;
  c.integrator = "RK4";
  return c;
}

}  // namespace auvsim
