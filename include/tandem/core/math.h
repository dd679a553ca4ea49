// Math types and quaternion helpers shared by every module.
//
// World frame: right-handed, Z up, SI units. Rotations are unit quaternions (w >= 0 not assumed).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tandem {

using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

inline constexpr double kPi = 3.14159265358979323846;

// A rigid transform: x' = rotation * x + translation.
struct Transform {
  Quat rotation = Quat::Identity();
  Vec3 translation = Vec3::Zero();

  static Transform Identity() { return {}; }
  Vec3 Apply(const Vec3& p) const { return rotation * p + translation; }
  Transform operator*(const Transform& rhs) const {
    return {rotation * rhs.rotation, rotation * rhs.translation + translation};
  }
  Transform Inverse() const {
    const Quat inv = rotation.conjugate();
    return {inv, -(inv * translation)};
  }
  Mat4 Matrix() const;
};

// Rotation vector (axis * angle [rad]) of a unit quaternion, angle in [0, pi]: the logarithm
// map times two. Takes the short way round (q and -q give the same result). The result depends
// only on the ratios of q's components, so any non-zero multiple of a unit quaternion (a product
// of unit quaternions that rounding has moved off the sphere) needs no normalizing first.
Vec3 QuatToRotationVector(const Quat& q);

// Unit quaternion of a rotation vector (axis * angle [rad]): the exponential map.
Quat RotationVectorToQuat(const Vec3& v);

// Angle [rad] of the relative rotation between two unit quaternions, in [0, pi].
double QuatAngularDistance(const Quat& a, const Quat& b);

// Rotation about one coordinate axis (0 = X, 1 = Y, 2 = Z) by an angle [rad].
Quat AxisRotation(int axis, double angle);

}  // namespace tandem
