#include "tandem/core/error.h"

#include <gtest/gtest.h>

namespace tandem {
namespace {

TEST(ErrorTest, MessageNamesPlaceWhatAndWhy) {
  const Error e = MakeFileError("cannot read BVH", "walk.bvh", 12, 5, "expected a number");
  EXPECT_EQ(e.message(), "walk.bvh:12:5: cannot read BVH: expected a number");
  EXPECT_EQ(e.line, 12);
  EXPECT_EQ(e.column, 5);
}

TEST(ErrorTest, LineWithoutColumn) {
  EXPECT_EQ(MakeFileError("x", "f", 3, 0, "y").where, "f:3");
  EXPECT_EQ(MakeFileError("x", "f", 0, 0, "y").where, "f");
}

TEST(ErrorTest, ResultHoldsValueOrError) {
  Result<int> good = 4;
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 4);
  Result<int> bad = Error{"what", "where", "why"};
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().why, "why");
  Status ok;
  EXPECT_TRUE(ok.ok());
  Status failed = Error{"a", "b", "c"};
  EXPECT_FALSE(failed.ok());
  EXPECT_EQ(failed.error().message(), "b: a: c");
}

}  // namespace
}  // namespace tandem
