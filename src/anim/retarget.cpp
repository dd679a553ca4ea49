#include "tandem/anim/retarget.h"

#include <cmath>
#include <vector>

#include "tandem/anim/kinematics.h"
#include "tandem/core/assert.h"

namespace tandem::anim {
namespace {

// An orthonormal frame (columns) with its first axis along `a` and its second in the plane of
// `a` and `b`; only the first axis when `b` is missing or parallel to `a`.
Mat3 FrameOf(const Vec3& a, const Vec3& b) {
  const Vec3 e1 = a.normalized();
  Vec3 e2 = b - b.dot(e1) * e1;
  if (e2.norm() < 1e-9) e2 = e1.unitOrthogonal();
  e2.normalize();
  Mat3 f;
  f.col(0) = e1;
  f.col(1) = e2;
  f.col(2) = e1.cross(e2);
  return f;
}

double LegLength(const BodyModel& body) {
  // hip to knee to ankle at the reference pose
  return body.body(Segment::kShankLeft).position_in_parent.norm() +
         body.body(Segment::kFootLeft).position_in_parent.norm();
}

Vec3 JointOf(const BodyModel& body, std::span<const Transform> world, Segment s) {
  return world[body.body(s).joint].translation;
}

// The second direction that fixes a trunk segment's turn about its axis, world frame; zero for
// limbs (swing only).
Vec3 SecondAxis(const BodyModel& body, std::span<const Transform> world, Segment s) {
  switch (s) {
    case Segment::kPelvis:  // the spine's start, up from the hips
      return JointOf(body, world, Segment::kAbdomen) - JointOf(body, world, Segment::kPelvis);
    case Segment::kAbdomen:
      return JointOf(body, world, Segment::kThighLeft) - JointOf(body, world, Segment::kThighRight);
    case Segment::kThorax:  // the shoulder line
      return JointOf(body, world, Segment::kUpperArmLeft) -
             JointOf(body, world, Segment::kUpperArmRight);
    default:
      return Vec3::Zero();
  }
}

}  // namespace

Pose RetargetPose(std::span<const Transform> source_w, const BodyModel& source_body,
                  const Skeleton& target_skeleton, const BodyModel& target_body,
                  const Pose& target_reference) {
  TANDEM_ASSERT(target_reference.num_joints() == target_skeleton.num_joints(),
                "the reference is a pose of the target skeleton");
  Pose pose = target_reference;
  std::vector<Transform> world;
  for (const Body& b : target_body.bodies) {
    // the target as turned so far (parents done)
    world = ForwardKinematics(target_skeleton, pose);
    const Body& sb = source_body.body(b.segment);
    const Quat rs = source_w[sb.joint].rotation;
    const Quat rd = world[b.joint].rotation;
    const Vec3 axis_s = rs * (sb.capsule_to - sb.capsule_from);
    const Vec3 axis_d = rd * (b.capsule_to - b.capsule_from);
    if (axis_s.norm() < 1e-9 || axis_d.norm() < 1e-9) continue;
    const Vec3 second_s = SecondAxis(source_body, source_w, b.segment);
    const Vec3 second_d = SecondAxis(target_body, world, b.segment);
    Quat turn;
    if (second_s.norm() > 1e-9 && second_d.norm() > 1e-9) {
      const Mat3 r = FrameOf(axis_s, second_s) * FrameOf(axis_d, second_d).transpose();
      turn = Quat(r);
    } else {
      turn = Quat::FromTwoVectors(axis_d, axis_s);
    }
    const Quat new_w = (turn * rd).normalized();
    const int parent = target_skeleton.parents[b.joint];
    const Quat parent_w = parent >= 0 ? world[parent].rotation : Quat::Identity();
    pose.rotations[b.joint] = (parent_w.conjugate() * new_w).normalized();
  }
  // the pelvis where the source's is, scaled by the legs' ratio
  world = ForwardKinematics(target_skeleton, pose);
  const double ratio = LegLength(target_body) / std::max(LegLength(source_body), 1e-6);
  const Vec3 pelvis_s = JointOf(source_body, source_w, Segment::kPelvis);
  const Vec3 pelvis_d = JointOf(target_body, world, Segment::kPelvis);
  pose.translations[0] += ratio * pelvis_s - pelvis_d;
  return pose;
}

Motion RetargetMotion(const Motion& source, const BodyModel& source_body,
                      const Skeleton& target_skeleton, const BodyModel& target_body,
                      const Pose& target_reference) {
  Motion out;
  out.skeleton = target_skeleton;
  out.frame_rate = source.frame_rate;
  std::vector<Transform> source_w(source.num_joints());
  for (int f = 0; f < source.num_frames; ++f) {
    const Pose frame = source.frame(f);
    ForwardKinematics(source.skeleton, frame.translations, frame.rotations, source_w);
    out.AppendFrame(
        RetargetPose(source_w, source_body, target_skeleton, target_body, target_reference));
  }
  return out;
}

}  // namespace tandem::anim
