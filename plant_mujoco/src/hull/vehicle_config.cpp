// Resolved plant config (JSON) -> PlantConfig, with errors that name the file and field.
#include "hull/vehicle_config.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "core/added_mass.hpp"

namespace auvsim {
namespace {

using nlohmann::json;

class Reader {
 public:
  Reader(const json& j, std::string source, std::string path)
      : j_(j), source_(std::move(source)), path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& expected) const {
    throw std::runtime_error(source_ + ": field '" + join(key) + "': expected " + expected);
  }
  std::string join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  bool has(const std::string& key) const { return j_.contains(key) && !j_.at(key).is_null(); }

  Reader child(const std::string& key) const {
    if (!has(key) || !j_.at(key).is_object()) fail(key, "an object");
    return Reader(j_.at(key), source_, join(key));
  }
  double num(const std::string& key) const {
    if (!has(key) || !j_.at(key).is_number()) fail(key, "a number");
    const double v = j_.at(key).get<double>();
    if (!std::isfinite(v)) fail(key, "a finite number");
    return v;
  }
  double num(const std::string& key, double fallback) const { return has(key) ? num(key) : fallback; }
  double positive(const std::string& key) const {
    const double v = num(key);
    if (!(v > 0.0)) fail(key, "a number > 0");
    return v;
  }
  double nonNegative(const std::string& key, double fallback) const {
    const double v = num(key, fallback);
    if (v < 0.0) fail(key, "a number >= 0");
    return v;
  }
  bool boolean(const std::string& key, bool fallback) const {
    if (!has(key)) return fallback;
    if (!j_.at(key).is_boolean()) fail(key, "true or false");
    return j_.at(key).get<bool>();
  }
  std::string str(const std::string& key) const {
    if (!has(key) || !j_.at(key).is_string()) fail(key, "a string");
    return j_.at(key).get<std::string>();
  }
  Vec3 vec3(const std::string& key) const {
    if (!has(key) || !j_.at(key).is_array() || j_.at(key).size() != 3) fail(key, "a list of 3 numbers");
    Vec3 v;
    for (int i = 0; i < 3; ++i) {
      if (!j_.at(key)[i].is_number()) fail(key, "a list of 3 numbers");
      v[i] = j_.at(key)[i].get<double>();
    }
    return v;
  }
  const json& raw() const { return j_; }
  const std::string& source() const { return source_; }
  const std::string& path() const { return path_; }

 private:
  const json& j_;
  std::string source_;
  std::string path_;
};

// A Gauss-Markov process of the plant config: mean_<unit>, std_<unit>, mu_per_s, and optional
// min_<unit>, max_<unit> (absent or null: no limit), all SI.
GaussMarkovSpec readGaussMarkov(const Reader& r, const std::string& unit) {
  GaussMarkovSpec g;
  g.mean = r.num("mean_" + unit);
  g.std = r.nonNegative("std_" + unit, 0.0);
  g.mu_per_s = r.positive("mu_per_s");
  g.min = r.num("min_" + unit, -std::numeric_limits<double>::infinity());
  g.max = r.num("max_" + unit, std::numeric_limits<double>::infinity());
  if (g.min > g.mean) r.fail("min_" + unit, "a limit at or below mean_" + unit);
  if (g.max < g.mean) r.fail("max_" + unit, "a limit at or above mean_" + unit);
  return g;
}

// environment.current_profile (absent or null: none) and current_gauss_markov (absent or null: off).
void readVaryingCurrent(const Reader& env, EnvironmentParams& e) {
  if (env.has("current_profile")) {
    const json& rows = env.raw().at("current_profile");
    if (!rows.is_array() || rows.empty()) env.fail("current_profile", "a list of at least one row");
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const std::string key = "current_profile[" + std::to_string(i) + "]";
      if (!rows[i].is_object()) env.fail(key, "an object {depth_m, speed_m_s, direction_rad}");
      const Reader row(rows[i], env.source(), env.join(key));
      CurrentProfileRow p;
      p.depth_m = row.num("depth_m");
      p.speed_m_s = row.nonNegative("speed_m_s", 0.0);
      p.direction_rad = row.num("direction_rad");
      if (!e.current_profile.empty() && !(p.depth_m > e.current_profile.back().depth_m)) {
        row.fail("depth_m", "a depth greater than the row before's (depths strictly increasing)");
      }
      e.current_profile.push_back(p);
    }
  }
  if (env.has("current_gauss_markov")) {
    const Reader gm = env.child("current_gauss_markov");
    e.current_gauss_markov = true;
    e.current_speed = readGaussMarkov(gm.child("speed"), "m_s");
    e.current_direction = readGaussMarkov(gm.child("direction"), "rad");
  }
}

