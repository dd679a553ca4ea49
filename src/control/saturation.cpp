#include "tandem/control/saturation.h"

#include <cmath>

#include "tandem/core/assert.h"

namespace tandem::control {
namespace {

// tanh(x) / x for x >= 0, 1 at x = 0, from x^2. Below x = 0.1 (a spring well short of
// saturation, where a tracking controller spends most steps) the series
// 1 - x^2/3 + 2x^4/15 - 17x^6/315 is exact to 3e-10 relative; it needs only x^2, so a vector
// error's gain costs neither the square root of its norm nor a tanh, and it keeps full precision
// where the quotient would lose it.
double TanhOverXFromSquare(double x2) {
  if (x2 < 0.01) return 1.0 + x2 * (-1.0 / 3.0 + x2 * (2.0 / 15.0 + x2 * (-17.0 / 315.0)));
  const double x = std::sqrt(x2);
  return std::tanh(x) / x;
}

// SpringGain from r^2: the bounded form never needs r itself below saturation.
double SpringGainFromSquare(double r2, double k, double k_max, double s, SaturationForm form) {
  if (form == SaturationForm::kBounded) {
    TANDEM_ASSERT(k >= 0.0, "stiffness must be >= 0");
    TANDEM_ASSERT(k_max > 0.0, "saturation level must be > 0");
    const double c = k / k_max;  // x = k r / k_max
    return k * TanhOverXFromSquare(c * c * r2);
  }
  return SpringGain(std::sqrt(r2), k, k_max, s, form);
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
      {
        const double x = k * r / k_max;
        return k * TanhOverXFromSquare(x * x);
      }
  }
  return 0.0;
}

Vec3 SaturatedSpring(const Vec3& e, double k, double k_max, double s, SaturationForm form) {
  return SpringGainFromSquare(e.squaredNorm(), k, k_max, s, form) * e;
}

double SaturatedSpring(double e, double k, double k_max, double s, SaturationForm form) {
  return SpringGainFromSquare(e * e, k, k_max, s, form) * e;
}

}  // namespace tandem::control
