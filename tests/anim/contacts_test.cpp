#include "tandem/anim/contacts.h"

#include <gtest/gtest.h>

#include <vector>

namespace tandem::anim {
namespace {

TEST(ContactsTest, ThresholdsValidity) {
  EXPECT_TRUE(ContactThresholds{}.Validate());
  EXPECT_FALSE((ContactThresholds{.height_on = 0.1, .height_off = 0.05}).Validate());
  EXPECT_FALSE((ContactThresholds{.speed_on = 1.0, .speed_off = 0.5}).Validate());
  EXPECT_FALSE((ContactThresholds{.height_on = -0.01}).Validate());
}

TEST(ContactsTest, StartsOnlyWhenLowAndSlow) {
  const ContactThresholds t;
  EXPECT_TRUE(UpdateContact(t, false, 0.01, 0.1));
  EXPECT_FALSE(UpdateContact(t, false, 0.05, 0.1));  // between on and off heights
  EXPECT_FALSE(UpdateContact(t, false, 0.01, 0.5));  // too fast to land
}

TEST(ContactsTest, HysteresisKeepsContactBetweenThresholds) {
  const ContactThresholds t;  // heights 0.04 / 0.07, speeds 0.35 / 0.7
  // a foot hovering around the on-height: planted once, stays planted until it clearly lifts
  const std::vector<double> heights = {0.10, 0.03, 0.05, 0.039, 0.06, 0.05, 0.08, 0.05, 0.03};
  const std::vector<double> speeds = {0.0, 0.1, 0.5, 0.2, 0.6, 0.3, 0.1, 0.1, 0.1};
  const std::vector<std::uint8_t> expected = {0, 1, 1, 1, 1, 1, 0, 0, 1};
  EXPECT_EQ(DetectContacts(t, heights, speeds), expected);
}

TEST(ContactsTest, FastMotionBreaksContact) {
  const ContactThresholds t;
  EXPECT_FALSE(UpdateContact(t, true, 0.0, 0.8));  // a foot sliding fast on the floor is free
  EXPECT_TRUE(UpdateContact(t, true, 0.0, 0.69));
}

TEST(ContactsTest, EmptyInputGivesEmptyOutput) {
  EXPECT_TRUE(DetectContacts(ContactThresholds{}, {}, {}).empty());
}

}  // namespace
}  // namespace tandem::anim
