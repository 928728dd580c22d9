// HullSim: MuJoCo stepping with added mass in the mass matrix and our hydrodynamic loads.
#include "hull/hull_sim.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "auv/nav_t.hpp"  // the valid bits (header only: the hull layer sends nothing)
#include "core/hydrodynamics.hpp"
#include "hull/mjcf.hpp"

namespace auvsim {
namespace {

// mjcb_passive is global; our state is keyed by mjData*. The previous callback is kept and
// called for every mjData that is not ours, and restored when the last HullSim goes away if
// the installed callback is still ours.
std::mutex g_mutex;
std::map<const mjData*, HullSim*> g_sims;
mjfGeneric g_previous_passive = nullptr;

void passiveCallback(const mjModel* m, mjData* d) {
  auto it = g_sims.find(d);
  if (it != g_sims.end()) {
    it->second->passive();
  } else if (g_previous_passive) {
    g_previous_passive(m, d);
  }
}

// MuJoCo's own warning handler also appends to MUJOCO_LOG.TXT in the working folder (wherever
// the user ran auvsim); ours says it on stderr only, which the plant's log keeps. A handler
// someone else installed is left alone.
void warnOnStderr(const char* text) { std::fprintf(stderr, "plant_mujoco: MuJoCo warning: %s\n", text); }

void registerSim(const mjData* d, HullSim* sim) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (mju_user_warning == nullptr) mju_user_warning = warnOnStderr;
  if (g_sims.empty()) {
    g_previous_passive = mjcb_passive;
    mjcb_passive = passiveCallback;
  }
  g_sims[d] = sim;
}

void unregisterSim(const mjData* d) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_sims.erase(d);
  if (g_sims.empty() && mjcb_passive == passiveCallback) {
    mjcb_passive = g_previous_passive;
    g_previous_passive = nullptr;
  }
}

// An mjVFS (a large struct, so on the heap) whose files are freed with it.
struct VfsDeleter {
  void operator()(mjVFS* vfs) const {
    mj_deleteVFS(vfs);
    delete vfs;
  }
};

MjModelPtr loadFromString(const std::string& xml) {
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  const char* name = "hull.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
    throw std::runtime_error("MuJoCo VFS: cannot create the model file");
  }
  const int idx = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char error[1000] = "";
  MjModelPtr m(mj_loadXML(name, vfs.get(), error, sizeof(error)));
  if (!m) throw std::runtime_error(std::string("MuJoCo rejected the generated model: ") + error);
  return m;
}

}  // namespace

MjModelPtr loadHullModel(const std::string& mjcf) {
  MjModelPtr model = loadFromString(mjcf);
  if (model->nv != 6) throw std::runtime_error("hull model must have exactly one free joint");
  // MuJoCo marks DOFs whose body inertial frame coincides with the body frame as "simple" and
  // then ignores off-diagonal mass-matrix entries in mj_factorM / mj_solveLD / mj_mulM. The
  // rotated added-mass block has off-diagonal entries, so clear the flag (test
  //  HullSim.MassMatrixHoldsRotatedAddedMass).
  for (int i = 0; i < model->nv; ++i) model->dof_simplenum[i] = 0;
  return model;
}

void HullSim::PassiveUnregister::operator()(const mjData* d) const { unregisterSim(d); }

HullSim::HullSim(const PlantConfig& cfg, bool hydrodynamics)
    : cfg_(cfg), hydro_(hydrodynamics), mjcf_(hullMjcf(cfg)), rng_(cfg.seed),
      current_(currentSpec(cfg.environment), cfg.seed) {
  // Every MuJoCo object is owned from the moment it exists: a throw anywhere below frees it.
  model_ = loadHullModel(mjcf_);
  data_.reset(mj_makeData(model_.get()));
  if (!data_) throw std::runtime_error("MuJoCo could not allocate the simulation data");
  // Initial velocity: linear DOFs are world-frame, angular DOFs body-frame.
  const Mat3 R = rotationNedBody();
  const Vec3 v_world = R * cfg.initial.velocity_body_m_s;
  for (int i = 0; i < 3; ++i) {
    data_->qvel[i] = v_world[i];
    data_->qvel[3 + i] = cfg.initial.angular_velocity_body_rad_s[i];
  }
  for (const auto& spec : cfg.vehicle.thrusters) thrusters_.emplace_back(spec);
  buoyancy_full_n_ = fullBuoyancyN(cfg);
  const SensorsParams& s = cfg.sensors;
  sensors_.reset(new Channels{SensorChannel(s.position), SensorChannel(s.position), SensorChannel(s.depth),
                              SensorChannel(s.altitude), SensorChannel(s.attitude), SensorChannel(s.attitude),
                              SensorChannel(s.heading), SensorChannel(s.velocity), SensorChannel(s.velocity),
                              SensorChannel(s.velocity), SensorChannel(s.angular_velocity),
                              SensorChannel(s.angular_velocity), SensorChannel(s.angular_velocity)});
  if (hydro_) {
    registerSim(data_.get(), this);
    passive_registration_.reset(data_.get());
  }
  mj_forward(model_.get(), data_.get());
  sampleSensors();
}

