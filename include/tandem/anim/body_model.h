// The anthropometric body model: a capture skeleton reduced to 16 rigid segments.
//
// Small joints (fingers, toes, eyes, twist and share bones, extra spine and neck segments,
// clavicles, hip joints) merge into the segment body above them; the mapping is kept both ways
// (joint_to_body, Body::merged_joints) so a simulated pose can be written back on the original
// skeleton. Segment masses are fractions of the total mass from de Leva (1996), "Adjustments to
// Zatsiorsky-Seluyanov's segment inertia parameters", J. Biomechanics 29(9):1223-1230, Table 4
// (male). The model lives in anim, below physics, so a centre of mass can be computed without a
// simulator (the CIPC analysis needs it).
//
// Segments are found by structure first and names second, so unfamiliar rigs still map:
// the pelvis is the common ancestor of both thighs and the neck, the thorax the common ancestor
// of both upper arms, limbs are the chains from there to the hands and feet, and names only pick
// which joint of a chain starts the upper arm, forearm, thigh, shank or neck. Tested on the CMU
// (Daz, MotionBuilder, 3ds Max releases), Bandai Namco, iClone CC and Mixamo namings.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tandem/anim/motion.h"
#include "tandem/anim/skeleton.h"
#include "tandem/core/error.h"
#include "tandem/core/math.h"

namespace tandem::anim {

enum class Segment : std::uint8_t {
  kPelvis,
  kAbdomen,
  kThorax,
  kHead,  // head and neck
  kUpperArmLeft,
  kForearmLeft,
  kHandLeft,
  kUpperArmRight,
  kForearmRight,
  kHandRight,
  kThighLeft,
  kShankLeft,
  kFootLeft,
  kThighRight,
  kShankRight,
  kFootRight,
};
inline constexpr int kNumSegments = 16;

// "pelvis", "abdomen", "thorax", "head", "upper_arm_l", ..., "foot_r".
std::string_view SegmentName(Segment segment);
// The segment with that name, if any.
std::optional<Segment> SegmentFromName(std::string_view name);

// How a body attaches to its parent.
enum class BodyJointKind : std::uint8_t { kFree, kBall, kHinge };

// Anthropometric and strength data of one segment kind.
struct SegmentTraits {
  double mass_fraction;  // share of total mass (de Leva 1996)
  BodyJointKind joint;   // joint to the parent segment
  double range;          // [rad] ball: largest angle from rest; hinge: flexion limit
  double strength;       // [N m] torque limit at the joint for a 70 kg body
};
const SegmentTraits& TraitsOf(Segment segment);

struct BodyModelOptions {
  double total_mass = 70.0;  // [kg] > 0
  // joint name per segment, overriding the automatic choice (e.g. from a TOML mapping)
  std::map<Segment, std::string> overrides;
  bool hinge_knees_and_elbows = true;  // false: ball joints there too
};

struct Body {
  Segment segment = Segment::kPelvis;
  std::string name;                // SegmentName(segment)
  int parent = -1;                 // body index, -1 for the root (pelvis)
  int joint = -1;                  // skeleton joint whose frame is the body frame
  std::vector<int> merged_joints;  // skeleton joints carried rigidly by this body (incl. joint)
  BodyJointKind kind = BodyJointKind::kBall;
  // the body's frame in its parent's at the reference pose; joint angles are measured from it
  Vec3 position_in_parent = Vec3::Zero();  // [m]
  Quat rotation_in_parent = Quat::Identity();
  double mass = 0;  // [kg]
  // capsule geometry in the body frame: axis from capsule_from to capsule_to, radius
  Vec3 capsule_from = Vec3::Zero();  // [m]
  Vec3 capsule_to = Vec3::Zero();    // [m]
  double radius = 0;                 // [m]
  // feet stand on a box (heel to toe, flat on the floor of the reference pose) instead of the
  // capsule, whose round end would make a standing foot rock on its toe
  bool box = false;
  Vec3 box_center = Vec3::Zero();        // [m] body frame
  Quat box_rotation = Quat::Identity();  // box axes in the body frame
  Vec3 box_half_extents = Vec3::Zero();  // [m]
  Vec3 com = Vec3::Zero();               // [m] centre of mass in the body frame (geometry centre)
  Vec3 hinge_axis = Vec3::UnitX();       // unit, body frame; flexion is a positive angle
  double range = 0;                      // [rad] ball: largest angle from the reference; hinge: max
  double hinge_min = 0;                  // [rad] hinge: min angle (the reference pose is 0)
  double strength = 0;                   // [N m] torque limit, scaled with the total mass
};

// [m] The lowest world height of a body's collision geometry when its frame is at `frame_w`.
double LowestPoint(const Body& body, const Transform& frame_w);

struct BodyModel {
  std::vector<Body> bodies;        // parents before children; bodies[0] is the pelvis
  std::vector<int> joint_to_body;  // (njoints) body carrying each joint, -1 for joints above the
                                   // pelvis (a rig's floor-level root, for example)
  std::array<int, kNumSegments> segment_to_body{};  // body index per Segment
  double total_mass = 0;                            // [kg]

