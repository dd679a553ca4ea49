// The saturation function of the KD controller (Eq. 6) and the two ways of applying it.
//
// Paper: "Natural User Interface for Physics-Based Character Animation" (kd-ls-control-space.txt),
// section 4. Eq. 6 is F(x) = 1 / (1 + exp(-s x)) - 1/2, a logistic shifted to be odd, with
// F(0) = 0 and limits +-1/2. Eq. 5 and Eq. 7 apply it as k F(|e|) e, which does not saturate:
// for |e| >> 1/s it is (k/2) e, a linear spring of half the stiffness, and for |e| << 1/s it is
// (k s / 4) |e| e, a spring with zero stiffness at the target. The text of section 4 asks for
// the opposite ("a substantial torque even for small errors, but will give up stiff control when
// some maximum value is reached"), so the default here applies F to the magnitude only:
//
//   kPaper:    spring(e) = k F(|e|) e                       (Eq. 5/7 as written; unbounded)
//   kBounded:  spring(e) = k_max 2F(|e|) e / |e|,  s = 2 k / k_max
//                        = k_max tanh(k |e| / k_max) e / |e|  (|spring| < k_max, slope k at 0)
//
// The bounded form is parameterised by the small-error stiffness k and the saturation level
// k_max: the slope of 2F at 0 is s/2, so its stiffness at zero error is k_max s / 2 = k, and the
// force reaches tanh(1) = 76 % of k_max at |e| = k_max / k = 2 / s. Both forms share one code
// path: spring(e) = g(|e|) e with a scalar gain g that is finite at |e| = 0 (no NaN).
#pragma once

#include <cstdint>

#include "tandem/core/math.h"

namespace tandem::control {

enum class SaturationForm : std::uint8_t {
  kPaper,    // k F(|e|) e: Eq. 5/7 as printed, grows without bound (slope k/2 for large errors)
  kBounded,  // k_max 2F(|e|) e/|e|: magnitude saturates at k_max, stiffness k at zero error
};

// Eq. 6: F(x) = 1/(1 + exp(-s x)) - 1/2, in (-1/2, 1/2), odd in x. `s` [1/unit of x] >= 0.
// Evaluated as tanh(s x / 2) / 2, the same function without the cancellation near x = 0.
double LogisticSaturation(double x, double s);

// The scalar g(r) >= 0 such that spring(e) = g(|e|) e, for an error norm r = |e| >= 0.
//   k     >= 0  stiffness: kBounded, the slope at zero error; kPaper, the k of Eq. 5/7
//   k_max >  0  kBounded only: the saturation level (+inf gives a linear spring k e)
//   s     >= 0  kPaper only: the rate of Eq. 6
// At r = 0 the bounded form returns k (the limit), the paper form 0.
double SpringGain(double r, double k, double k_max, double s, SaturationForm form);

// The saturated spring term of a vector error e (a position error [m] or a rotation vector
// [rad]) and of a scalar error (a hinge angle [rad]): SpringGain(|e|, ...) * e.
Vec3 SaturatedSpring(const Vec3& e, double k, double k_max, double s, SaturationForm form);
double SaturatedSpring(double e, double k, double k_max, double s, SaturationForm form);

}  // namespace tandem::control
