#include "tandem/cipc/capture.h"

#include <fmt/format.h>

#include <cmath>

#include "tandem/anim/body_model.h"
#include "tandem/anim/kinematics.h"

namespace tandem::cipc {
namespace {

Error PairError(std::string where, std::string why) {
  return Error{.what = "cannot analyse the two-person capture",
               .where = std::move(where),
               .why = std::move(why)};
}

// COM per frame of one take, and its height above the take's floor.
Status ComTrajectory(const anim::Motion& motion, std::string_view name,
                     const PairCaptureOptions& options, std::vector<Vec2>& com,
                     std::vector<double>& height) {
  const std::vector<Transform> reference =
      anim::ForwardKinematics(motion.skeleton, motion.frame(0));
  auto model = anim::BuildBodyModel(motion.skeleton, reference, {.total_mass = options.total_mass});
  if (!model) {
    return PairError(std::string(name),
                     fmt::format("{}: {}", model.error().what, model.error().why));
  }
  const double floor = anim::EstimateFloorHeight(*model, motion);
  com.resize(motion.num_frames);
  height.resize(motion.num_frames);
  std::vector<Transform> joints_w(motion.num_joints());
  const auto translations = motion.translation_frames();
  const auto rotations = motion.rotation_frames();
  for (int f = 0; f < motion.num_frames; ++f) {
    anim::ForwardKinematics(motion.skeleton, translations[f], rotations[f], joints_w);
    const Vec3 c = anim::CenterOfMass(*model, joints_w);
    if (!c.allFinite()) {
      return PairError(fmt::format("{} frame {}", name, f), "the centre of mass is not finite");
    }
    com[f] = c.head<2>();
    height[f] = c.z() - floor;
  }
  return {};
}

}  // namespace

Result<PairCapture> ExtractPairCapture(const anim::Motion& a, std::string_view name_a,
                                       const anim::Motion& b, std::string_view name_b,
                                       const PairCaptureOptions& options) {
  const std::string both = fmt::format("{} and {}", name_a, name_b);
  if (std::abs(a.frame_rate - b.frame_rate) > 1e-6 * a.frame_rate) {
    return PairError(both, fmt::format("the takes' frame rates differ ({:.6g} Hz and {:.6g} Hz); "
                                       "both partners must come from one capture",
                                       a.frame_rate, b.frame_rate));
  }
  if (a.num_frames != b.num_frames) {
    return PairError(both, fmt::format("the takes' lengths differ ({} and {} frames); both "
                                       "partners must come from one capture",
                                       a.num_frames, b.num_frames));
  }
  if (a.num_frames < 2) {
    return PairError(
        both, fmt::format("the takes have {} frame(s), at least 2 are needed", a.num_frames));
  }
  if (!(options.total_mass > 0)) {
    return PairError("total_mass", fmt::format("must be > 0, is {}", options.total_mass));
  }
  PairCapture out;
  out.frame_rate = a.frame_rate;
  out.num_frames = a.num_frames;
  out.names = {std::string(name_a), std::string(name_b)};
  const std::array<const anim::Motion*, 2> takes{&a, &b};
  for (int c = 0; c < 2; ++c) {
    if (auto st = ComTrajectory(*takes[c], out.names[c], options, out.com[c], out.com_height[c]);
        !st) {
      return st.error();
    }
    double sum = 0;
    for (double h : out.com_height[c]) sum += h;
    out.mean_com_height[c] = sum / out.num_frames;
    if (!(out.mean_com_height[c] > 0.2)) {
      return PairError(out.names[c],
                       fmt::format("the centre of mass is {:.3f} m above the floor on average; a "
                                   "standing performer (Z up, metres) is needed",
                                   out.mean_com_height[c]));
    }
  }
  return out;
}

}  // namespace tandem::cipc