// The members go in reverse order: the registration, then the data, then the model.
HullSim::~HullSim() = default;

void HullSim::setThrusterCommands(const std::vector<double>& commands) {
  if (commands.size() != thrusters_.size()) throw std::invalid_argument("one command per thruster expected");
  for (std::size_t i = 0; i < thrusters_.size(); ++i) thrusters_[i].setCommand(commands[i]);
}

namespace {
// What MuJoCo's index in qpos (BADQPOS) or qvel (BADQVEL, BADQACC) is on the hull's free joint:
// its linear coordinates are the world's (NED), its angular velocity the body's (FRD).
std::string freeJointCoordinate(int warning, int index) {
  static const char* const qpos[] = {"north position", "east position", "depth", "quaternion w", "quaternion x",
                                     "quaternion y", "quaternion z"};
  static const char* const qvel[] = {"north velocity", "east velocity", "down velocity", "roll rate p",
                                     "pitch rate q", "yaw rate r"};
  const bool position = warning == mjWARN_BADQPOS;
  if (index < 0 || index >= (position ? 7 : 6)) return "";
  return position ? qpos[index] : qvel[index];
}

// MuJoCo's own text of a warning, its first sentence ("Nan, Inf or huge value in QVEL at DOF 2").
std::string warningSentence(int warning, int info) {
  std::string text = mju_warningText(warning, info);
  const std::size_t end = text.find('.');
  return end == std::string::npos ? text : text.substr(0, end);
}
}  // namespace

void HullSim::step() {
  if (diverged_) throw *diverged_;  // never a step of the state MuJoCo reset
  for (auto& t : thrusters_) t.step(model_->opt.timestep);
  const double t_s = data_->time;
  current_.beginStep(t_s, model_->opt.timestep);  // the Gauss-Markov part's value at the step's end
  // MuJoCo checks the positions and velocities at the start of mj_step and the accelerations after
  // mj_forward; on a bad value it resets the data (its warning counts too), then counts that
  // warning once more: a count that changed is the warning of this step.
  static constexpr int kChecked[] = {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC};
  int before[3];
  for (int i = 0; i < 3; ++i) before[i] = data_->warning[kChecked[i]].number;
  mj_step(model_.get(), data_.get());
  for (int i = 0; i < 3; ++i) {
    const mjWarningStat& w = data_->warning[kChecked[i]];
    if (w.number == before[i]) continue;
    const std::string where = freeJointCoordinate(kChecked[i], w.lastinfo);
    std::ostringstream text;
    text << std::setprecision(10) << "the simulation became unstable at t = " << t_s << " s (MuJoCo: "
         << warningSentence(kChecked[i], w.lastinfo) << (where.empty() ? "" : ", the hull's " + where)
         << "); MuJoCo reset the state, so the plant stopped: look for an extreme force (thrust, buoyancy), "
            "a long physics step or a vehicle file's units";
    diverged_ = std::make_unique<SimulationDiverged>(text.str(), kChecked[i], w.lastinfo, t_s);
    throw *diverged_;
  }
  sampleSensors();
}

Vec3 HullSim::positionNed() const { return Vec3(data_->qpos[0], data_->qpos[1], data_->qpos[2]); }

Eigen::Quaterniond HullSim::quatNedBody() const {
  return Eigen::Quaterniond(data_->qpos[3], data_->qpos[4], data_->qpos[5], data_->qpos[6]).normalized();
}

Mat3 HullSim::rotationNedBody() const { return quatNedBody().toRotationMatrix(); }

Vec3 HullSim::rpy() const {
  const Mat3 R = rotationNedBody();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  return Vec3(std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0)));
}

Vec6 HullSim::nuBody() const {
  const Mat3 R = rotationNedBody();
  Vec6 nu;
  nu.head<3>() = R.transpose() * Vec3(data_->qvel[0], data_->qvel[1], data_->qvel[2]);
  nu.tail<3>() = Vec3(data_->qvel[3], data_->qvel[4], data_->qvel[5]);
  return nu;
}

Vec6 HullSim::nuWaterBody() const {
  Vec6 nu = nuBody();
  nu.head<3>() -= rotationNedBody().transpose() * currentNed();
  return nu;
}

