#include "tandem/anim/heading.h"

#include <cmath>

namespace tandem::anim {

double HeadingAngle(const Quat& rotation_w) {
  // twist about Z of q = (w, x, y, z) is (w, 0, 0, z) normalized: angle 2 atan2(z, w)
  const double w = rotation_w.w();
  const double z = rotation_w.z();
  if (w * w + z * z < 1e-18) return 0.0;
  double angle = 2.0 * std::atan2(z, w);
  if (angle > kPi) angle -= 2.0 * kPi;
  if (angle <= -kPi) angle += 2.0 * kPi;
  return angle;
}

Transform HeadingFrame(const Transform& root_w) {
  const double yaw = HeadingAngle(root_w.rotation);
  return Transform{Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ())),
                   Vec3(root_w.translation.x(), root_w.translation.y(), 0.0)};
}

}  // namespace tandem::anim
