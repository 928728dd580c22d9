// Hydrodynamic loads in the body frame: damping, added-mass Coriolis (Munk moment), the wet part
// of the hull and buoyancy (Helgason 2012 ch. 2, Fossen). See hydrodynamics.hpp for the contract.
#include "core/hydrodynamics.hpp"

#include <algorithm>
#include <cmath>

namespace auvsim {

double quadraticDragFromCd(Dof dof, double drag_coefficient, double length_m, double diameter_m,
                           double rho_kg_m3) {
  const double r_m = 0.5 * diameter_m;
  switch (dof) {
    case kSurge:  // frontal area pi r^2 [kg/m]
      return 0.5 * rho_kg_m3 * (kPi * r_m * r_m) * drag_coefficient;
    case kSway:
    case kHeave:  // lateral area L D [kg/m]
      return 0.5 * rho_kg_m3 * (length_m * diameter_m) * drag_coefficient;
    case kPitch:
    case kYaw: {  // 2 half-cylinders, area L D / 2 each, force at L/4: rho C_D D L^4 / 128 [kg m^2]
      const double l2 = length_m * length_m;
      return rho_kg_m3 * drag_coefficient * diameter_m * l2 * l2 / 128.0;
    }
    case kRoll:
    default:
      return 0.0;
  }
}

Vec6 dampingLoad(const DampingCoefficients& c, const Vec6& nu_r) {
  // -(linear_i + tuner_i quadratic_i |nu_i|) nu_i per DOF; N for DOFs 0-2, N m for DOFs 3-5.
  return -(c.linear.array() + c.tuner.array() * c.quadratic.array() * nu_r.array().abs()) *
         nu_r.array();
}

Mat6 addedMassCoriolisMatrix(const Vec6& added_mass, const Vec6& nu_r) {
  // a1 = M_A,lin nu_lin [kg m/s] (fluid linear momentum), a2 = M_A,ang nu_ang [kg m^2/s].
  const Vec3 a1 = added_mass.head<3>().cwiseProduct(nu_r.head<3>());
  const Vec3 a2 = added_mass.tail<3>().cwiseProduct(nu_r.tail<3>());
  Mat6 c_a = Mat6::Zero();
  c_a.block<3, 3>(0, 3) = -skew(a1);
  c_a.block<3, 3>(3, 0) = -skew(a1);
  c_a.block<3, 3>(3, 3) = -skew(a2);
  return c_a;
}

Vec6 addedMassCoriolisLoad(const Vec6& added_mass, const Vec6& nu_r) {
  // -C_A nu_r = [a1 x omega ; a1 x v + a2 x omega] (Kirchhoff form), computed directly.
  const Vec3 v = nu_r.head<3>();
  const Vec3 omega = nu_r.tail<3>();
  const Vec3 a1 = added_mass.head<3>().cwiseProduct(v);
  const Vec3 a2 = added_mass.tail<3>().cwiseProduct(omega);
  Vec6 load;
  load.head<3>() = a1.cross(omega);
  load.tail<3>() = a1.cross(v) + a2.cross(omega);
  return load;
}

SubmergedPart submergedPart(const Mat3& R_ned_body, double centre_depth_m, double length_m, double diameter_m) {
  const Vec3 semi_axes_m(0.5 * length_m, 0.5 * diameter_m, 0.5 * diameter_m);
  // Down (NED z) in the unit ball's coordinates: g = S R^T e_down, |g| the vertical half-extent.
  const Vec3 g = semi_axes_m.cwiseProduct(R_ned_body.row(2).transpose());
  const double half_extent_m = g.norm();
  SubmergedPart part;
  if (!(half_extent_m > 0.0)) {  // degenerate hull: a point, wet below the surface
    part.fraction = centre_depth_m > 0.0 ? 1.0 : (centre_depth_m < 0.0 ? 0.0 : 0.5);
    return part;
  }
  const double s = centre_depth_m / half_extent_m;  // surface plane at -s along the unit down m
  if (s >= 1.0) return part;                        // the top is at or below the surface: all wet
  if (s <= -1.0) {
    part.fraction = 0.0;
    return part;
  }
  // The wet part is the cap below the plane, of height w = 1 + s in (0, 2): its share of the
  // volume and its centroid's distance below the centre follow without dividing by anything
  // that can vanish (a hull that just dips into the water has a tiny wet share, not 0 / 0).
  const double w = 1.0 + s;
  part.fraction = w * w * (3.0 - w) / 4.0;
  const double wet_centroid = 3.0 * (2.0 - w) * (2.0 - w) / (4.0 * (3.0 - w));
  part.centroid_body_m = semi_axes_m.cwiseProduct(g / half_extent_m) * wet_centroid;
  part.waterplane_area_m2 = kPi * semi_axes_m.prod() / half_extent_m * (1.0 - s * s);
  return part;
}

double surfaceHeaveDampingCoefficient(double damping_ratio, double rho_kg_m3, double gravity_m_s2,
                                      double waterplane_area_m2, double heave_mass_kg) {
  if (!(waterplane_area_m2 > 0.0) || !(damping_ratio > 0.0)) return 0.0;
  return 2.0 * damping_ratio * std::sqrt(rho_kg_m3 * gravity_m_s2 * waterplane_area_m2 * heave_mass_kg);
}

Vec6 buoyancyLoad(const Mat3& R_ned_body, const Vec3& r_cb_body_m, double buoyancy_n,
                  double fraction) {
  const Vec3 force_ned_n(0.0, 0.0, -fraction * buoyancy_n);  // up is -z in NED
  const Vec3 force_body_n = R_ned_body.transpose() * force_ned_n;
  Vec6 load;
  load.head<3>() = force_body_n;
  load.tail<3>() = r_cb_body_m.cross(force_body_n);  // moment about CG [N m]
  return load;
}

}  // namespace auvsim
