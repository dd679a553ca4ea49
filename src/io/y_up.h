// Y-up file frames (BVH, glTF) to Tandem's world frame (Z up) and back: a +90 degree turn about
// X, which takes the file's +Y to +Z and its +Z to -Y. The one place io converts axes, so every
// format agrees. Module-private to io.
#pragma once

#include "tandem/core/math.h"

namespace tandem::io::yup {

inline Vec3 ToWorldPosition(const Vec3& p) { return Vec3(p.x(), -p.z(), p.y()); }
inline Vec3 ToFilePosition(const Vec3& p) { return Vec3(p.x(), p.z(), -p.y()); }

// C R_axis(angle) C^-1 for a file axis (0 = X, 1 = Y, 2 = Z): the same rotation about the world
// image of that axis, so frames convert without a quaternion product per joint.
inline Quat ToWorldAxisRotation(int file_axis, double angle) {
  switch (file_axis) {
    case 0:
      return AxisRotation(0, angle);
    case 1:
      return AxisRotation(2, angle);
    default:
      return AxisRotation(1, -angle);
  }
}

// C^-1 q C: a world rotation expressed in the file frame.
inline Quat ToFileRotation(const Quat& q_w) {
  // C^-1 maps world (x, y, z) to file (x, z, -y); apply it to the vector part
  return Quat(q_w.w(), q_w.x(), q_w.z(), -q_w.y());
}

}  // namespace tandem::io::yup
