#include "tandem/control/saturation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace tandem::control {
namespace {

// Eq. 6 exactly as printed, to check the tanh form against
double PaperF(double x, double s) { return 1.0 / (1.0 + std::exp(-s * x)) - 0.5; }

TEST(LogisticSaturation, MatchesEq6ZeroAtOriginOddAndLimitsHalf) {
  EXPECT_EQ(LogisticSaturation(0.0, 20.0), 0.0);
  for (double x : {1e-6, 0.01, 0.1, 0.5, 2.0}) {
    EXPECT_NEAR(LogisticSaturation(x, 20.0), PaperF(x, 20.0), 1e-15) << x;
    EXPECT_EQ(LogisticSaturation(-x, 20.0), -LogisticSaturation(x, 20.0)) << x;
  }
  EXPECT_NEAR(LogisticSaturation(10.0, 20.0), 0.5, 1e-15);
  EXPECT_NEAR(LogisticSaturation(-10.0, 20.0), -0.5, 1e-15);
  // never reaches the limit, never overflows
  EXPECT_LT(LogisticSaturation(0.5, 20.0), 0.5);
  EXPECT_EQ(LogisticSaturation(1e300, 20.0), 0.5);
  // small-x slope s/4
  EXPECT_NEAR(LogisticSaturation(1e-6, 20.0) / 1e-6, 20.0 / 4.0, 1e-9);
}

TEST(SaturatedSpring, PaperFormGrowsWithoutBound) {
  const double k = 1e4, s = 20.0;
  const Vec3 dir = Vec3(1, 2, -2).normalized();
  double last = 0;
  for (double r : {0.1, 1.0, 10.0, 100.0}) {
    const double f = SaturatedSpring(r * dir, k, 1e3, s, SaturationForm::kPaper).norm();
    EXPECT_GT(f, last);
    last = f;
  }
  // large errors: a linear spring of slope k/2, far past the bounded form's 1000 N
  EXPECT_NEAR(SaturatedSpring(100.0 * dir, k, 1e3, s, SaturationForm::kPaper).norm(), 0.5 * k * 100,
              1e-6);
  // small errors: quadratic, (k s / 4) r^2, no stiffness at the target
  const double r = 1e-4;
  const double quadratic = k * s / 4 * r * r;
  EXPECT_NEAR(SaturatedSpring(r * dir, k, 1e3, s, SaturationForm::kPaper).norm(), quadratic,
              1e-6 * quadratic);
}

TEST(SaturatedSpring, BoundedFormSaturatesAtMax) {
  const double k = 1e4, k_max = 1e3;
  const Vec3 dir = Vec3(0.3, -1, 0.2).normalized();
  for (double r : {0.01, 0.1, 0.3, 1.0, 10.0, 1e6}) {
    const Vec3 f = SaturatedSpring(r * dir, k, k_max, 0.0, SaturationForm::kBounded);
    EXPECT_LE(f.norm(), k_max * (1 + 1e-15)) << r;          // (up to the rounding of |e| e/|e|)
    EXPECT_NEAR(f.normalized().dot(dir), 1.0, 1e-12) << r;  // along the error
  }
  EXPECT_NEAR(SaturatedSpring(10.0 * dir, k, k_max, 0.0, SaturationForm::kBounded).norm(), k_max,
              1e-9);
  // 76 % (tanh 1) of the bound at |e| = k_max / k
  EXPECT_NEAR(SaturatedSpring(0.1 * dir, k, k_max, 0.0, SaturationForm::kBounded).norm(),
              std::tanh(1.0) * k_max, 1e-9);
}

TEST(SaturatedSpring, BoundedFormIsKmaxTimesTwoFOfEq6WithSEqualTwoKOverKmax) {
  const double k = 1e4, k_max = 1e3, s = 2 * k / k_max;
  for (double r : {1e-3, 0.05, 0.2, 3.0}) {
    EXPECT_NEAR(SaturatedSpring(r, k, k_max, 0.0, SaturationForm::kBounded),
                k_max * 2 * PaperF(r, s), 1e-9)
        << r;
  }
}

TEST(SaturatedSpring, BoundedSmallErrorStiffnessIsK) {
  // k_max s / 2 = k: the slope at zero error is the stiffness whatever the bound
  for (double k_max : {10.0, 1e3, 1e6}) {
    const double r = 1e-7;
    EXPECT_NEAR(SaturatedSpring(r, 1e4, k_max, 0.0, SaturationForm::kBounded) / r, 1e4, 1e4 * 1e-6)
        << k_max;
  }
  // an infinite bound is a plain linear spring
  EXPECT_DOUBLE_EQ(SaturatedSpring(5.0, 1e4, std::numeric_limits<double>::infinity(), 0.0,
                                   SaturationForm::kBounded),
                   5e4);
}

TEST(SaturatedSpring, ZeroErrorIsZeroNotNaN) {
  for (SaturationForm form : {SaturationForm::kPaper, SaturationForm::kBounded}) {
    const Vec3 f = SaturatedSpring(Vec3::Zero(), 1e4, 1e3, 20.0, form);
    EXPECT_TRUE(f.allFinite());
    EXPECT_EQ(f, Vec3::Zero());
    EXPECT_EQ(SaturatedSpring(0.0, 1e4, 1e3, 20.0, form), 0.0);
  }
  EXPECT_EQ(SpringGain(0.0, 1e4, 1e3, 20.0, SaturationForm::kBounded), 1e4);
  // the series branch (k r / k_max < 0.1) joins the closed form without a step, and matches
  // tanh(x) / x to 1e-9 relative wherever it is used
  const double below = SpringGain(0.99999999e-2, 1e4, 1e3, 0, SaturationForm::kBounded);
  const double above = SpringGain(1.00000001e-2, 1e4, 1e3, 0, SaturationForm::kBounded);
  EXPECT_NEAR(below, above, 1e-5);
  for (double r = 1e-6; r < 1e-2; r *= 1.1) {
    const double x = 1e4 * r / 1e3;
    EXPECT_NEAR(SpringGain(r, 1e4, 1e3, 0, SaturationForm::kBounded) / 1e4, std::tanh(x) / x, 1e-9)
        << r;
  }
}

TEST(SaturatedSpring, ScalarFormIsOdd) {
  for (SaturationForm form : {SaturationForm::kPaper, SaturationForm::kBounded}) {
    EXPECT_EQ(SaturatedSpring(-0.3, 300, 100, 6, form), -SaturatedSpring(0.3, 300, 100, 6, form));
    EXPECT_GT(SaturatedSpring(0.3, 300, 100, 6, form), 0.0);
  }
}

}  // namespace
}  // namespace tandem::control