const char* kDofNames[6] = {"surge", "sway", "heave", "roll", "pitch", "yaw"};

SensorSpec readSensor(const Reader& r, bool wrap) {
  SensorSpec s;
  s.sample_period_s = r.nonNegative("sample_period_s", 0.0);
  s.delay_s = r.nonNegative("delay_s", 0.0);
  s.resolution = r.nonNegative("resolution", 0.0);
  s.noise_std = r.nonNegative("noise_std", 0.0);
  s.enabled = r.boolean("enabled", true);
  s.wrap_angle = wrap;
  return s;
}

ThrusterSpec readThruster(const Reader& r) {
  ThrusterSpec t;
  t.name = r.str("name");
  t.position_body_m = r.vec3("position_body_m");
  t.direction_body = r.vec3("direction_body");
  if (std::abs(t.direction_body.norm() - 1.0) > 1e-6) r.fail("direction_body", "a unit vector");
  const std::string curve = r.str("curve");
  if (curve == "linear") t.curve = ThrustCurve::kLinear;
  else if (curve == "quadratic") t.curve = ThrustCurve::kQuadratic;
  else if (curve == "table") t.curve = ThrustCurve::kTable;
  else r.fail("curve", "one of linear, quadratic, table");
  if (t.curve == ThrustCurve::kTable) {
    const json& pts = r.raw().contains("table_points") ? r.raw().at("table_points") : json();
    if (!pts.is_array() || pts.size() < 2) r.fail("table_points", "a list of at least 2 [command, thrust_N] pairs");
    for (const auto& p : pts) t.table_points.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
    t.forward_max_n = t.table_points.back().second;
    t.backward_max_n = -t.table_points.front().second;
  } else {
    t.forward_max_n = r.positive("forward_max_n");
    t.backward_max_n = r.positive("backward_max_n");
  }
  t.dead_band = r.nonNegative("dead_band", 0.0);
  if (t.dead_band >= 1.0) r.fail("dead_band", "a number in [0, 1)");
  t.max_thrust_n = r.nonNegative("max_thrust_n", 0.0);
  if (r.has("lag")) {
    const Reader lag = r.child("lag");
    const std::string type = lag.str("type");
    if (type == "none") {
      t.lag = ThrustLag::kNone;
    } else if (type == "first_order") {
      t.lag = ThrustLag::kFirstOrder;
      t.time_constant_s = lag.positive("time_constant_s");
    } else if (type == "second_order") {
      t.lag = ThrustLag::kSecondOrder;
      t.omega_n_rad_s = lag.positive("omega_n_rad_s");
      t.zeta = lag.positive("zeta");
    } else {
      lag.fail("type", "one of none, first_order, second_order");
    }
  }
  t.rated_thrust_n = r.positive("rated_thrust_n");
  t.rated_power_w = r.nonNegative("rated_power_w", 0.0);
  t.max_rpm = r.nonNegative("max_rpm", 0.0);
  return t;
}

