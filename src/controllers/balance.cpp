#include "tandem/controllers/balance.h"

#include <algorithm>
#include <cmath>

namespace tandem::controllers {
namespace {

constexpr double kStepReach = 0.6;      // of the standing pelvis height
constexpr double kFallingTilt = 0.70;   // [rad] 40 degrees
constexpr double kLowPelvis = 0.6;      // of the standing pelvis height
constexpr double kRestSpeed = 0.25;     // [m/s] of the centre of mass
constexpr double kDroppingSpeed = 0.3;  // [m/s] downwards

// The body's axis in the world: along its capsule (up the trunk, along a limb).
Vec3 Axis(const anim::Body& b, const Transform& frame_w) {
  const Vec3 along = b.capsule_to - b.capsule_from;
  return along.norm() > 1e-9 ? Vec3(frame_w.rotation * along.normalized()) : Vec3::UnitZ();
}

}  // namespace

Balance AssessBalance(const anim::BodyModel& body, const physics::CharacterState& state,
                      double standing_height) {
  Balance out;
  const double g = 9.81;
  const Vec3& com = state.com;
  const double mass = std::max(body.total_mass, 1e-6);
  const Vec3 velocity = state.linear_momentum / mass;
  const double height = std::max(com.z(), 0.05);
  Vec3 capture = com + velocity * std::sqrt(height / g);
  capture.z() = 0;
  out.capture_point = capture;
  Vec3 horizontal(velocity.x(), velocity.y(), 0);
  out.pelvis_height = state.bodies.bodies_w[0].translation.z();
  // the nearest foot
  double nearest = std::numeric_limits<double>::infinity();
  Vec3 from_foot = Vec3::Zero();
  for (anim::Segment s : {anim::Segment::kFootLeft, anim::Segment::kFootRight}) {
    const int b = body.segment_to_body[static_cast<int>(s)];
    if (b < 0) continue;
    Vec3 foot = state.com_positions_w[b];
    foot.z() = 0;
    const double d = (capture - foot).norm();
    if (d < nearest) {
      nearest = d;
      from_foot = capture - foot;
    }
  }
  const int thorax = body.segment_to_body[static_cast<int>(anim::Segment::kThorax)];
  const Vec3 up = Axis(body.bodies[thorax], state.bodies.bodies_w[thorax]);
  out.trunk_tilt = std::acos(std::clamp(up.z(), -1.0, 1.0));
  Vec3 lean(up.x(), up.y(), 0);
  // where it falls: the way the capture point runs from the feet, else the way the trunk leans,
  // else the way it moves
  for (const Vec3& d : {from_foot, lean, horizontal}) {
    if (d.norm() > 1e-3) {
      out.fall_direction = d.normalized();
      break;
    }
  }
  const bool out_of_reach = nearest > kStepReach * standing_height;
  const bool leaning = out.trunk_tilt > kFallingTilt;
  const bool low = out.pelvis_height < kLowPelvis * standing_height;
  const bool dropping = velocity.z() < -kDroppingSpeed;
  out.at_rest = low && velocity.norm() < kRestSpeed;
  out.falling = !out.at_rest && (out_of_reach || leaning || (low && dropping));
  return out;
}

}  // namespace tandem::controllers