Vec6 HullSim::nuDotBody() const {
  // qacc: world-frame linear acceleration, body-frame angular acceleration. For the body-frame
  // velocity nu1 = R^T v: d(nu1)/dt = R^T a_world - omega x nu1.
  const Mat3 R = rotationNedBody();
  const Vec6 nu = nuBody();
  const Vec3 omega = nu.tail<3>();
  Vec6 nudot;
  nudot.head<3>() = R.transpose() * Vec3(data_->qacc[0], data_->qacc[1], data_->qacc[2]) - omega.cross(nu.head<3>());
  nudot.tail<3>() = Vec3(data_->qacc[3], data_->qacc[4], data_->qacc[5]);
  return nudot;
}

SubmergedPart HullSim::submergedPart(const Mat3& R_ned_body) const {
  return auvsim::submergedPart(R_ned_body, data_->qpos[2], cfg_.vehicle.length_m, cfg_.vehicle.diameter_m);
}

double HullSim::kineticEnergy() const {
  Vec6 m_total;
  const VehicleParams& v = cfg_.vehicle;
  m_total << v.mass_kg, v.mass_kg, v.mass_kg, v.inertia_kgm2.x(), v.inertia_kgm2.y(), v.inertia_kgm2.z();
  // Relative to the water, rigid-body and added inertia alike: in a constant uniform current the
  // equation of motion is the same in nu_r as in nu without a current (C_RB about the CG does not
  // depend on the linear velocity), so this is the energy that is conserved without damping,
  // thrust and restoring loads. (Rigid body over ground plus added mass over water is not.)
  const Vec6 nu_r = nuWaterBody();
  double e = 0.0;
  for (int i = 0; i < 6; ++i) e += 0.5 * (m_total[i] + v.added_mass[i]) * nu_r[i] * nu_r[i];
  return e;
}

Mat6 HullSim::addedMassJointSpace() const {
  const Mat3 R = rotationNedBody();
  const Vec6& ma = cfg_.vehicle.added_mass;
  Mat6 block = Mat6::Zero();
  block.topLeftCorner<3, 3>() = R * ma.head<3>().asDiagonal() * R.transpose();
  block.bottomRightCorner<3, 3>() = ma.tail<3>().asDiagonal();
  return block;
}

void HullSim::passive() {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  // 1. Added mass into qM (lower triangle, per DOF row along the parent chain:
  //    qM[dof_Madr[i] + k] = M(i, j_k), j_0 = i, j_{k+1} = parent(j_k)), then refactor.
  //    If the passive stage ran without a fresh mass matrix, qM still holds our sum: skip.
  const bool already_added =
      !qm_after_add_.empty() && std::equal(qm_after_add_.begin(), qm_after_add_.end(), d->qM);
  if (!already_added) {
    const Mat6 block = addedMassJointSpace();
    for (int i = 0; i < m->nv; ++i) {
      int j = i;
      for (int adr = m->dof_Madr[i]; j >= 0; ++adr, j = m->dof_parentid[j]) d->qM[adr] += block(i, j);
    }
    mj_factorM(m, d);
    qm_after_add_.assign(d->qM, d->qM + m->nM);
  }

  // 2. Loads in the body frame (forces on the body, about CG).
  const Mat3 R = rotationNedBody();
  const Vec6 nu_r = nuWaterBody();
  const Vec3 omega = nu_r.tail<3>();
  const Vec6& ma = cfg_.vehicle.added_mass;
  Vec6 load = dampingLoad(cfg_.vehicle.damping, nu_r);
  if (cfg_.vehicle.added_mass_coriolis) load += addedMassCoriolisLoad(ma, nu_r);
  // Near the surface the buoyancy shrinks with the wet volume and moves with its centroid.
  const SubmergedPart wet = submergedPart(R);
  load += buoyancyLoad(R, cfg_.vehicle.r_cb_body_m + wet.centroid_body_m, buoyancy_full_n_, wet.fraction);
  for (const auto& t : thrusters_) {
    const Vec3 f = t.spec().direction_body * t.thrust();
    load.head<3>() += f;
    load.tail<3>() += t.spec().position_body_m.cross(f);
  }
  // Water that accelerates (a Gauss-Markov current; a vertical current through a shear): the
  // added mass acts on the acceleration relative to the water, so it gains M_A,lin R^T a_w, and
  // the pressure gradient that accelerates the water pushes on the displaced (wet) volume at its
  // centroid, rho V_wet a_w (Froude-Krylov): a neutral hull at rest in the water moves with it.
  // a_w is the water's own acceleration (WaterCurrent::accelerationNed). Without it nothing is added.
  if (current_.accelerates()) {
    const Vec3 a_w = R.transpose() * current_.accelerationNed(d->time, d->qpos[2]);
    const Vec3 f_added = ma.head<3>().asDiagonal() * a_w;
    const Vec3 f_pressure = (buoyancy_full_n_ / cfg_.environment.gravity_m_s2) * wet.fraction * a_w;
    load.head<3>() += f_added + f_pressure;
    load.tail<3>() += (cfg_.vehicle.r_cb_body_m + wet.centroid_body_m).cross(f_pressure);
  }
  // 3. The linear DOFs are world-frame, so qM's R M_A R^T v_world' misses the rotation of the
  //    body-frame added momentum: add R M_A,lin (omega x nu_r,lin) (d/dt of R p_body is
  //    R (p_body' + omega x p_body)). This is needed
  //    whether or not the C_A (Munk) terms are on.
  const Vec3 frame_term = ma.head<3>().asDiagonal() * omega.cross(Vec3(nu_r.head<3>()));
  const Vec3 f_world = R * (load.head<3>() + frame_term);
  for (int i = 0; i < 3; ++i) {
    d->qfrc_passive[i] += f_world[i];
    d->qfrc_passive[3 + i] += load[3 + i];
  }
  // 4. At the surface only (a waterplane exists): the radiation-like heave damping, along the
  //    vertical at the CG against the heave rate relative to the water (docs/physics.md,
  //    "Buoyancy and the surface").
  //    Nothing is added to a hull all wet or all dry, so their motion is the same to the bit.
  if (wet.waterplane_area_m2 > 0.0 && cfg_.vehicle.surface_heave_damping_ratio > 0.0) {
    const double b = surfaceHeaveDampingCoefficient(cfg_.vehicle.surface_heave_damping_ratio,
                                                    cfg_.environment.rho_kg_m3, cfg_.environment.gravity_m_s2,
                                                    wet.waterplane_area_m2, cfg_.vehicle.mass_kg + ma[kHeave]);
    d->qfrc_passive[2] -= b * (d->qvel[2] - currentNed().z());
  }
}

