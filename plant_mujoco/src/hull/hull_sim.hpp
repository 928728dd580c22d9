// The hull in MuJoCo 2.2 with our hydrodynamics (no LCM): rigid-body dynamics and gravity are
// MuJoCo's; added mass goes into the joint-space inertia matrix inside mjcb_passive so the
// solve is implicit; damping, buoyancy at CB, the added-mass frame terms and thrust go into
// qfrc_passive (as a force -M_A v' from the last step the added mass would be explicit and
// diverge once it exceeds the rigid mass, as Y_v' does). One HullSim owns one mjModel / mjData
// (through MjModelPtr / MjDataPtr, freed however the constructor or the object ends).
#pragma once

#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>
#include <Eigen/Geometry>

#include "core/current.hpp"
#include "core/hydrodynamics.hpp"
#include "core/sensor.hpp"
#include "core/thruster.hpp"
#include "hull/vehicle_config.hpp"

namespace auvsim {

// What the sensors report (see nav_t.lcm for the meaning of each field).
struct NavMeasurement {
  int valid_mask = 0;  // nav_t VALID_* bits
  Vec3 position_ned_m = Vec3::Zero();
  double depth_m = 0.0;
  double altitude_m = 0.0;
  Vec3 rpy_rad = Vec3::Zero();
  Vec3 velocity_body_m_s = Vec3::Zero();
  Vec3 angular_velocity_body_rad_s = Vec3::Zero();
};

// Owning handles of MuJoCo's C objects: mj_deleteModel / mj_deleteData when they go.
struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

// The hull's MJCF (hullMjcf) as a MuJoCo model, checked to be one free body (nv = 6) and with
// every DOF's "simple" flag cleared (see HullSim::HullSim); throws std::runtime_error when MuJoCo
// rejects the text or the model is not one free body (the model is freed either way).
MjModelPtr loadHullModel(const std::string& mjcf);

// MuJoCo found NaN, Inf or a huge value (beyond mjMAXVAL) in the positions, velocities or
// accelerations in a step (its warning mjWARN_BADQPOS, mjWARN_BADQVEL or mjWARN_BADQACC): it then
// resets the state to the model's initial one and goes on, so the run cannot go on as if nothing
// happened. what() is the plant's one-line account: which warning, at which simulated time, at
// which DOF.
class SimulationDiverged : public std::runtime_error {
 public:
  SimulationDiverged(const std::string& text, int warning, int dof, double time_s)
      : std::runtime_error(text), warning_(warning), dof_(dof), time_s_(time_s) {}
  int warning() const { return warning_; }  // mjWARN_BADQPOS, mjWARN_BADQVEL or mjWARN_BADQACC
  int dof() const { return dof_; }          // MuJoCo's index: of qpos for BADQPOS, of qvel otherwise
  double time_s() const { return time_s_; } // the simulated time at the start of the step [s]

 private:
  int warning_;
  int dof_;
  double time_s_;
};

class HullSim {
 public:
  // hydrodynamics = false gives the bare MuJoCo model (same MJCF, no callback): for benchmarks.
  explicit HullSim(const PlantConfig& cfg, bool hydrodynamics = true);
  ~HullSim();
  HullSim(const HullSim&) = delete;
  HullSim& operator=(const HullSim&) = delete;

  // Normalized commands, one per thruster in vehicle order (clamped to [-1, 1]).
  void setThrusterCommands(const std::vector<double>& commands);
  // One physics step: thruster lags, MuJoCo step, sensor sampling. Throws SimulationDiverged when
  // MuJoCo found the state bad in it (and reset it), and again at every later call, without
  // stepping the reset model.
  void step();

  // The simulated time [s]; once the simulation became unstable, the time of the step in which it
  // did (MuJoCo's data then hold the reset model's).
  double time() const { return diverged_ ? diverged_->time_s() : data_->time; }
  const std::string& mjcf() const { return mjcf_; }
  const PlantConfig& config() const { return cfg_; }
  const mjModel* model() const { return model_.get(); }
  mjData* data() { return data_.get(); }
  const std::vector<Thruster>& thrusters() const { return thrusters_; }

  // Ground truth.
  Vec3 positionNed() const;
  Eigen::Quaterniond quatNedBody() const;
  Mat3 rotationNedBody() const;
  Vec3 rpy() const;                      // ZYX roll, pitch, yaw [rad]
  Vec6 nuBody() const;                   // [u v w p q r] over ground, body frame
  Vec6 nuWaterBody() const;              // relative to the water
  // The water's velocity over ground at the CG now, NED [m/s] (core/current.hpp: the constant part,
  // the table against depth at the CG's depth and the Gauss-Markov part).
  Vec3 currentNed() const { return current_.velocityNed(data_->time, data_->qpos[2]); }
  const WaterCurrent& current() const { return current_; }
  Vec6 nuDotBody() const;                // time derivative of nuBody at the last step
  SubmergedPart submergedPart() const { return submergedPart(rotationNedBody()); }  // hull below the surface
  double submergedFraction() const { return submergedPart().fraction; }
  // 0.5 nu_r^T (M_RB + M_A) nu_r [J]: the water-relative velocity (nuWaterBody) for the rigid-body
  // and the added inertia alike, the energy a constant current leaves conserved.
  double kineticEnergy() const;

  NavMeasurement measure() const;

  // Added-mass block in the free joint's coordinates (world-frame linear, body-frame angular).
  Mat6 addedMassJointSpace() const;

  // Runs inside mjcb_passive (public so the C callback can reach it).
  void passive();

 private:
  SubmergedPart submergedPart(const Mat3& R_ned_body) const;  // the same for an attitude already at hand

  void sampleSensors();

  PlantConfig cfg_;
  bool hydro_;
  std::string mjcf_;
  // Declared in this order so that they go in the reverse one: the mjcb_passive registration
  // first, then the data, then the model it was made from.
  MjModelPtr model_;
  MjDataPtr data_;
  struct PassiveUnregister {
    void operator()(const mjData* d) const;
  };
  // The mjcb_passive registration of data_ (hydrodynamics on), undone when it goes.
  std::unique_ptr<const mjData, PassiveUnregister> passive_registration_;
  std::vector<Thruster> thrusters_;
  double buoyancy_full_n_ = 0.0;
  std::unique_ptr<SimulationDiverged> diverged_;  // set by the step in which MuJoCo reset the state
  std::vector<mjtNum> qm_after_add_;     // guard against adding M_A twice to one mass matrix
  std::mt19937_64 rng_;
  WaterCurrent current_;  // its own generator, seeded from cfg.seed (core/current.hpp)
  struct Channels {
    SensorChannel north, east, depth, altitude, roll, pitch, heading, u, v, w, p, q, r;
  };
  std::unique_ptr<Channels> sensors_;
};

}  // namespace auvsim