VehicleParams readVehicle(const Reader& r, const EnvironmentParams& env) {
  VehicleParams v;
  v.name = r.str("name");
  const Reader hull = r.child("hull");
  v.length_m = hull.positive("length_m");
  v.diameter_m = hull.positive("diameter_m");
  if (!(v.length_m > v.diameter_m)) hull.fail("length_m", "a length greater than diameter_m (torpedo hull)");
  v.mass_kg = r.positive("mass_kg");
  const Reader inertia = r.child("inertia_kgm2");
  v.inertia_kgm2 = Vec3(inertia.positive("roll"), inertia.positive("pitch"), inertia.positive("yaw"));
  v.r_cb_body_m = r.vec3("centre_of_buoyancy_body_m");
  v.net_buoyancy_n = r.num("net_buoyancy_n");

  const Reader am = r.child("added_mass");
  v.added_mass_method = am.str("method");
  v.added_mass_coriolis = am.boolean("coriolis", false);
  if (v.added_mass_method == "table") {
    const Reader table = am.child("table");
    for (int i = 0; i < 6; ++i) v.added_mass[i] = table.nonNegative(kDofNames[i], 0.0);
  } else if (v.added_mass_method == "ellipse") {
    v.added_mass = addedMassEllipse(v.length_m, v.diameter_m, v.mass_kg);
  } else if (v.added_mass_method == "strip") {
    v.added_mass = addedMassStrip(v.length_m, v.diameter_m, v.mass_kg, env.rho_kg_m3);
  } else {
    am.fail("method", "one of table, ellipse, strip");
  }

  const Reader damping = r.child("damping");
  for (int i = 0; i < 6; ++i) {
    const Reader d = damping.child(kDofNames[i]);
    v.damping.linear[i] = d.nonNegative("linear", 0.0);
    v.damping.tuner[i] = d.nonNegative("tuner", 1.0);
    if (d.has("quadratic") && d.has("drag_coefficient")) d.fail("drag_coefficient", "either quadratic or drag_coefficient, not both");
    if (d.has("drag_coefficient")) {
      v.damping.quadratic[i] = quadraticDragFromCd(static_cast<Dof>(i), d.nonNegative("drag_coefficient", 0.0),
                                                   v.length_m, v.diameter_m, env.rho_kg_m3);
    } else {
      v.damping.quadratic[i] = d.nonNegative("quadratic", 0.0);
    }
  }

  v.surface_heave_damping_ratio = damping.nonNegative("surface_heave_damping_ratio", 1.0);

  const json& thr = r.raw().contains("thrusters") ? r.raw().at("thrusters") : json();
  if (!thr.is_array()) r.fail("thrusters", "a list of thrusters");
  for (std::size_t i = 0; i < thr.size(); ++i) {
    v.thrusters.push_back(readThruster(Reader(thr[i], r.source(), r.join("thrusters[" + std::to_string(i) + "]"))));
  }
  return v;
}

}  // namespace

PlantConfig parsePlantConfig(const json& j, const std::string& source) {
  const Reader root(j, source, "");
  PlantConfig c;
  const Reader env = root.child("environment");
  c.environment.rho_kg_m3 = env.positive("water_density_kg_m3");
  c.environment.gravity_m_s2 = env.positive("gravity_m_s2");
  c.environment.current_ned_m_s = env.vec3("current_ned_m_s");
  c.environment.seabed_depth_m = env.positive("seabed_depth_m");
  c.environment.seabed_friction = env.nonNegative("seabed_friction", 0.5);
  readVaryingCurrent(env, c.environment);

  c.vehicle = readVehicle(root.child("vehicle"), c.environment);

  const Reader init = root.child("initial_state");
  c.initial.position_ned_m = init.vec3("position_ned_m");
  c.initial.rpy_rad = init.vec3("rpy_rad");
  c.initial.velocity_body_m_s = init.vec3("velocity_body_m_s");
  c.initial.angular_velocity_body_rad_s = init.vec3("angular_velocity_body_rad_s");

  const Reader sensors = root.child("sensors");
  c.sensors.position = readSensor(sensors.child("position"), false);
  c.sensors.depth = readSensor(sensors.child("depth"), false);
  c.sensors.altitude = readSensor(sensors.child("altitude"), false);
  c.sensors.attitude = readSensor(sensors.child("attitude"), true);
  c.sensors.heading = readSensor(sensors.child("heading"), true);
  c.sensors.velocity = readSensor(sensors.child("velocity"), false);
  c.sensors.angular_velocity = readSensor(sensors.child("angular_velocity"), false);

  const Reader physics = root.child("physics");
  c.timestep_s = physics.positive("timestep_s");
  c.integrator = physics.str("integrator");
  if (c.integrator != "RK4" && c.integrator != "Euler") physics.fail("integrator", "RK4 or Euler");

  const Reader clock = root.child("clock");
  const std::string mode = clock.str("mode");
  if (mode != "lockstep" && mode != "realtime") clock.fail("mode", "lockstep or realtime");
  c.clock.lockstep = mode == "lockstep";
  c.clock.control_period_s = clock.positive("control_period_s");
  c.clock.realtime_factor = clock.positive("realtime_factor");
  c.clock.ack_timeout_s = clock.positive("ack_timeout_s");
  c.clock.keep_cpu_awake = clock.boolean("keep_cpu_awake", true);
  const double steps = c.clock.control_period_s / c.timestep_s;
  if (std::abs(steps - std::round(steps)) > 1e-9 || std::round(steps) < 1) {
    clock.fail("control_period_s", "a whole multiple of physics.timestep_s");
  }

  c.duration_s = root.positive("duration_s");
  c.watchdog_timeout_s = root.positive("watchdog_timeout_s");
  if (!j.contains("seed") || !j.at("seed").is_number_integer() || j.at("seed").get<std::int64_t>() < 0) {
    root.fail("seed", "a non-negative integer");
  }
  c.seed = j.at("seed").get<std::uint64_t>();
  return c;
}

