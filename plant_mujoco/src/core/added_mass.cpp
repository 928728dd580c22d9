// Added-mass coefficients of a torpedo hull: prolate-spheroid (Fossen) and 2D strip methods
// (Helgason 2012, sec. 2.3-2.4). See added_mass.hpp for the formulas and conventions.
#include "core/added_mass.hpp"

#include <cmath>
#include <stdexcept>

namespace auvsim {
namespace {

// S(e) = (atanh(e) - e) / e^3, the common factor of Lamb's alpha0 and beta0.
// Below e = 0.5 the direct form loses digits to cancellation (nearly spherical hull), so the
// series S = sum_{k>=1} e^(2k-2) / (2k+1) = 1/3 + e^2/5 + e^4/7 + ... is used instead.
// `atanh_e` is passed in because it is computed accurately from b/a by the caller.
double lambFactor(double e, double atanh_e) {
  if (e >= 0.5) return (atanh_e - e) / (e * e * e);
  const double e2 = e * e;
  double sum = 0.0;
  double power = 1.0;  // e^(2k-2)
  for (int k = 1; k < 60; ++k) {
    const double term = power / (2.0 * k + 1.0);
    sum += term;
    if (term < 1e-18 * sum) break;
    power *= e2;
  }
  return sum;
}

}  // namespace

Vec6 addedMassEllipse(double length_m, double diameter_m, double mass_kg) {
  // Written as negated comparisons so that NaN arguments are rejected too.
  if (!(diameter_m > 0.0) || !(length_m > diameter_m) || !(mass_kg > 0.0) ||
      !std::isfinite(length_m) || !std::isfinite(mass_kg)) {
    throw std::invalid_argument(
        "addedMassEllipse: requires length_m > diameter_m > 0 and mass_kg > 0 (finite)");
  }
  const double a_m = 0.5 * length_m;    // semi-major axis
  const double b_m = 0.5 * diameter_m;  // semi-minor axes b = c
  const double ratio = b_m / a_m;       // b/a in (0, 1)
  const double one_minus_e2 = ratio * ratio;
  const double e = std::sqrt(1.0 - one_minus_e2);
  // atanh(e) = 0.5 ln((1+e)/(1-e)); with 1-e = (1-e^2)/(1+e) this is ln((1+e)/(b/a)), which keeps
  // full precision for slender hulls (e -> 1).
  const double atanh_e = std::log((1.0 + e) / ratio);
  const double s = lambFactor(e, atanh_e);
  // alpha0 = 2 (1-e^2)/e^3 (atanh e - e);  beta0 = 1/e^2 - (1-e^2)/e^3 atanh e = 1 - (1-e^2) S.
  const double alpha0 = 2.0 * one_minus_e2 * s;
  const double beta0 = 1.0 - one_minus_e2 * s;

  const double x_udot_kg = alpha0 / (2.0 - alpha0) * mass_kg;
  const double y_vdot_kg = beta0 / (2.0 - beta0) * mass_kg;
  const double a2 = a_m * a_m;
  const double b2 = b_m * b_m;
  const double d2 = b2 - a2;  // b^2 - a^2 < 0
  const double n_rdot_kgm2 =
      0.2 * d2 * d2 * (alpha0 - beta0) / (2.0 * d2 + (b2 + a2) * (beta0 - alpha0)) * mass_kg;

  Vec6 m_a;
  m_a << x_udot_kg, y_vdot_kg, y_vdot_kg, 0.0, n_rdot_kgm2, n_rdot_kgm2;
  return m_a;
}

Vec6 addedMassStrip(double length_m, double diameter_m, double mass_kg, double rho_kg_m3) {
  if (!(length_m > 0.0) || !(diameter_m > 0.0) || !(mass_kg > 0.0) || !(rho_kg_m3 > 0.0) ||
      !std::isfinite(length_m) || !std::isfinite(diameter_m) || !std::isfinite(mass_kg) ||
      !std::isfinite(rho_kg_m3)) {
    throw std::invalid_argument("addedMassStrip: all arguments must be positive and finite");
  }
  const double r_m = 0.5 * diameter_m;
  const double section_area_m2 = kPi * r_m * r_m;
  const double x_udot_kg = 0.1 * mass_kg;
  const double y_vdot_kg = rho_kg_m3 * section_area_m2 * length_m;  // 2D cylinder: rho pi r^2 per metre
  const double n_rdot_kgm2 = rho_kg_m3 * section_area_m2 * length_m * length_m * length_m / 12.0;

  Vec6 m_a;
  m_a << x_udot_kg, y_vdot_kg, y_vdot_kg, 0.0, n_rdot_kgm2, n_rdot_kgm2;
  return m_a;
}

}  // namespace auvsim
