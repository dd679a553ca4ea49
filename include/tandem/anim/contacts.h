// End-effector contact detection: is a foot (or hand) resting on the floor?
//
// An effector is in contact while it is low and slow. Two thresholds per quantity give
// hysteresis, so a foot that hovers around one threshold does not flicker: contact starts when
// the effector is below height_on and slower than speed_on, and ends only when it rises above
// height_off or moves faster than speed_off (height_on <= height_off, speed_on <= speed_off).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace tandem::anim {

struct ContactThresholds {
  double height_on = 0.04;   // [m] above the floor; contact can start below it
  double height_off = 0.07;  // [m] contact ends above it
  double speed_on = 0.35;    // [m/s] contact can start slower than it
  double speed_off = 0.7;    // [m/s] contact ends faster than it

  // True if both pairs are ordered and non-negative.
  [[nodiscard]] bool Validate() const;
};

// The contact state after one frame, from the state before it and the effector's height above
// the floor [m] and speed [m/s] in this frame.
bool UpdateContact(const ContactThresholds& thresholds, bool in_contact, double height,
                   double speed);

// Contact state per frame of one effector: heights [m] and speeds [m/s] are (num_frames). The
// first frame starts from "not in contact" (so it is in contact only if it passes the on-rule).
std::vector<std::uint8_t> DetectContacts(const ContactThresholds& thresholds,
                                         std::span<const double> heights,
                                         std::span<const double> speeds);

}  // namespace tandem::anim