void HullSim::sampleSensors() {
  const double t = data_->time;
  const Vec3 p = positionNed();
  const Vec3 a = rpy();
  const Vec6 nu = nuBody();
  Channels& s = *sensors_;
  s.north.offer(t, p.x(), rng_);
  s.east.offer(t, p.y(), rng_);
  s.depth.offer(t, p.z(), rng_);
  s.altitude.offer(t, cfg_.environment.seabed_depth_m - p.z(), rng_);
  s.roll.offer(t, a.x(), rng_);
  s.pitch.offer(t, a.y(), rng_);
  s.heading.offer(t, a.z(), rng_);
  s.u.offer(t, nu[0], rng_);
  s.v.offer(t, nu[1], rng_);
  s.w.offer(t, nu[2], rng_);
  s.p.offer(t, nu[3], rng_);
  s.q.offer(t, nu[4], rng_);
  s.r.offer(t, nu[5], rng_);
}

NavMeasurement HullSim::measure() const {
  const double t = data_->time;
  const Channels& s = *sensors_;
  NavMeasurement n;
  // The bits are the bus contract's (the generated nav_t header), defined once in lcmtypes/nav_t.lcm.
  if (s.north.valid(t) && s.east.valid(t)) n.valid_mask |= auv::nav_t::VALID_POSITION;
  if (s.depth.valid(t)) n.valid_mask |= auv::nav_t::VALID_DEPTH;
  if (s.altitude.valid(t)) n.valid_mask |= auv::nav_t::VALID_ALTITUDE;
  // VALID_ATTITUDE vouches for the heading. Without an attitude sensor (a compass alone, as the
  // thesis's Gavia link gave), roll and pitch read 0, the passively level hull, as the
  // navigation bridge does; with one, they must be valid too.
  const bool roll_pitch = !cfg_.sensors.attitude.enabled || (s.roll.valid(t) && s.pitch.valid(t));
  if (s.heading.valid(t) && roll_pitch) n.valid_mask |= auv::nav_t::VALID_ATTITUDE;
  if (s.u.valid(t) && s.v.valid(t) && s.w.valid(t)) n.valid_mask |= auv::nav_t::VALID_VELOCITY;
  if (s.p.valid(t) && s.q.valid(t) && s.r.valid(t)) n.valid_mask |= auv::nav_t::VALID_ANGULAR_VELOCITY;
  n.depth_m = s.depth.read(t);
  n.position_ned_m = Vec3(s.north.read(t), s.east.read(t), n.depth_m);
  n.altitude_m = s.altitude.read(t);
  n.rpy_rad = Vec3(s.roll.read(t), s.pitch.read(t), s.heading.read(t));
  n.velocity_body_m_s = Vec3(s.u.read(t), s.v.read(t), s.w.read(t));
  n.angular_velocity_body_rad_s = Vec3(s.p.read(t), s.q.read(t), s.r.read(t));
  return n;
}

}  // namespace auvsim