  int num_bodies() const { return static_cast<int>(bodies.size()); }
  const Body& body(Segment s) const { return bodies[segment_to_body[static_cast<int>(s)]]; }
};

// Builds the body model of a skeleton. `reference` is a pose of that skeleton standing upright
// (the first frame of a capture is the usual choice): the bodies' shapes, the zero of every
// joint (so joint ranges are measured from standing) and the knees' and elbows' bending
// direction come from it, which a rest pose need not show. Fails, naming what
// is missing, if the skeleton has no recognisable two arms, two legs and a head.
Result<BodyModel> BuildBodyModel(const Skeleton& skeleton, std::span<const Transform> reference_w,
                                 const BodyModelOptions& options = {});

// Builds the body model of a capture: the first frame is the reference pose, and each hinge's
// axis is fitted to the clip (the axis about which the knee's or elbow's rotation mostly turns,
// flexion positive), so the hinge follows what the performer's joint actually did.
Result<BodyModel> BuildBodyModel(const Motion& motion, const BodyModelOptions& options = {});

// World transform of every body: the world transform of its joint. `joints_w` is (njoints).
std::vector<Transform> BodyTransforms(const BodyModel& model, std::span<const Transform> joints_w);

// [m] Centre of mass of the whole body, world frame, from the joints' world transforms.
Vec3 CenterOfMass(const BodyModel& model, std::span<const Transform> joints_w);

// [m] How high the pelvis's frame stands above the lowest point of the geometry in the body
// model's reference pose, measured along the way from the pelvis to the feet (a rig's zero pose
// need not stand along Z): its standing height, where a model placed on the ground puts it.
double StandingPelvisHeight(const BodyModel& model);

}  // namespace tandem::anim

namespace tandem::anim {

// [m] Height of the floor a capture was recorded on, in the motion's coordinates: the lowest the
// two feet's geometry (capsule surface) ever goes, after a 3-frame median filter so that a single
// glitched frame does not count. Subtract it from the root height and the simulated feet start on
// the ground and never have to go into it.
double EstimateFloorHeight(const BodyModel& model, const Motion& motion);

}  // namespace tandem::anim

namespace tandem::anim {

// The skeleton pose whose bodies are at `bodies_w` (nbodies): each body's joint gets the local
// rotation that puts it at its body's world rotation, the pelvis joint also its position; joints
// merged into a body, and joints above the pelvis, keep their local transform from `reference`
// (typically the target pose at the same time, so fingers and toes keep the capture's motion).
Pose PoseFromBodies(const BodyModel& model, const Skeleton& skeleton,
                    std::span<const Transform> bodies_w, const Pose& reference);

}  // namespace tandem::anim

namespace tandem::anim {

// How many frames at the start of a capture are a pose pasted in front of it (a T-pose or rest
// pose that many conversions prepend) and the converter's lead-in from it, rather than part of
// the motion: a first frame that some joint leaves faster than 5 cm per frame and 3x the
// motion's own 95th-percentile speed (after its first 0.5 s), then the frames after it that stay
// faster than 1.5x its median speed (at least 0.5 m/s) until, once slowing, they speed up again
// (at most 0.25 s of frames). 0 for a clean capture.
int LeadingPoseFrames(const Motion& motion);

}  // namespace tandem::anim
