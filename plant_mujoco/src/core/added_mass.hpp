// Added-mass coefficients of a torpedo hull from its geometry (Helgason 2012, sec. 2.3-2.4,
// after Fossen). All functions return MAGNITUDES, i.e. the diagonal of M_A = -diag(X_udot, ...):
// [X_udot', Y_vdot', Z_wdot' in kg, K_pdot', M_qdot', N_rdot' in kg m^2], all >= 0.
#pragma once

#include "core/units.hpp"

namespace auvsim {

// Prolate-spheroid ("ellipse") method, Fossen's formulas with semi-axes a = L/2, b = c = D/2:
//   e = sqrt(1 - (b/a)^2)
//   alpha0 = 2 (1 - e^2) / e^3 * (0.5 ln((1+e)/(1-e)) - e)
//   beta0  = 1/e^2 - (1 - e^2) / (2 e^3) * ln((1+e)/(1-e))
//   X_udot' = alpha0 / (2 - alpha0) m;   Y_vdot' = Z_wdot' = beta0 / (2 - beta0) m
//   N_rdot' = M_qdot' = 1/5 (b^2 - a^2)^2 (alpha0 - beta0) / (2 (b^2 - a^2) + (b^2 + a^2)(beta0 - alpha0)) m
//   K_pdot' = 0 (a body of revolution entrains no fluid rolling about its axis).
// The thesis (eq. 2.36) prints e = 1 - b^2/a^2 and (alpha0^2 - beta0^2); both are transcription
// slips of Fossen's formulas used here. `mass_kg` is the vehicle mass, as in the thesis (Fossen
// uses the displaced fluid mass; for a neutrally buoyant hull they agree).
// Requires length_m > diameter_m > 0 and mass_kg > 0; throws std::invalid_argument otherwise.
Vec6 addedMassEllipse(double length_m, double diameter_m, double mass_kg);

// Two-dimensional strip method (thesis eqs. 2.28, 2.32, 2.37), r = D/2:
//   X_udot' = 0.1 m;  Y_vdot' = Z_wdot' = pi rho r^2 L;  N_rdot' = M_qdot' = 1/12 rho pi r^2 L^3;
//   K_pdot' = 0 (circular sections).
// Throws std::invalid_argument on non-positive arguments.
Vec6 addedMassStrip(double length_m, double diameter_m, double mass_kg, double rho_kg_m3);

}  // namespace auvsim
