#include "tandem/core/math.h"

#include <algorithm>
#include <cmath>

namespace tandem {

Mat4 Transform::Matrix() const {
  Mat4 m = Mat4::Identity();
  m.topLeftCorner<3, 3>() = rotation.toRotationMatrix();
  m.topRightCorner<3, 1>() = translation;
  return m;
}

Vec3 QuatToRotationVector(const Quat& q_in) {
  // q and -q are the same rotation; pick w >= 0 so the angle is in [0, pi].
  Quat q = q_in.w() < 0 ? Quat(-q_in.w(), -q_in.x(), -q_in.y(), -q_in.z()) : q_in;
  const Vec3 v = q.vec();
  const double s2 = v.squaredNorm();
  if (s2 < 1e-24) return 2.0 * v / std::max(q.w(), 1e-300);  // first-order: log q ~ v / w
  if (s2 < 0.01 * q.w() * q.w()) {
    // angle / s = 2 atan(z) / s with z = s / w < 0.1: the series to z^15 is exact to 1e-17
    // relative and spares the square root and the atan2 of the many small rotations a tracking
    // loop takes (it needs only z^2)
    const double inv_w = 1.0 / q.w();
    const double z2 = s2 * inv_w * inv_w;
    const double atan_over_z =
        1 +
        z2 * (-1.0 / 3 +
              z2 * (1.0 / 5 + z2 * (-1.0 / 7 + z2 * (1.0 / 9 + z2 * (-1.0 / 11 +
                                                                     z2 * (1.0 / 13 - z2 / 15))))));
    return v * (2.0 * atan_over_z * inv_w);
  }
  const double s = std::sqrt(s2);
  const double angle = 2.0 * std::atan2(s, q.w());
  return v * (angle / s);
}

Quat RotationVectorToQuat(const Vec3& v) {
  const double angle = v.norm();
  if (angle < 1e-12) return Quat(1.0, 0.5 * v.x(), 0.5 * v.y(), 0.5 * v.z()).normalized();
  const double half = 0.5 * angle;
  const Vec3 axis_sin = v * (std::sin(half) / angle);
  return Quat(std::cos(half), axis_sin.x(), axis_sin.y(), axis_sin.z());
}

double QuatAngularDistance(const Quat& a, const Quat& b) {
  return QuatToRotationVector(a.conjugate() * b).norm();
}

Quat AxisRotation(int axis, double angle) {
  const double h = 0.5 * angle;
  const double s = std::sin(h);
  Quat q(std::cos(h), 0.0, 0.0, 0.0);
  q.coeffs()[axis] = s;  // coeffs() is (x, y, z, w)
  return q;
}

}  // namespace tandem
