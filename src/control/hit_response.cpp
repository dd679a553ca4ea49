#include "tandem/control/hit_response.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "tandem/control/support.h"
#include "tandem/core/assert.h"

namespace tandem::control {

HitResponse::HitResponse(std::span<const int> parents, const HitResponseParams& params)
    : params_(params) {
  const std::size_t n = parents.size();
  // tree distances from each body: the support rule's search with that body as the only source
  SupportRule rule(parents);
  const std::unique_ptr<bool[]> source = std::make_unique<bool[]>(n);  // zeroed
  distances_.assign(n, std::vector<int>(n));
  for (std::size_t b = 0; b < n; ++b) {
    source[b] = true;
    rule.Distances({source.get(), n}, distances_[b]);
    source[b] = false;
  }
  accumulated_.assign(n, 0.0);
  relaxation_.assign(n, 0.0);
  gain_scale_.assign(n, 1.0);
}

void HitResponse::Update(std::span<const double> impulses, double dt) {
  TANDEM_ASSERT(impulses.size() == accumulated_.size(), "impulses must be (nbodies)");
  TANDEM_ASSERT(dt > 0, "dt must be positive");
  if (!params_.enabled) return;
  const std::size_t n = accumulated_.size();
  const double leak = std::exp(-dt / params_.impulse_window);
  const double range = std::max(params_.full_impulse - params_.min_impulse, 1e-9);
  const double recovery = dt / params_.recovery_time;
  for (std::size_t b = 0; b < n; ++b) {
    accumulated_[b] = accumulated_[b] * leak + std::max(impulses[b], 0.0);
    relaxation_[b] = std::max(relaxation_[b] - recovery, 0.0);
  }
  for (std::size_t hit = 0; hit < n; ++hit) {
    const double r = std::clamp((accumulated_[hit] - params_.min_impulse) / range, 0.0, 1.0);
    if (r <= 0) continue;
    for (std::size_t b = 0; b < n; ++b) {
      const int k = distances_[hit][b];
      if (k < 0) continue;
      relaxation_[b] = std::max(relaxation_[b], r * std::pow(params_.spread, k));
    }
  }
  for (std::size_t b = 0; b < n; ++b) {
    gain_scale_[b] = 1.0 - (1.0 - params_.relaxed_gain) * relaxation_[b];
  }
}

}  // namespace tandem::control
