// Physical constants and DOF indices shared by the whole plant. Defined once here.
#pragma once

#include <Eigen/Dense>

namespace auvsim {

// 6-DOF vectors follow SNAME / Fossen order: [surge, sway, heave, roll, pitch, yaw], i.e.
// nu = [u v w p q r] in the body frame (FRD), tau = [X Y Z K M N].
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

enum Dof : int { kSurge = 0, kSway = 1, kHeave = 2, kRoll = 3, kPitch = 4, kYaw = 5 };

constexpr double kPi = 3.14159265358979323846;

// Skew-symmetric cross-product matrix: skew(a) * b == a.cross(b).
inline Mat3 skew(const Vec3& a) {
  Mat3 s;
  s << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return s;
}

}  // namespace auvsim
