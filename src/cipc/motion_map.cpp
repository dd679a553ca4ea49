#include "tandem/cipc/motion_map.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "tandem/anim/kinematics.h"

namespace tandem::cipc {
namespace {

Quat Yaw(double angle) { return Quat(Eigen::AngleAxisd(angle, Vec3::UnitZ())); }

Vec2 Rotate(double angle, const Vec2& p) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * p.x() - s * p.y(), s * p.x() + c * p.y()};
}

double Smoothstep(double w) {
  w = std::clamp(w, 0.0, 1.0);
  return w * w * (3 - 2 * w);
}

Error MapError(std::string where, std::string why) {
  return Error{.what = "cannot map the motion", .where = std::move(where), .why = std::move(why)};
}

}  // namespace

Vec2 GroundMap::Apply(const Vec2& p) const { return Rotate(angle, p) + translation; }

GroundMap GroundMap::Between(const GroundFrame& from, const GroundFrame& to) {
  GroundMap m;
  m.angle = std::remainder(to.heading - from.heading, 2 * kPi);
  m.translation = to.origin - Rotate(m.angle, from.origin);
  return m;
}

std::array<PendulumFrames, 2> MakePendulumFrames(const CipcModel& model, const CipcState& state) {
  std::array<PendulumFrames, 2> out;
  const std::array<Vec2, 2> com{state.pendulums[0].Com(model.pendulums[0]),
                                state.pendulums[1].Com(model.pendulums[1])};
  for (int c = 0; c < 2; ++c) {
    const LocalFrame f = MakeLocalFrame(com[c], com[1 - c]);
    const double heading = std::atan2(f.forward.y(), f.forward.x());
    out[c].com = {.origin = com[c], .heading = heading};
    out[c].cart = {.origin = state.pendulums[c].Cart(), .heading = heading};
  }
  return out;
}

Result<CapturedCharacter> PrepareCharacter(anim::Motion motion, std::string_view name,
                                           const MappingOptions& options) {
  if (!(options.total_mass > 0)) {
    return MapError("total_mass", fmt::format("must be > 0, is {}", options.total_mass));
  }
  if (!options.contacts.Validate()) {
    return MapError("contacts", "contact thresholds must be >= 0 and ordered (on <= off)");
  }
  if (!options.ik.Validate()) return MapError("ik", "IK options out of range");
  if (!(options.min_swing_blend >= 0) || !std::isfinite(options.min_swing_blend)) {
    return MapError("min_swing_blend",
                    fmt::format("must be >= 0 s, is {}", options.min_swing_blend));
  }
  if (motion.num_frames < 2) {
    return MapError(
        std::string(name),
        fmt::format("the take has {} frame(s), at least 2 are needed", motion.num_frames));
  }
  CapturedCharacter c;
  c.name = std::string(name);
  const std::vector<Transform> reference =
      anim::ForwardKinematics(motion.skeleton, motion.frame(0));
  auto body = anim::BuildBodyModel(motion.skeleton, reference, {.total_mass = options.total_mass});
  if (!body) {
    return MapError(c.name, fmt::format("{}: {}", body.error().what, body.error().why));
  }
  c.body = std::move(*body);
  c.floor = anim::EstimateFloorHeight(c.body, motion);
  const std::array<anim::Segment, 2> feet{anim::Segment::kFootLeft, anim::Segment::kFootRight};
  for (int k = 0; k < 2; ++k) {
    c.foot_body[k] = c.body.segment_to_body[static_cast<int>(feet[k])];
    c.foot_joint[k] = c.body.bodies[c.foot_body[k]].joint;
    // the IK turns the hip and the knee: the foot needs two ancestors below the root
    int depth = 0;
    for (int a = motion.skeleton.parents[c.foot_joint[k]]; a > 0; a = motion.skeleton.parents[a]) {
      ++depth;
    }
    if (depth < options.ik.chain_length) {
      return MapError(fmt::format("{} joint {}", c.name, motion.skeleton.names[c.foot_joint[k]]),
                      fmt::format("the foot has {} joint(s) between it and the root, the leg IK "
                                  "needs {}",
                                  depth, options.ik.chain_length));
    }
  }
  c.joints_w = anim::ForwardKinematicsClip(motion);
  const int n = motion.num_frames;
  const int nj = motion.num_joints();
  for (int k = 0; k < 2; ++k) {
    std::vector<double> height(n), speed(n, 0.0);
    for (int f = 0; f < n; ++f) {
      const Transform& t = c.joints_w[static_cast<std::size_t>(f) * nj + c.foot_joint[k]];
      height[f] = anim::LowestPoint(c.body.bodies[c.foot_body[k]], t) - c.floor;
    }
    for (int f = 0; f < n; ++f) {
      const int a = std::max(0, f - 1), b = std::min(n - 1, f + 1);
      const Vec3 pa = c.joints_w[static_cast<std::size_t>(a) * nj + c.foot_joint[k]].translation;
      const Vec3 pb = c.joints_w[static_cast<std::size_t>(b) * nj + c.foot_joint[k]].translation;
      speed[f] = (pb - pa).norm() * motion.frame_rate / std::max(1, b - a);
    }
    c.contact[k] = anim::DetectContacts(options.contacts, height, speed);
    c.touch_down[k].assign(n, -1);
    c.lift_off[k].assign(n, -1);
    int start = -1;
    for (int f = 0; f < n; ++f) {
      if (c.contact[k][f]) {
        if (start < 0 || !c.contact[k][f - 1]) start = f;
        c.touch_down[k][f] = start;
      }
    }
    int next = -1;  // next touch-down at or after f, scanning backwards
    for (int f = n - 1; f >= 0; --f) {
      if (c.contact[k][f]) {
        next = c.touch_down[k][f];
      } else {
        c.touch_down[k][f] = next;
      }
    }
    int last = -1;
    for (int f = 0; f < n; ++f) {
      if (c.contact[k][f]) {
        last = f;
      } else {
        c.lift_off[k][f] = last;
      }
    }
  }
  c.motion = std::move(motion);
  return c;
}

