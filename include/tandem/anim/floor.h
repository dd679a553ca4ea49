// The floor a capture was recorded on, and when the capture's feet stand on it.
//
// Captures do not agree on where their floor is. A pasted-on rest pose puts the feet into the
// ground; a rig's foot joints end some centimetres above the sole; a studio's calibration can
// tilt the floor (CMU 07_01's stance feet climb 6 cm over its 3 m walk, a 1.1 degree slope).
// The lowest point the feet ever reach is then a floor under which most steps hover.
//
// FitFloor finds the plane the feet stand on: the lowest points of the body model's feet in the
// frames where a foot rests (low and slow), fitted by a plane that a robust reweighting keeps
// off the swing phases; its tilt is taken out by a rotation about the stance's centre, so the
// floor becomes z = 0 and horizontal. PlantFeet then puts each resting foot on it, and
// DetectFootContacts says, per frame, which foot is on it.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/anim/motion.h"
#include "tandem/core/math.h"

namespace tandem::anim {

struct Floor {
  // capture coordinates -> floor coordinates: the fitted plane on z = 0, horizontal; apply it to
  // the root (joint 0) of every frame (LevelMotion)
  Transform level;
  double height = 0;       // [m] the plane's height under the stance's centre, capture coordinates
  double tilt = 0;         // [rad] the plane's angle to the capture's horizontal
  double spread = 0;       // [m] RMS distance of the stance samples from the plane
  int stance_samples = 0;  // foot-frames the plane was fitted to (0: no foot ever rests)
};

struct FloorOptions {
  double rest_speed = 0.3;    // [m/s] a foot slower than this may be standing
  double rest_height = 0.04;  // [m] and within this of the plane (after the first estimate)
  double max_tilt = 0.087;    // [rad] a steeper fit is taken for a slope, not a tilt: not levelled
  // [m^2] ridge on the slope, per sample: the stance must span more than about sqrt(this) for
  // its slope to count, so a capture standing in place is not tilted by noise
  double slope_ridge = 0.05;
  // [m] how far a swinging foot's lowest point clears the floor (PlantFeet): captured shoes skim
  // it by a few millimetres, which a box foot tracking within a centimetre turns into a stubbed,
  // early landing. The clearance fades in from half swing_speed [m/s] to swing_speed, above what
  // a foot sliding on the floor does (a dancer's pivot or shuffle), which it leaves alone.
  double swing_clearance = 0.025;
  double swing_speed = 2.0;
};

// The floor of a capture, from the body model's feet (anim::LowestPoint). A capture in which no
// foot ever rests (a dangle, a clip in flight) gets the lowest point its feet reach.
Floor FitFloor(const BodyModel& model, const Motion& motion, const FloorOptions& options = {});

// Every frame's root moved by `move` (joint 0 is in the world frame): the floor levelled, or a
// placement in the world.
void MoveMotion(Motion& motion, const Transform& move);

// What PlantFeet did.
struct Planting {
  int stance_frames[2] = {0, 0};        // (left, right) frames a foot was planted in
  int lifted_swing_frames[2] = {0, 0};  // (left, right) swing frames lifted to clear the floor
  double max_correction = 0;            // [m] largest height change of an ankle by the planting
  double max_swing_lift = 0;            // [m] largest lift of a swinging foot to clear the floor
  double max_miss = 0;                  // [m] largest distance left where a leg could not reach
};

// Puts each foot of a motion in floor coordinates (z = 0 the floor) on the floor where it rests:
// in every frame a foot is low and slow (FloorOptions::rest_speed, rest_height), its lowest point
// is moved to z = 0 by turning the hip and knee (an analytic two-bone solve about the body
// model's knee hinge), the foot keeping its orientation; the change fades in and out over
// `blend` [s] around each stance. A foot moving faster than FloorOptions::swing_speed is kept
// FloorOptions::swing_clearance above the floor the same way (a swing that skims the floor).
// Captures' stance heights scatter by a centimetre or two about any plane (markers slip, the floor
// is not flat); a simulated foot that stands on the floor needs a target that does too, or a stiff
// servo holds it in the air or pushes it into the ground.
Planting PlantFeet(const BodyModel& model, Motion& motion, const FloorOptions& options = {},
                   double blend = 0.1);

// Per frame of a motion in floor coordinates (z = 0 the floor), which foot is on it: the lowest
// point of the foot's geometry within `height` [m] of the floor.
struct FootContacts {
  std::vector<std::uint8_t> left, right;  // (nframes) 1: on the floor

  // [s] the longest time with neither foot on the floor, at `frame_rate` [Hz]
  double LongestFlight(double frame_rate) const;
};
FootContacts DetectFootContacts(const BodyModel& model, const Motion& motion, double height);

// [m] per frame, the lowest point of each foot's geometry above z = 0 (left, right).
void FootHeights(const BodyModel& model, std::span<const Transform> joints_w, double& left,
                 double& right);

}  // namespace tandem::anim