CurrentSpec currentSpec(const EnvironmentParams& env) {
  CurrentSpec spec;
  spec.constant_ned_m_s = env.current_ned_m_s;
  spec.profile = env.current_profile;
  spec.gauss_markov = env.current_gauss_markov;
  spec.speed = env.current_speed;
  spec.direction = env.current_direction;
  return spec;
}

PlantConfig loadPlantConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the plant config");
  json j;
  try {
    in >> j;
  } catch (const json::exception& e) {
    throw std::runtime_error(path + ": not valid JSON: " + e.what());
  }
  return parsePlantConfig(j, path);
}

json coefficientsJson(const PlantConfig& cfg) {
  const VehicleParams& v = cfg.vehicle;
  json j;
  auto vec6 = [](const Vec6& x) { return std::vector<double>(x.data(), x.data() + 6); };
  j["dof_order"] = {"surge", "sway", "heave", "roll", "pitch", "yaw"};
  j["mass_kg"] = v.mass_kg;
  j["inertia_kgm2"] = {v.inertia_kgm2.x(), v.inertia_kgm2.y(), v.inertia_kgm2.z()};
  j["added_mass_method"] = v.added_mass_method;
  j["added_mass"] = vec6(v.added_mass);
  j["added_mass_units"] = "kg (surge, sway, heave), kg m^2 (roll, pitch, yaw); magnitudes of -X_udot ...";
  j["added_mass_coriolis"] = v.added_mass_coriolis;
  j["linear_damping"] = vec6(v.damping.linear);
  j["quadratic_damping"] = vec6(v.damping.quadratic);
  j["quadratic_tuner"] = vec6(v.damping.tuner);
  j["surface_heave_damping_ratio"] = v.surface_heave_damping_ratio;
  j["buoyancy_full_n"] = fullBuoyancyN(cfg);
  j["weight_n"] = v.mass_kg * cfg.environment.gravity_m_s2;
  j["centre_of_buoyancy_body_m"] = {v.r_cb_body_m.x(), v.r_cb_body_m.y(), v.r_cb_body_m.z()};
  json thrusters = json::array();
  for (const auto& t : v.thrusters) {
    thrusters.push_back({{"name", t.name},
                         {"forward_max_n", t.forward_max_n},
                         {"backward_max_n", t.backward_max_n},
                         {"rated_thrust_n", t.rated_thrust_n},
                         {"rated_power_w", t.rated_power_w}});
  }
  j["thrusters"] = thrusters;
  return j;
}

}  // namespace auvsim