MotionMapper::MotionMapper(const CapturedCharacter& character, MappingMode mode,
                           const MappingOptions& options)
    : character_(character), mode_(mode), options_(options) {
  world_.resize(character_.motion.num_joints());
}

MappedFrame MotionMapper::Map(int frame, const PendulumFrames& reference,
                              const PendulumFrames& planned) {
  const CapturedCharacter& c = character_;
  const int f = std::clamp(frame, 0, c.num_frames() - 1);
  MappedFrame out;
  out.pose = c.motion.frame(f);

  // root: planned COM frame ∘ reference COM frame⁻¹ applied to the captured root
  const GroundMap root_map = GroundMap::Between(reference.com, planned.com);
  const Transform& root_w = c.joint_w(f, 0);
  const Vec2 root_xy = root_map.Apply(root_w.translation.head<2>());
  out.pose.translations[0] = Vec3(root_xy.x(), root_xy.y(), root_w.translation.z());
  out.pose.rotations[0] = (Yaw(root_map.angle) * out.pose.rotations[0]).normalized();

  if (mode_ == MappingMode::kFootsteps) {
    // the local foot coordinates (Fig. 5): sampled from the COM frame by default, see FootFrame
    const GroundMap foot_map = options_.foot_frame == FootFrame::kCart
                                   ? GroundMap::Between(reference.cart, planned.cart)
                                   : GroundMap::Between(reference.com, planned.com);
    std::array<anim::IkTarget, 2> targets;
    std::array<Quat, 2> foot_rotation_w;
    for (int k = 0; k < 2; ++k) {
      const Transform& foot_w = c.joint_w(f, c.foot_joint[k]);
      const Vec2 captured_xy = foot_w.translation.head<2>();
      // swing rule, from lift-off `from` to touch-down `to`: from the last support's pin (moved
      // as the captured foot moves, turned by that support's map) to the foot map now, blended
      // by a smoothstep over the swing, at least min_swing_blend long so a short lift cannot jump
      const auto swing = [&](int from, int to, Vec2& xy, double& turn) {
        if (from < 0 || support_start_[k] < 0) {
          xy = foot_map.Apply(captured_xy);
          turn = foot_map.angle;
          return;
        }
        const int blend =
            std::max(static_cast<int>(std::lround(options_.min_swing_blend * c.motion.frame_rate)),
                     to >= 0 ? to - from : 1);
        const double w = Smoothstep(static_cast<double>(f - from) / std::max(1, blend));
        const Vec2 lifted = c.joint_w(from, c.foot_joint[k]).translation.head<2>();
        const Vec2 a = pinned_[k] + Rotate(support_angle_[k], captured_xy - lifted);
        const Vec2 b = foot_map.Apply(captured_xy);
        xy = (1 - w) * a + w * b;
        turn = support_angle_[k] + w * std::remainder(foot_map.angle - support_angle_[k], 2 * kPi);
      };
      Vec2 target_xy;
      double angle;
      if (c.contact[k][f]) {
        // support: the foot stays where it landed (Fig. 5); at the touch-down (f == start when
        // frames come in order) the swing rule says where that is, so the foot lands smoothly
        const int start = c.touch_down[k][f];
        if (support_start_[k] != start) {
          Vec2 landed;
          double turn;
          if (f == start) {
            swing(f > 0 ? c.lift_off[k][f - 1] : -1, f, landed, turn);
          } else {  // frames skipped: land on the map now
            landed = foot_map.Apply(c.joint_w(start, c.foot_joint[k]).translation.head<2>());
            turn = foot_map.angle;
          }
          support_start_[k] = start;
          support_angle_[k] = turn;
          pinned_[k] = landed;
        }
        target_xy = pinned_[k];
        angle = support_angle_[k];
      } else {
        swing(c.lift_off[k][f], c.touch_down[k][f], target_xy, angle);
      }
      targets[k] = {.joint = c.foot_joint[k],
                    .position_w = Vec3(target_xy.x(), target_xy.y(), foot_w.translation.z())};
      foot_rotation_w[k] = Yaw(angle) * foot_w.rotation;
    }
    const anim::IkResult ik = anim::SolveIk(c.motion.skeleton, out.pose, targets, options_.ik);
    out.pose = ik.pose;
    out.ik_error = ik.max_error;
    // each foot keeps its captured orientation, turned by its map
    anim::ForwardKinematics(c.motion.skeleton, out.pose.translations, out.pose.rotations, world_);
    for (int k = 0; k < 2; ++k) {
      const int j = c.foot_joint[k];
      const int p = c.motion.skeleton.parents[j];
      out.pose.rotations[j] = (world_[p].rotation.conjugate() * foot_rotation_w[k]).normalized();
    }
  }
  anim::ForwardKinematics(c.motion.skeleton, out.pose.translations, out.pose.rotations, world_);
  out.lowest_foot_above_floor = 1e9;
  for (int k = 0; k < 2; ++k) {
    out.foot_w[k] = world_[c.foot_joint[k]].translation;
    out.contact[k] = c.contact[k][f] != 0;
    out.lowest_foot_above_floor = std::min(
        out.lowest_foot_above_floor,
        anim::LowestPoint(c.body.bodies[c.foot_body[k]], world_[c.foot_joint[k]]) - c.floor);
  }
  return out;
}

}  // namespace tandem::cipc
