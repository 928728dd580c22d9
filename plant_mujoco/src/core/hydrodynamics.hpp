// Hydrodynamic loads in the body frame (FRD, origin at CG), pure functions of the state.
// Equation of motion (Fossen 2011 sec. 10.3, thesis eq. 2.1 with a uniform constant current):
//   M_RB nu' + M_A nu_r' + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau
// with nu_r = nu - nu_current: the added mass acts on the acceleration relative to the water, so
// a hull that moves with the current feels no force from it (nu_r' = nu' + omega x v_c). These functions return the loads as they appear on the
// right-hand side (forces ON the body), so e.g. dampingLoad() returns -D(nu_r) nu_r.
#pragma once

#include "core/units.hpp"

namespace auvsim {

struct DampingCoefficients {
  // Magnitudes per DOF [surge, sway, heave, roll, pitch, yaw].
  Vec6 linear = Vec6::Zero();     // X_u, Y_v, Z_w [kg/s]; K_p, M_q, N_r [kg m^2/s]
  Vec6 quadratic = Vec6::Zero();  // X_u|u|, Y_v|v|, Z_w|w| [kg/m]; K_p|p|, M_q|q|, N_r|r| [kg m^2]
  Vec6 tuner = Vec6::Ones();      // thesis sec. 3.4.4 "quadratic tuner" multiplier [-]
};

// Quadratic drag magnitude for one DOF from a drag coefficient (thesis eq. 2.29, sec. 2.3.4),
// hull as a cylinder of length L and diameter D, r = D/2:
//   surge:        0.5 rho (pi r^2) C_D            [kg/m]   (frontal area)
//   sway, heave:  0.5 rho (L D) C_D               [kg/m]   (lateral area)
//   pitch, yaw:   rho C_D D L^4 / 128             [kg m^2] (two half-cylinders in cross-flow, each
//                 with area L D / 2 and its force at L/4 from the CG: 2 * 0.5 rho C_D (L D/2) (L/4)^3)
//   roll:         0 (no cross-flow area)
double quadraticDragFromCd(Dof dof, double drag_coefficient, double length_m, double diameter_m,
                           double rho_kg_m3);

// -D(nu_r) nu_r with D = diag(linear) + diag(tuner .* quadratic .* |nu_r|) (thesis eq. 2.22):
// per DOF  -(linear_i + tuner_i quadratic_i |nu_r,i|) nu_r,i.  Always opposes the motion.
Vec6 dampingLoad(const DampingCoefficients& c, const Vec6& nu_r);

// Added-mass Coriolis-centripetal matrix C_A(nu_r) for a diagonal M_A (Fossen 2011 eq. 6.43,
// thesis eqs. 2.6-2.7). With a1 = M_A,lin nu_r,lin and a2 = M_A,ang nu_r,ang:
//   C_A = [ 0         -skew(a1) ;
//          -skew(a1)  -skew(a2) ]
// It is skew-symmetric for every nu_r, so nu_r^T C_A nu_r = 0 (it does no work).
// `added_mass` holds the diagonal magnitudes (see added_mass.hpp).
Mat6 addedMassCoriolisMatrix(const Vec6& added_mass, const Vec6& nu_r);

// -C_A(nu_r) nu_r: the Munk moment and its force counterpart, as a load on the body.
Vec6 addedMassCoriolisLoad(const Vec6& added_mass, const Vec6& nu_r);

// The part of the hull below the surface. The hull is the ellipsoid of length L (body x) and
// diameter D centred on the CG; `R_ned_body` its attitude, `centre_depth_m` the CG's depth
// (positive down, 0 at the surface). In the unit ball y = S^-1 x (S = diag(L/2, D/2, D/2)) the
// surface is a plane at distance s = centre_depth_m / h_z from the centre, h_z = |S R^T e_down|
// the hull's vertical half-extent, so the wet part is a spherical cap of height w = 1 + s:
//   fraction = w^2 (3 - w) / 4                                      (0 for s <= -1, 1 for s >= 1)
// and its centroid lies 3 (2 - w)^2 / (4 (3 - w)) below the centre; mapped back through S (an
// affine map keeps centroids) that is the shift of the centre of buoyancy. Exact for any depth
// and attitude.
// The waterplane (the hull's section by the surface plane) is the unit ball's disc at distance s
// mapped through S: area pi (L/2)(D/2)(D/2) / h_z (1 - s^2), 0 when the hull is all wet or all dry
// (pi L D / 4 (1 - s^2) for a level hull).
struct SubmergedPart {
  double fraction = 1.0;                    // of the hull volume below the surface [0, 1]
  Vec3 centroid_body_m = Vec3::Zero();      // of that volume, from the hull centre, body frame [m]
  double waterplane_area_m2 = 0.0;          // of the section at the surface [m^2]
};

// Surface (radiation-like) heave damping of a hull that pierces the surface, as a coefficient
// b [kg/s] of the force -b w_r along the vertical: the fraction `damping_ratio` (zeta) of the
// critical damping of the hull's heave mode at its waterline, b = 2 zeta sqrt(rho g A_wp m_heave),
// with the waterplane stiffness rho g A_wp [N/m] and m_heave = m + Z_w' [kg]. It stands for the
// energy a hull bobbing at the surface radiates as waves, which the deep-water model lacks; it is
// 0 with no waterplane (all wet or all dry), so it never acts on a submerged hull.
double surfaceHeaveDampingCoefficient(double damping_ratio, double rho_kg_m3, double gravity_m_s2,
                                      double waterplane_area_m2, double heave_mass_kg);
SubmergedPart submergedPart(const Mat3& R_ned_body, double centre_depth_m, double length_m, double diameter_m);

// Buoyancy load on the body (force and moment about CG, body frame). The buoyant force
// fraction * buoyancy_n acts straight up (-z of NED) at the centre of buoyancy `r_cb_body_m`
// (relative to CG, body frame; near the surface the vehicle's CB plus the wet part's centroid). `R_ned_body` rotates body vectors into NED.
// Weight is not included: MuJoCo applies it at the CG.
Vec6 buoyancyLoad(const Mat3& R_ned_body, const Vec3& r_cb_body_m, double buoyancy_n,
                  double fraction);

}  // namespace auvsim
