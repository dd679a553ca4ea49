#include "tandem/control/saturation.h"

#include <cmath>

#include "tandem/core/assert.h"

namespace tandem::control {
namespace {

// tanh(x) / x for x >= 0, 1 at x = 0. Below x = 0.1 (a spring well short of saturation, where a
// tracking controller spends most steps) the series 1 - x^2/3 + 2x^4/15 - 17x^6/315 is exact to
// 3e-10 relative and costs a few multiplications instead of an expm1; it also keeps full
// precision where the quotient would lose it.
double TanhOverX(double x) {
  if (x < 0.1) {
    const double x2 = x * x;
    return 1.0 + x2 * (-1.0 / 3.0 + x2 * (2.0 / 15.0 + x2 * (-17.0 / 315.0)));
  }
  return std::tanh(x) / x;
}

}  // namespace

double LogisticSaturation(double x, double s) {
  // 1/(1+exp(-z)) - 1/2 = tanh(z/2)/2 for every z; tanh never overflows
  return 0.5 * std::tanh(0.5 * s * x);
}

double SpringGain(double r, double k, double k_max, double s, SaturationForm form) {
  TANDEM_ASSERT(r >= 0.0, "error norm must be >= 0");
  TANDEM_ASSERT(k >= 0.0, "stiffness must be >= 0");
  switch (form) {
    case SaturationForm::kPaper:
      TANDEM_ASSERT(s >= 0.0, "saturation rate s must be >= 0");
      return k * LogisticSaturation(r, s);
    case SaturationForm::kBounded:
      TANDEM_ASSERT(k_max > 0.0, "saturation level must be > 0");
      // k_max 2F(r)/r with s = 2k/k_max: k_max tanh(k r/k_max)/r = k tanh(x)/x, x = k r/k_max
      return k * TanhOverX(k * r / k_max);
  }
  return 0.0;
}

Vec3 SaturatedSpring(const Vec3& e, double k, double k_max, double s, SaturationForm form) {
  return SpringGain(e.norm(), k, k_max, s, form) * e;
}

double SaturatedSpring(double e, double k, double k_max, double s, SaturationForm form) {
  return SpringGain(std::abs(e), k, k_max, s, form) * e;
}

}  // namespace tandem::control
