#include "tandem/controllers/pose_features.h"

#include "tandem/core/assert.h"

namespace tandem::controllers {
namespace {

void Put(std::span<double> out, int at, const Vec3& v) {
  out[at] = v.x();
  out[at + 1] = v.y();
  out[at + 2] = v.z();
}

// The positions of every body and the pelvis's velocity; the caller adds the joints' velocities.
void Positions(const anim::BodyModel& body, const physics::KinematicState& state,
               std::span<double> out) {
  TANDEM_ASSERT(static_cast<int>(out.size()) == FeatureSize(body) &&
                    state.bodies_w.size() == body.bodies.size(),
                "features of the body model's bodies");
  const Quat& pelvis = state.bodies_w[0].rotation;
  Put(out, 0, pelvis.conjugate() * Vec3::UnitZ());
  out[out.size() - 1] = state.bodies_w[0].translation.z();
  for (int b = 1; b < body.num_bodies(); ++b) {
    const anim::Body& bb = body.bodies[b];
    const Quat local = state.bodies_w[bb.parent].rotation.conjugate() * state.bodies_w[b].rotation;
    Put(out, b * kFeaturesPerBody, QuatToRotationVector(bb.rotation_in_parent.conjugate() * local));
  }
}

}  // namespace

SimilarityWeights DefaultSimilarityWeights() {
  using anim::Segment;
  SimilarityWeights w;
  const auto set = [&](Segment s, double v) { w.segment[static_cast<int>(s)] = v; };
  // the pelvis's tilt is the whole body's relation to gravity: lying and standing differ in it
  // alone when the joints are alike
  set(Segment::kPelvis, 5.0);
  for (Segment s :
       {Segment::kAbdomen, Segment::kThorax, Segment::kThighLeft, Segment::kThighRight}) {
    set(s, 1.0);
  }
  set(Segment::kShankLeft, 0.6);
  set(Segment::kShankRight, 0.6);
  set(Segment::kUpperArmLeft, 0.5);
  set(Segment::kUpperArmRight, 0.5);
  set(Segment::kHead, 0.3);
  set(Segment::kForearmLeft, 0.3);
  set(Segment::kForearmRight, 0.3);
  set(Segment::kFootLeft, 0.2);
  set(Segment::kFootRight, 0.2);
  set(Segment::kHandLeft, 0.1);
  set(Segment::kHandRight, 0.1);
  return w;
}

std::vector<double> FeatureWeights(const anim::BodyModel& body, const SimilarityWeights& weights) {
  const int n = body.num_bodies();
  std::vector<double> out(FeatureSize(body), 0.0);
  double sum = 0;
  for (const anim::Body& b : body.bodies) sum += 3 * weights.segment[static_cast<int>(b.segment)];
  if (!(sum > 0)) return out;
  for (int b = 0; b < n; ++b) {
    const double w = weights.segment[static_cast<int>(body.bodies[b].segment)] / sum;
    for (int k = 0; k < 3; ++k) {
      out[b * kFeaturesPerBody + k] = w;
      out[b * kFeaturesPerBody + 3 + k] = w * weights.velocity_weight;
    }
  }
  out.back() = weights.height_weight;
  return out;
}

void PoseFeatures(const anim::BodyModel& body, const physics::KinematicState& state,
                  std::span<double> out) {
  Positions(body, state, out);
  const auto& w = state.angular_velocities_w;
  Put(out, 3, state.bodies_w[0].rotation.conjugate() * w[0]);
  for (int b = 1; b < body.num_bodies(); ++b) {
    const int p = body.bodies[b].parent;
    Put(out, b * kFeaturesPerBody + 3, state.bodies_w[b].rotation.conjugate() * (w[b] - w[p]));
  }
}

void PoseFeatures(const anim::BodyModel& body, const physics::KinematicState& bodies,
                  const physics::JointState& joints, std::span<double> out) {
  TANDEM_ASSERT(joints.velocities.size() == body.bodies.size(), "joints of the body model");
  Positions(body, bodies, out);
  for (int b = 0; b < body.num_bodies(); ++b) {
    Put(out, b * kFeaturesPerBody + 3, joints.velocities[b]);
  }
}

}  // namespace tandem::controllers
