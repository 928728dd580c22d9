// Ownership of MuJoCo's model and data: whatever MuJoCo allocates for a HullSim (mju_malloc,
// counted here through mju_user_malloc / mju_user_free) is freed when it goes, and when its
// construction throws half-way, before and after the model exists; the mjcb_passive hook is
// undone with it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "hull/hull_sim.hpp"
#include "hull/mjcf.hpp"

namespace auvsim {
namespace {

long g_outstanding = 0;  // blocks mju_malloc gave out and mju_free did not take back yet

void* countingMalloc(std::size_t n) {
  ++g_outstanding;
  // As MuJoCo's own allocator: aligned, freed with std::free.
  return std::aligned_alloc(64, (n + 63) / 64 * 64);
}
void countingFree(void* p) {
  if (p) --g_outstanding;
  std::free(p);
}

// Counts MuJoCo's allocations for the test's lifetime.
class MujocoOwnership : public ::testing::Test {
 protected:
  void SetUp() override {
    g_outstanding = 0;
    mju_user_malloc = countingMalloc;
    mju_user_free = countingFree;
  }
  void TearDown() override {
    mju_user_malloc = nullptr;
    mju_user_free = nullptr;
  }
};

PlantConfig smallHull() {
  PlantConfig c;
  VehicleParams& v = c.vehicle;
  v.name = "ownership_test";
  v.length_m = 2.0;
  v.diameter_m = 0.2;
  v.mass_kg = 50.0;
  v.inertia_kgm2 = Vec3(0.3, 20.0, 20.0);
  v.r_cb_body_m = Vec3::Zero();
  v.added_mass << 0.05, 50.0, 50.0, 0.0, 10.0, 10.0;
  v.damping.linear.setZero();
  v.damping.quadratic.setZero();
  v.damping.tuner.setZero();
  c.initial.position_ned_m = Vec3(0, 0, 5);
  c.timestep_s = 0.005;
  c.integrator = "RK4";
  return c;
}

TEST_F(MujocoOwnership, HullSimFreesItsModelAndDataAndUnhooksThePassiveCallback) {
  const mjfGeneric before = mjcb_passive;
  {
    HullSim sim(smallHull());
    sim.step();
    EXPECT_GT(g_outstanding, 0);  // the counter sees the model and the data
    EXPECT_NE(mjcb_passive, before);
  }
  EXPECT_EQ(g_outstanding, 0);
  EXPECT_EQ(mjcb_passive, before);
}

// The model is loaded, then refused (two free bodies: nv = 12): the throw frees it.
TEST_F(MujocoOwnership, RefusedModelIsFreedByTheThrow) {
  const std::string two_bodies = R"(<mujoco>
  <worldbody>
    <body name="a"><freejoint/><geom type="sphere" size="0.1" mass="1"/></body>
    <body name="b" pos="1 0 0"><freejoint/><geom type="sphere" size="0.1" mass="1"/></body>
  </worldbody>
</mujoco>)";
  try {
    loadHullModel(two_bodies);
    FAIL() << "a model of two free bodies was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("exactly one free joint"), std::string::npos) << e.what();
  }
  EXPECT_EQ(g_outstanding, 0);
}

TEST_F(MujocoOwnership, AcceptedModelIsFreedWithItsHandle) {
  MjModelPtr model = loadHullModel(hullMjcf(smallHull()));
  ASSERT_TRUE(model);
  EXPECT_EQ(model->nv, 6);
  for (int i = 0; i < model->nv; ++i) EXPECT_EQ(model->dof_simplenum[i], 0);
  EXPECT_GT(g_outstanding, 0);
  model.reset();
  EXPECT_EQ(g_outstanding, 0);
}

// MuJoCo rejects the generated text (an integrator it does not know): HullSim's constructor
// throws and nothing is left allocated, nor hooked.
TEST_F(MujocoOwnership, RejectedConfigThrowsWithoutLeaking) {
  const mjfGeneric before = mjcb_passive;
  PlantConfig c = smallHull();
  c.integrator = "NoSuchIntegrator";
  EXPECT_THROW(HullSim sim(c), std::runtime_error);
  EXPECT_EQ(g_outstanding, 0);
  EXPECT_EQ(mjcb_passive, before);
}

}  // namespace
}  // namespace auvsim
