// Whether a simulated character is falling, lying at rest, or standing, from its state alone: what
// the protective fall controller and the get-up controllers take their pre-conditions from.
//
// Falling: the capture point (the centre of mass moved on by its horizontal velocity over the
// pendulum's time constant sqrt(h / g), where a linear inverted pendulum would come to rest over
// its support) is farther from both feet than a step reaches (0.6 of the standing pelvis height),
// or the trunk leans more than 40 degrees from upright and further, or the pelvis has dropped below
// 60 % of its standing height while moving down. A walking step keeps its capture point within a
// step of the feet; a trip or a push that cannot be caught does not.
// At rest: the centre of mass slower than 0.25 m/s and the pelvis below 60 % of standing height.
#pragma once

#include "tandem/anim/body_model.h"
#include "tandem/core/math.h"
#include "tandem/physics/world.h"

namespace tandem::controllers {

struct Balance {
  bool falling = false;
  bool at_rest = false;                 // lying or sitting still on the ground
  Vec3 capture_point = Vec3::Zero();    // [m] on the ground
  Vec3 fall_direction = Vec3::UnitX();  // horizontal unit: where the capture point is headed
  double trunk_tilt = 0;                // [rad] of the thorax's up axis from the world's
  double pelvis_height = 0;             // [m]
};

// `standing_height`: anim::StandingPelvisHeight of the body model.
Balance AssessBalance(const anim::BodyModel& body, const physics::CharacterState& state,
                      double standing_height);

}  // namespace tandem::controllers
