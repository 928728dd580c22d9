// Unit tests of the added-mass coefficients (core/added_mass.hpp) against the independent test
// vectors of docs/physics.md (Added mass) and the classical limits of potential-flow theory.
#include "core/added_mass.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace auvsim {
namespace {

constexpr double kRhoSea = 1000.0;  // kg/m^3, the density of the docs/physics.md reference values

// docs/physics.md prints 4 significant digits: accept 0.1 % of the printed value.
void expectWithinPrinted(double actual, double printed) {
  EXPECT_NEAR(actual, printed, 1e-3 * std::abs(printed));
}

struct Vector {
  const char* vehicle;
  double length_m, diameter_m, mass_kg;
  double ellipse_x, ellipse_y, ellipse_n;  // X_udot' [kg], Y_vdot' = Z_wdot' [kg], N_rdot' = M_qdot' [kg m^2]
  double strip_x, strip_y, strip_n;
};

// docs/physics.md, Added mass, reference-values table (magnitudes, rho = 1000 kg/m^3).
const Vector kVectors[] = {
    {"Gavia as tested", 2.3, 0.2, 63.0, 1.047, 60.97, 15.20, 6.30, 72.26, 31.85},
    {"Gavia base vehicle", 1.8, 0.2, 49.0, 1.195, 46.72, 6.945, 4.90, 56.55, 15.27},
    {"Case-study vehicle", 3.5, 0.2, 95.0, 0.804, 93.42, 55.50, 9.50, 109.96, 112.25},
};

TEST(AddedMassEllipse, MatchesPhysicsMdTestVectors) {
  for (const Vector& v : kVectors) {
    SCOPED_TRACE(v.vehicle);
    const Vec6 m_a = addedMassEllipse(v.length_m, v.diameter_m, v.mass_kg);
    expectWithinPrinted(m_a[kSurge], v.ellipse_x);
    expectWithinPrinted(m_a[kSway], v.ellipse_y);
    expectWithinPrinted(m_a[kHeave], v.ellipse_y);
    expectWithinPrinted(m_a[kYaw], v.ellipse_n);
    expectWithinPrinted(m_a[kPitch], v.ellipse_n);
  }
}

TEST(AddedMassStrip, MatchesPhysicsMdTestVectors) {
  for (const Vector& v : kVectors) {
    SCOPED_TRACE(v.vehicle);
    const Vec6 m_a = addedMassStrip(v.length_m, v.diameter_m, v.mass_kg, kRhoSea);
    expectWithinPrinted(m_a[kSurge], v.strip_x);
    expectWithinPrinted(m_a[kSway], v.strip_y);
    expectWithinPrinted(m_a[kHeave], v.strip_y);
    expectWithinPrinted(m_a[kYaw], v.strip_n);
    expectWithinPrinted(m_a[kPitch], v.strip_n);
  }
}

// A body of revolution: sway = heave, pitch = yaw, and no fluid is entrained by rolling about
// the axis (K_pdot' = 0). All magnitudes are non-negative. Exact (tolerance 0).
TEST(AddedMass, AxisymmetricStructureAndSigns) {
  for (const Vec6& m_a : {addedMassEllipse(2.3, 0.2, 63.0), addedMassStrip(2.3, 0.2, 63.0, kRhoSea)}) {
    EXPECT_EQ(m_a[kSway], m_a[kHeave]);
    EXPECT_EQ(m_a[kPitch], m_a[kYaw]);
    EXPECT_EQ(m_a[kRoll], 0.0);
    for (int i = 0; i < 6; ++i) EXPECT_GE(m_a[i], 0.0) << "DOF " << i;
  }
}

// Sphere limit (L -> D): a sphere's added mass is half the mass of fluid displaced, in every
// translational direction (alpha0 = beta0 = 2/3), and it has no rotational added inertia.
// With m standing for the displaced mass, X' = Y' = m/2 to 1e-6 relative; N' ~ 0 (< 1e-9 m a^2).
TEST(AddedMassEllipse, SphereLimitIsHalfTheMass) {
  const double mass_kg = 10.0;
  const double diameter_m = 0.3;
  const Vec6 m_a = addedMassEllipse(diameter_m * (1.0 + 1e-9), diameter_m, mass_kg);
  EXPECT_NEAR(m_a[kSurge], 0.5 * mass_kg, 1e-6 * mass_kg);
  EXPECT_NEAR(m_a[kSway], 0.5 * mass_kg, 1e-6 * mass_kg);
  const double a_m = 0.5 * diameter_m;
  EXPECT_NEAR(m_a[kYaw], 0.0, 1e-9 * mass_kg * a_m * a_m);
}

// Slender limit (L/D -> infinity): cross-flow added mass tends to the mass (2D cylinder result,
// beta0 -> 1) and the axial added mass vanishes (alpha0 -> 0). L/D = 1000: within 1e-4 of m, 0.
TEST(AddedMassEllipse, SlenderLimit) {
  const double mass_kg = 1.0;
  const Vec6 m_a = addedMassEllipse(100.0, 0.1, mass_kg);
  EXPECT_NEAR(m_a[kSway], mass_kg, 1e-4 * mass_kg);
  EXPECT_NEAR(m_a[kSurge], 0.0, 1e-4 * mass_kg);
}

// Lamb's identity for the spheroid, alpha0 + 2 beta0 = 2, recovered from the outputs via
// X'/m = alpha0/(2 - alpha0)  =>  alpha0 = 2 X'/(m + X')  (same for beta0). Tolerance 1e-12.
TEST(AddedMassEllipse, LambIdentity) {
  const double mass_kg = 63.0;
  for (double length_m : {0.21, 0.5, 1.0, 2.3, 3.5, 10.0}) {
    SCOPED_TRACE(length_m);
    const Vec6 m_a = addedMassEllipse(length_m, 0.2, mass_kg);
    const double alpha0 = 2.0 * m_a[kSurge] / (mass_kg + m_a[kSurge]);
    const double beta0 = 2.0 * m_a[kSway] / (mass_kg + m_a[kSway]);
    EXPECT_NEAR(alpha0 + 2.0 * beta0, 2.0, 1e-12);
  }
}

// Strip theory integrates the 2D section added mass rho pi r^2 over the length, so the rotational
// term is the "second moment" of a uniform rod: N'/Y' = L^2 / 12. Tolerance 1e-12 relative.
TEST(AddedMassStrip, RotationalTermIsSecondMomentOfSectionMass) {
  for (double length_m : {1.0, 2.3, 3.5}) {
    const Vec6 m_a = addedMassStrip(length_m, 0.2, 63.0, kRhoSea);
    EXPECT_NEAR(m_a[kYaw] / m_a[kSway], length_m * length_m / 12.0, 1e-12 * length_m * length_m);
  }
}

TEST(AddedMassEllipse, InvalidInputsThrow) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(addedMassEllipse(0.2, 0.2, 63.0), std::invalid_argument);   // L == D: no spheroid axis
  EXPECT_THROW(addedMassEllipse(0.1, 0.2, 63.0), std::invalid_argument);   // oblate
  EXPECT_THROW(addedMassEllipse(2.3, 0.0, 63.0), std::invalid_argument);
  EXPECT_THROW(addedMassEllipse(2.3, -0.2, 63.0), std::invalid_argument);
  EXPECT_THROW(addedMassEllipse(2.3, 0.2, 0.0), std::invalid_argument);
  EXPECT_THROW(addedMassEllipse(2.3, 0.2, -63.0), std::invalid_argument);
  EXPECT_THROW(addedMassEllipse(nan, 0.2, 63.0), std::invalid_argument);
  EXPECT_THROW(addedMassEllipse(2.3, 0.2, nan), std::invalid_argument);
}

TEST(AddedMassStrip, InvalidInputsThrow) {
  EXPECT_THROW(addedMassStrip(0.0, 0.2, 63.0, kRhoSea), std::invalid_argument);
  EXPECT_THROW(addedMassStrip(2.3, 0.0, 63.0, kRhoSea), std::invalid_argument);
  EXPECT_THROW(addedMassStrip(2.3, 0.2, -1.0, kRhoSea), std::invalid_argument);
  EXPECT_THROW(addedMassStrip(2.3, 0.2, 63.0, 0.0), std::invalid_argument);
  EXPECT_THROW(addedMassStrip(2.3, 0.2, 63.0, -kRhoSea), std::invalid_argument);
}

}  // namespace
}  // namespace auvsim
