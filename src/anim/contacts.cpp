#include "tandem/anim/contacts.h"

#include "tandem/core/assert.h"

namespace tandem::anim {

bool ContactThresholds::Validate() const {
  return height_on >= 0 && speed_on >= 0 && height_on <= height_off && speed_on <= speed_off;
}

bool UpdateContact(const ContactThresholds& thresholds, bool in_contact, double height,
                   double speed) {
  // leave contact only past the outer thresholds; enter only inside the inner ones
  if (in_contact) return height <= thresholds.height_off && speed <= thresholds.speed_off;
  return height < thresholds.height_on && speed < thresholds.speed_on;
}

std::vector<std::uint8_t> DetectContacts(const ContactThresholds& thresholds,
                                         std::span<const double> heights,
                                         std::span<const double> speeds) {
  TANDEM_ASSERT(heights.size() == speeds.size(), "one height and one speed per frame");
  TANDEM_ASSERT(thresholds.Validate(), "contact thresholds out of order");
  std::vector<std::uint8_t> contacts(heights.size());
  bool state = false;
  for (std::size_t f = 0; f < heights.size(); ++f) {
    state = UpdateContact(thresholds, state, heights[f], speeds[f]);
    contacts[f] = state ? 1 : 0;
  }
  return contacts;
}

}  // namespace tandem::anim
