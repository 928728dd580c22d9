// Unit tests of the body-frame hydrodynamic loads (core/hydrodynamics.hpp): damping, quadratic
// drag from C_D, added-mass Coriolis / Munk moment, the hull's wet part and buoyancy.
#include "core/hydrodynamics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <random>
#include <vector>

namespace auvsim {
namespace {

Vec6 randomVec6(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Vec6 x;
  for (int i = 0; i < 6; ++i) x[i] = u(rng);
  return x;
}

DampingCoefficients gaviaLikeDamping() {
  DampingCoefficients c;
  c.linear << 9.0, 12.0, 12.0, 2.0, 12.0, 12.0;        // kg/s, kg m^2/s
  c.quadratic << 5.8, 276.0, 276.0, 0.5, 24.0, 24.0;   // kg/m, kg m^2
  c.tuner << 1.0, 0.45, 0.45, 1.0, 1.5, 1.5;           // -
  return c;
}

// ---------------------------------------------------------------- quadratic drag from C_D

// Gavia as tested: L = 2.3 m, D = 0.2 m (r = 0.1 m), rho = 1000 kg/m^3; tolerance 1e-9 relative.
//   surge: 0.5 * 1000 * (pi * 0.1^2) * 0.37 = 1.85 pi          = 5.811946409141117 kg/m
//   sway:  0.5 * 1000 * (2.3 * 0.2) * 1.2   = 500 * 0.46 * 1.2 = 276 kg/m (heave the same)
//   yaw:   1000 * 0.55 * 0.2 * 2.3^4 / 128  = 110 * 27.9841 / 128 = 24.0488359375 kg m^2 (pitch the same)
//   roll:  0
TEST(QuadraticDragFromCd, GaviaHandValues) {
  const double length_m = 2.3, diameter_m = 0.2, rho = 1000.0;
  EXPECT_NEAR(quadraticDragFromCd(kSurge, 0.37, length_m, diameter_m, rho), 5.811946409141117,
              1e-9 * 5.811946409141117);
  EXPECT_NEAR(quadraticDragFromCd(kSway, 1.2, length_m, diameter_m, rho), 276.0, 1e-9 * 276.0);
  EXPECT_NEAR(quadraticDragFromCd(kHeave, 1.2, length_m, diameter_m, rho), 276.0, 1e-9 * 276.0);
  EXPECT_NEAR(quadraticDragFromCd(kYaw, 0.55, length_m, diameter_m, rho), 24.0488359375,
              1e-9 * 24.0488359375);
  EXPECT_NEAR(quadraticDragFromCd(kPitch, 0.55, length_m, diameter_m, rho), 24.0488359375,
              1e-9 * 24.0488359375);
  EXPECT_EQ(quadraticDragFromCd(kRoll, 0.55, length_m, diameter_m, rho), 0.0);
}

// The yaw formula is two half-hulls, each of lateral area L D / 2 with its force at L/4:
// moment = 2 * [0.5 rho C_D (L D / 2) (r L/4)^2] * (L/4), i.e. coefficient 2*0.5*rho*C_D*(L D/2)*(L/4)^3.
// Checked against that product directly for another hull; tolerance 1e-12 relative.
TEST(QuadraticDragFromCd, YawIsTwoHalfCylindersAtQuarterLength) {
  const double length_m = 3.5, diameter_m = 0.2, rho = 1025.0, cd = 0.55;
  const double quarter_m = length_m / 4.0;
  const double expected = 2.0 * 0.5 * rho * cd * (length_m * diameter_m / 2.0) * quarter_m * quarter_m * quarter_m;
  EXPECT_NEAR(quadraticDragFromCd(kYaw, cd, length_m, diameter_m, rho), expected, 1e-12 * expected);
}

// ---------------------------------------------------------------- damping

TEST(DampingLoad, ZeroVelocityGivesZeroLoad) {
  EXPECT_EQ(dampingLoad(gaviaLikeDamping(), Vec6::Zero()), Vec6::Zero());  // exact
}

// Damping is dissipative: each DOF's load opposes that DOF's velocity (strictly, for non-zero
// velocity and positive coefficients), so the power nu . tau is negative. Sign test, exact.
TEST(DampingLoad, OpposesMotionPerDof) {
  std::mt19937_64 rng(7);
  const DampingCoefficients c = gaviaLikeDamping();
  for (int trial = 0; trial < 200; ++trial) {
    const Vec6 nu = randomVec6(rng, 2.0);
    const Vec6 load = dampingLoad(c, nu);
    for (int i = 0; i < 6; ++i) EXPECT_LT(load[i] * nu[i], 0.0) << "DOF " << i;
    EXPECT_LT(nu.dot(load), 0.0);
  }
}

// Linear only: tau_i = -linear_i nu_i.  Tolerance 1e-12 absolute (loads are O(10) N).
TEST(DampingLoad, LinearOnlyClosedForm) {
  DampingCoefficients c;
  c.linear << 9.0, 12.0, 13.0, 2.0, 11.0, 12.0;
  Vec6 nu;
  nu << 1.5, -0.2, 0.1, 0.3, -0.05, 0.4;
  const Vec6 load = dampingLoad(c, nu);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(load[i], -c.linear[i] * nu[i], 1e-12) << "DOF " << i;
}

// Quadratic only: tau_i = -tuner_i quadratic_i |nu_i| nu_i.  Tolerance 1e-12 absolute.
TEST(DampingLoad, QuadraticOnlyClosedForm) {
  DampingCoefficients c;
  c.quadratic << 5.8, 276.0, 276.0, 0.5, 24.0, 24.0;
  c.tuner << 1.0, 0.45, 0.45, 1.0, 1.5, 1.5;
  Vec6 nu;
  nu << 1.5, -0.2, 0.1, 0.3, -0.05, 0.4;
  const Vec6 load = dampingLoad(c, nu);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(load[i], -c.tuner[i] * c.quadratic[i] * std::abs(nu[i]) * nu[i], 1e-12) << "DOF " << i;
  }
}

// Thesis-faithful sway, by hand: Y_v = 12 kg/s, Y_v|v| = 276 kg/m, tuner 0.45, v = 0.5 m/s:
//   Y = -(12 * 0.5 + 0.45 * 276 * 0.5 * 0.5) = -(6 + 31.05) = -37.05 N.  Tolerance 1e-12 N.
TEST(DampingLoad, GaviaSwayByHand) {
  DampingCoefficients c;
  c.linear[kSway] = 12.0;
  c.quadratic[kSway] = 276.0;
  c.tuner[kSway] = 0.45;
  Vec6 nu = Vec6::Zero();
  nu[kSway] = 0.5;
  EXPECT_NEAR(dampingLoad(c, nu)[kSway], -37.05, 1e-12);
  nu[kSway] = -0.5;  // odd in velocity
  EXPECT_NEAR(dampingLoad(c, nu)[kSway], 37.05, 1e-12);
}

// The tuner multiplies only the quadratic part: load(k * tuner) - load_linear = k (load(tuner) -
// load_linear), and tuner 0 leaves the pure linear load. Tolerance 1e-12 absolute.
TEST(DampingLoad, TunerScalesOnlyQuadraticPart) {
  const DampingCoefficients base = gaviaLikeDamping();
  DampingCoefficients linear_only = base;
  linear_only.quadratic.setZero();
  DampingCoefficients doubled = base;
  doubled.tuner *= 2.0;
  DampingCoefficients no_tuner = base;
  no_tuner.tuner.setZero();

  Vec6 nu;
  nu << 1.2, 0.3, -0.25, 0.2, 0.1, -0.3;
  const Vec6 lin = dampingLoad(linear_only, nu);
  const Vec6 quad_part = dampingLoad(base, nu) - lin;
  EXPECT_LT((dampingLoad(doubled, nu) - lin - 2.0 * quad_part).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((dampingLoad(no_tuner, nu) - lin).cwiseAbs().maxCoeff(), 1e-12);
}

// ---------------------------------------------------------------- added-mass Coriolis

// Gavia-like magnitudes (kg, kg m^2); K' deliberately non-zero to exercise every entry.
Vec6 testAddedMass() {
  Vec6 m_a;
  m_a << 1.047, 60.97, 58.0, 0.3, 15.2, 14.0;
  return m_a;
}

// C_A(nu) is skew-symmetric for every nu_r: max |C + C^T| < 1e-12.
TEST(AddedMassCoriolis, SkewSymmetricForRandomVelocities) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const Mat6 c_a = addedMassCoriolisMatrix(testAddedMass(), randomVec6(rng, 2.0));
    EXPECT_LT((c_a + c_a.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// Passivity: nu^T C_A(nu) nu = 0, the Coriolis terms do no work (|.| < 1e-10 W for loads of
// O(100) N at O(1) m/s). The load function must also be -C_A nu (tolerance 1e-12).
TEST(AddedMassCoriolis, DoesNoWorkAndLoadIsMinusCNu) {
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 200; ++trial) {
    const Vec6 nu = randomVec6(rng, 2.0);
    const Mat6 c_a = addedMassCoriolisMatrix(testAddedMass(), nu);
    EXPECT_NEAR(nu.dot(c_a * nu), 0.0, 1e-10);
    const Vec6 load = addedMassCoriolisLoad(testAddedMass(), nu);
    EXPECT_LT((load + c_a * nu).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(nu.dot(load), 0.0, 1e-10);
  }
}

TEST(AddedMassCoriolis, ZeroVelocityGivesZeroLoad) {
  EXPECT_EQ(addedMassCoriolisLoad(testAddedMass(), Vec6::Zero()), Vec6::Zero());
  EXPECT_EQ(addedMassCoriolisMatrix(testAddedMass(), Vec6::Zero()), Mat6::Zero());
}

// Entry by entry against Fossen (2011) eq. 6.51 for a diagonal M_A, written with the
// derivative convention X_udot = -X', Y_vdot = -Y', ... (the magnitudes are X', Y', ...):
//   [ 0        0        0        0        -Zwd w    Yvd v  ]
//   [ 0        0        0        Zwd w    0        -Xud u  ]
//   [ 0        0        0       -Yvd v    Xud u    0       ]
//   [ 0       -Zwd w    Yvd v    0       -Nrd r    Mqd q  ]
//   [ Zwd w    0       -Xud u    Nrd r    0       -Kpd p  ]
//   [-Yvd v    Xud u    0       -Mqd q    Kpd p    0      ]
// Tolerance 1e-12.
TEST(AddedMassCoriolis, MatchesFossenMatrix) {
  const Vec6 m_a = testAddedMass();
  const double xud = -m_a[0], yvd = -m_a[1], zwd = -m_a[2], kpd = -m_a[3], mqd = -m_a[4], nrd = -m_a[5];
  Vec6 nu;
  nu << 1.3, -0.4, 0.25, 0.15, -0.2, 0.35;
  const double u = nu[0], v = nu[1], w = nu[2], p = nu[3], q = nu[4], r = nu[5];
  Mat6 expected;
  expected << 0, 0, 0, 0, -zwd * w, yvd * v,
              0, 0, 0, zwd * w, 0, -xud * u,
              0, 0, 0, -yvd * v, xud * u, 0,
              0, -zwd * w, yvd * v, 0, -nrd * r, mqd * q,
              zwd * w, 0, -xud * u, nrd * r, 0, -kpd * p,
              -yvd * v, xud * u, 0, -mqd * q, kpd * p, 0;
  EXPECT_LT((addedMassCoriolisMatrix(m_a, nu) - expected).cwiseAbs().maxCoeff(), 1e-12);
}

// Munk moment by hand. Kirchhoff: the fluid impulse is p = M_A v = (X' u, Y' v, Z' w); on the
// body the fluid exerts force -omega x p and moment -v x p - omega x (M_A,ang omega).
// Pure surge and sway, v = (u, v, 0), omega = 0:
//   -v x p = -(u * Y' v - v * X' u) e_z  =>  N = -(Y' - X') u v,  X = Y = Z = K = M = 0.
// With X' = 1.047 kg, Y' = 60.97 kg, u = 1.5 m/s, v = 0.2 m/s:
//   N = -(60.97 - 1.047) * 1.5 * 0.2 = -59.923 * 0.3 = -17.9769 N m.
// Negative yaw for positive sideslip turns the nose away from the relative flow: the Munk moment
// is destabilizing, as for any slender body (Y' > X'). Tolerance 1e-12 N m.
TEST(AddedMassCoriolis, MunkMomentSurgeSwayByHand) {
  Vec6 nu = Vec6::Zero();
  nu[kSurge] = 1.5;
  nu[kSway] = 0.2;
  const Vec6 load = addedMassCoriolisLoad(testAddedMass(), nu);
  EXPECT_NEAR(load[kYaw], -17.9769, 1e-12);
  for (int i : {0, 1, 2, 3, 4}) EXPECT_NEAR(load[i], 0.0, 1e-12) << "DOF " << i;
}

// Same in the vertical plane, v = (u, 0, w): -v x p = -(w * X' u - u * Z' w) e_y, so
// M = (Z' - X') u w = (58.0 - 1.047) * 1.5 * 0.2 = 56.953 * 0.3 = 17.0859 N m: for w > 0 (body
// sinking while moving forward) the nose pitches up, again away from the flow. Tolerance 1e-12.
TEST(AddedMassCoriolis, MunkMomentSurgeHeaveByHand) {
  Vec6 nu = Vec6::Zero();
  nu[kSurge] = 1.5;
  nu[kHeave] = 0.2;
  const Vec6 load = addedMassCoriolisLoad(testAddedMass(), nu);
  EXPECT_NEAR(load[kPitch], 17.0859, 1e-12);
  for (int i : {0, 1, 2, 3, 5}) EXPECT_NEAR(load[i], 0.0, 1e-12) << "DOF " << i;
}

// Force counterpart, surge with yaw rate, v = (u,0,0), omega = (0,0,r):
//   -omega x p = -(r e_z) x (X' u e_x) = -X' u r e_y  =>  Y = -X' u r = -1.047 * 1.5 * 0.3 = -0.47115 N.
// Tolerance 1e-12 N.
TEST(AddedMassCoriolis, SwayForceFromSurgeAndYawRateByHand) {
  Vec6 nu = Vec6::Zero();
  nu[kSurge] = 1.5;
  nu[kYaw] = 0.3;
  const Vec6 load = addedMassCoriolisLoad(testAddedMass(), nu);
  EXPECT_NEAR(load[kSway], -0.47115, 1e-12);
  for (int i : {0, 2, 3, 4, 5}) EXPECT_NEAR(load[i], 0.0, 1e-12) << "DOF " << i;
}

// ---------------------------------------------------------------- submerged part

constexpr double kLength = 2.3, kDiameter = 0.2;  // the Gavia hull [m]

Mat3 attitude(double roll_rad, double pitch_rad, double yaw_rad) {
  return (Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch_rad, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll_rad, Vec3::UnitX())).toRotationMatrix();
}

// Level hull: its vertical half-extent is D/2. Dry at or above -D/2 (exact), wet at or below
// D/2, half wet with the CG at the surface; the wet half's centroid is 3/8 of D/2 below the
// centre (a half ball's, scaled). Tolerance 1e-15.
TEST(SubmergedPart, LevelHullLimitsAndHalf) {
  const Mat3 level = Mat3::Identity();
  EXPECT_EQ(submergedPart(level, -0.1, kLength, kDiameter).fraction, 0.0);
  EXPECT_EQ(submergedPart(level, -5.0, kLength, kDiameter).fraction, 0.0);
  EXPECT_EQ(submergedPart(level, 0.1, kLength, kDiameter).fraction, 1.0);
  EXPECT_EQ(submergedPart(level, 0.1, kLength, kDiameter).centroid_body_m, Vec3::Zero());
  const SubmergedPart half = submergedPart(level, 0.0, kLength, kDiameter);
  EXPECT_NEAR(half.fraction, 0.5, 1e-15);
  EXPECT_LT((half.centroid_body_m - Vec3(0.0, 0.0, 3.0 / 8.0 * 0.1)).norm(), 1e-15);
}

// Pitched 30 deg with the CG 0.3 m deep: the vertical half-extent is
// sqrt((L/2)^2 sin^2 30 + (D/2)^2 cos^2 30) = 0.581485 m, so the dry cap of the unit ball is
// t = 1 - 0.3 / 0.581485 = 0.484080 high and the wet fraction 1 - t^2 (3 - t) / 4 = 0.852609
// (hand value; a Monte Carlo of the pitched ellipsoid gave 0.853). A level hull at that depth
// is all wet. Tolerance 1e-6.
TEST(SubmergedPart, PitchedHullNearTheSurfaceHasItsBowOut) {
  EXPECT_NEAR(submergedPart(attitude(0.0, kPi / 6.0, 0.3), 0.3, kLength, kDiameter).fraction, 0.852609, 1e-6);
  EXPECT_EQ(submergedPart(Mat3::Identity(), 0.3, kLength, kDiameter).fraction, 1.0);
}

// Against counting: the midpoints of a 160^3 grid over the hull's bounding box that fall inside
// the ellipsoid, wet when below the surface; fraction and centroid of the wet ones, for several
// attitudes and depths. The grid's error is of the order of one cell over the hull size:
// tolerance 3e-3 on the fraction, 3e-3 of L/2 on the centroid.
TEST(SubmergedPart, MatchesACountOfTheWetVolume) {
  const int n = 160;
  const Vec3 semi(0.5 * kLength, 0.5 * kDiameter, 0.5 * kDiameter);
  for (const auto& [roll, pitch, yaw, depth] :
       std::vector<std::array<double, 4>>{{0.0, 0.0, 0.0, 0.05},   {0.4, 0.0, 1.0, -0.03},
                                          {0.0, 0.2, 0.0, 0.1},    {0.3, -0.5, 2.0, 0.2},
                                          {1.2, 0.8, -1.0, -0.25}, {0.0, 1.5, 0.0, 0.9}}) {
    SCOPED_TRACE(::testing::Message() << roll << " " << pitch << " " << yaw << " " << depth);
    const Mat3 R = attitude(roll, pitch, yaw);
    long inside = 0, wet = 0;
    Vec3 sum = Vec3::Zero();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          const Vec3 unit(-1.0 + (2.0 * i + 1.0) / n, -1.0 + (2.0 * j + 1.0) / n, -1.0 + (2.0 * k + 1.0) / n);
          if (unit.squaredNorm() > 1.0) continue;
          ++inside;
          const Vec3 x = semi.cwiseProduct(unit);
          if (depth + (R * x).z() > 0.0) {
            ++wet;
            sum += x;
          }
        }
    const SubmergedPart part = submergedPart(R, depth, kLength, kDiameter);
    const double counted = static_cast<double>(wet) / inside;
    EXPECT_NEAR(part.fraction, counted, 3e-3);
    if (wet > 0) {
      EXPECT_LT((part.centroid_body_m - sum / wet).norm(), 3e-3 * semi.x());
    }
  }
}

// A hull that just dips into the water (its bottom 5e-10 m under the surface): a wet share of the
// order of (5e-9)^2 and a finite centroid at the bottom, so the buoyancy load stays finite (the
// form 1 - dry rounded that share to 0 and divided by it).
TEST(SubmergedPart, JustDippingInIsFinite) {
  const SubmergedPart part = submergedPart(Mat3::Identity(), -(0.1 - 5e-10), kLength, kDiameter);
  EXPECT_GT(part.fraction, 0.0);
  EXPECT_LT(part.fraction, 1e-15);
  EXPECT_TRUE(part.centroid_body_m.allFinite());
  EXPECT_NEAR(part.centroid_body_m.z(), 0.1, 1e-8);  // at the bottom of the hull
  const Vec6 load = buoyancyLoad(Mat3::Identity(), Vec3(0.0, 0.0, -0.02) + part.centroid_body_m, 620.0,
                                 part.fraction);
  EXPECT_TRUE(load.allFinite());
}

// The ellipsoid is symmetric about its centre: the wet part at depth d and at -d make the whole
// hull, for any attitude; the fraction never decreases with depth. Tolerance 1e-12.
TEST(SubmergedPart, MonotonicAndSymmetric) {
  const Mat3 R = attitude(0.3, 0.4, 1.0);
  double previous = 0.0;
  for (int i = 0; i <= 400; ++i) {
    const double depth_m = -0.6 + 1.2 * i / 400.0;
    const double f = submergedPart(R, depth_m, kLength, kDiameter).fraction;
    EXPECT_GE(f, previous) << depth_m;
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 1.0);
    EXPECT_NEAR(f + submergedPart(R, -depth_m, kLength, kDiameter).fraction, 1.0, 1e-12) << depth_m;
    previous = f;
  }
}

// ---------------------------------------------------------------- buoyancy

// Upright hull: buoyancy straight up (-z body = -z NED), moment zero when CB is right above CG.
// Tolerance 1e-12 (N, N m).
TEST(BuoyancyLoad, UprightHullPureUpwardForce) {
  const double buoyancy_n = 620.0, fraction = 0.7, bg_m = 0.02;
  const Vec6 load = buoyancyLoad(Mat3::Identity(), Vec3(0.0, 0.0, -bg_m), buoyancy_n, fraction);
  Vec6 expected = Vec6::Zero();
  expected[kHeave] = -buoyancy_n * fraction;
  EXPECT_LT((load - expected).cwiseAbs().maxCoeff(), 1e-12);
}

// Rolled by phi (starboard down for phi > 0) with CB a distance BG above CG, r_cb = (0,0,-BG):
// the buoyant force in the body is B (0, -sin phi, -cos phi) and its moment about CG is
//   K = r_cb x F |_x = -(-BG)(-B sin phi) = -B BG sin phi,
// which opposes the roll (righting moment). Same structure in pitch: M = -B BG sin theta.
// Tolerance 1e-12 N m.
TEST(BuoyancyLoad, RestoringRollAndPitchMoments) {
  const double buoyancy_n = 620.0, bg_m = 0.02;
  const Vec3 r_cb(0.0, 0.0, -bg_m);
  for (double angle_rad : {-1.0, -0.3, 0.05, 0.4, 1.2}) {
    SCOPED_TRACE(angle_rad);
    const Mat3 roll = Eigen::AngleAxisd(angle_rad, Vec3::UnitX()).toRotationMatrix();
    const Vec6 load_roll = buoyancyLoad(roll, r_cb, buoyancy_n, 1.0);
    EXPECT_NEAR(load_roll[kRoll], -buoyancy_n * bg_m * std::sin(angle_rad), 1e-12);
    EXPECT_LT(load_roll[kRoll] * angle_rad, 0.0);  // opposes the roll
    EXPECT_NEAR(load_roll[kPitch], 0.0, 1e-12);
    EXPECT_NEAR(load_roll[kYaw], 0.0, 1e-12);

    const Mat3 pitch = Eigen::AngleAxisd(angle_rad, Vec3::UnitY()).toRotationMatrix();
    const Vec6 load_pitch = buoyancyLoad(pitch, r_cb, buoyancy_n, 1.0);
    EXPECT_NEAR(load_pitch[kPitch], -buoyancy_n * bg_m * std::sin(angle_rad), 1e-12);
    EXPECT_NEAR(load_pitch[kRoll], 0.0, 1e-12);
  }
}

// Whatever the attitude, the buoyant force is f B straight up in NED (R F_body = (0,0,-f B)) and
// the moment is r_cb x F_body. Tolerance 1e-12.
TEST(BuoyancyLoad, ForceIsVerticalInNedForAnyAttitude) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  const Vec3 r_cb(0.05, -0.01, -0.02);
  for (int trial = 0; trial < 50; ++trial) {
    const Mat3 r_ned_body = (Eigen::AngleAxisd(angle(rng), Vec3::UnitZ()) *
                             Eigen::AngleAxisd(angle(rng), Vec3::UnitY()) *
                             Eigen::AngleAxisd(angle(rng), Vec3::UnitX())).toRotationMatrix();
    const Vec6 load = buoyancyLoad(r_ned_body, r_cb, 600.0, 0.4);
    EXPECT_LT((r_ned_body * load.head<3>() - Vec3(0.0, 0.0, -240.0)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((load.tail<3>() - r_cb.cross(load.head<3>())).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// CB forward of CG on an upright hull: the bow is lifted, a nose-up (positive, FRD) pitch moment
// M = x_cb * B = 0.03 * 600 = 18 N m. Tolerance 1e-12.
TEST(BuoyancyLoad, ForwardCentreOfBuoyancyPitchesNoseUp) {
  const Vec6 load = buoyancyLoad(Mat3::Identity(), Vec3(0.03, 0.0, 0.0), 600.0, 1.0);
  EXPECT_NEAR(load[kPitch], 18.0, 1e-12);
}

}  // namespace
}  // namespace auvsim
