#include "tandem/anim/body_model.h"

#include <gtest/gtest.h>

#include "authored.h"
#include "mocap_data.h"
#include "tandem/anim/kinematics.h"
#include "tandem/io/bvh.h"

namespace tandem::anim {
namespace {

class BodyModelCaptureTest : public ::testing::TestWithParam<std::filesystem::path> {};

std::string MappingSummary(const Skeleton& sk, const BodyModel& m) {
  std::string out;
  for (const Body& b : m.bodies) {
    out += b.name + "=" + sk.names[b.joint] + "(" + std::to_string(b.merged_joints.size()) + ") ";
  }
  return out;
}

TEST_P(BodyModelCaptureTest, MapsEverySharedCapture) {
  auto clip = io::ReadBvh(GetParam());
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  const Motion& motion = clip->motion;
  const auto reference = ForwardKinematics(motion.skeleton, motion.frame(0));
  auto model = BuildBodyModel(motion.skeleton, reference);
  const std::string name = GetParam().filename().string();
  if (name.rfind("parser_pybvh", 0) == 0) {
    // hand-written fixtures without arms: refused with a reason
    ASSERT_FALSE(model.ok());
    EXPECT_NE(model.error().why.find("no joint found"), std::string::npos);
    return;
  }
  ASSERT_TRUE(model.ok()) << model.error().message();
  const Skeleton& sk = motion.skeleton;
  RecordProperty("mapping", MappingSummary(sk, *model));
  EXPECT_GE(model->num_bodies(), 15);
  double mass = 0;
  for (const Body& b : model->bodies) {
    EXPECT_GT(b.mass, 0.0) << b.name;
    EXPECT_GT(b.radius, 0.0) << b.name;
    EXPECT_NEAR(b.hinge_axis.norm(), 1.0, 1e-9) << b.name;
    mass += b.mass;
  }
  EXPECT_NEAR(mass, 70.0, 1e-9);
  // left is left: at rest, hands and feet are on the side of the left thigh
  const std::vector<Vec3> rest = RestPositions(sk);
  const auto rest_of = [&](Segment s) { return rest[model->body(s).joint]; };
  const Vec3 left = rest_of(Segment::kThighLeft) - rest_of(Segment::kThighRight);
  EXPECT_GT((rest_of(Segment::kFootLeft) - rest_of(Segment::kFootRight)).dot(left), 0.0);
  EXPECT_GT((rest_of(Segment::kHandLeft) - rest_of(Segment::kHandRight)).dot(left), 0.0);
  // every joint below the pelvis rides on exactly one body
  for (int j = 0; j < sk.num_joints(); ++j) {
    bool below_pelvis = false;
    for (int a = j; a >= 0; a = sk.parents[a]) below_pelvis |= a == model->bodies[0].joint;
    EXPECT_EQ(model->joint_to_body[j] >= 0, below_pelvis) << sk.names[j];
  }
  // in the clip's most upright frame (the first need not stand: a get-up starts lying down; a
  // rig's rest pose need not either), the centre of mass is between the feet and the head
  std::vector<Transform> upright;
  double tallest = -1;
  for (int f = 0; f < motion.num_frames; f += std::max(1, motion.num_frames / 50)) {
    auto w = ForwardKinematics(sk, motion.frame(f));
    const auto z = [&](Segment s) { return w[model->body(s).joint].translation.z(); };
    const double height =
        z(Segment::kHead) - std::min(z(Segment::kFootLeft), z(Segment::kFootRight));
    if (height > tallest) {
      tallest = height;
      upright = std::move(w);
    }
  }
  const Vec3 com = CenterOfMass(*model, upright);
  const auto upright_z = [&](Segment s) { return upright[model->body(s).joint].translation.z(); };
  EXPECT_GT(com.z(), std::min(upright_z(Segment::kFootLeft), upright_z(Segment::kFootRight)) + 0.5);
  EXPECT_LT(com.z(), upright_z(Segment::kHead));
}

std::string TestName(const ::testing::TestParamInfo<std::filesystem::path>& info) {
  std::string name = info.param.stem().string();
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(SharedCaptures, BodyModelCaptureTest,
                         ::testing::ValuesIn(tandem::testing::MocapFiles()), TestName);

}  // namespace
}  // namespace tandem::anim

namespace tandem::anim {
namespace {

// bodies from a pose -> pose from those bodies gives the pose back for every body joint
TEST(BodyModelTest, PoseFromBodiesInvertsBodyTransforms) {
  for (const char* name : {"cmu_07_01_walk", "bandai1_kick_normal_001"}) {
    std::filesystem::path file;
    for (const auto& p : tandem::testing::MocapFiles()) {
      if (p.filename().string().find(name) != std::string::npos) file = p;
    }
    auto clip = io::ReadBvh(file);
    ASSERT_TRUE(clip.ok());
    const Motion& m = clip->motion;
    auto model = BuildBodyModel(m.skeleton, ForwardKinematics(m.skeleton, m.frame(0)));
    ASSERT_TRUE(model.ok());
    const Pose target = m.frame(m.num_frames / 2);
    const auto bodies = BodyTransforms(*model, ForwardKinematics(m.skeleton, target));
    // a reference that differs from the target everywhere a body decides
    const Pose back = PoseFromBodies(*model, m.skeleton, bodies, m.frame(0));
    const auto world = ForwardKinematics(m.skeleton, back);
    for (int b = 0; b < model->num_bodies(); ++b) {
      const int j = model->bodies[b].joint;
      EXPECT_LT(QuatAngularDistance(world[j].rotation, bodies[b].rotation), 1e-9) << name << b;
    }
    EXPECT_LT((world[model->bodies[0].joint].translation - bodies[0].translation).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace tandem::anim
