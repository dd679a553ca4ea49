#include "tandem/control/support.h"

#include <algorithm>
#include <cmath>

#include "tandem/core/assert.h"

namespace tandem::control {

std::vector<int> BodyParents(const anim::BodyModel& model) {
  std::vector<int> parents;
  parents.reserve(model.bodies.size());
  for (const anim::Body& body : model.bodies) parents.push_back(body.parent);
  return parents;
}

SupportRule::SupportRule(std::span<const int> parents) : parents_(parents.begin(), parents.end()) {
  const int n = static_cast<int>(parents.size());
  std::vector<int> degree(n, 0);
  for (int b = 0; b < n; ++b) {
    const int p = parents[b];
    TANDEM_ASSERT(p >= -1 && p < n && p != b, "parent must be a body index or -1");
    if (p >= 0) {
      ++degree[b];
      ++degree[p];
    }
  }
  offsets_.assign(n + 1, 0);
  for (int b = 0; b < n; ++b) offsets_[b + 1] = offsets_[b] + degree[b];
  neighbours_.resize(offsets_[n]);
  std::vector<int> fill(offsets_.begin(), offsets_.end() - 1);
  for (int b = 0; b < n; ++b) {
    const int p = parents[b];
    if (p < 0) continue;
    neighbours_[fill[b]++] = p;
    neighbours_[fill[p]++] = b;
  }
  queue_.resize(n);
  k_.resize(n);
}

// Parent-child edges from every body to the nearest body with is_source set; -1 if none:
// breadth-first from every source at once.
template <typename IsSource>
void SupportRule::Search(IsSource is_source, std::span<int> k) {
  const int n = static_cast<int>(parents_.size());
  TANDEM_ASSERT(static_cast<int>(k.size()) == n, "distances must be (nbodies)");
  int head = 0, tail = 0;
  for (int b = 0; b < n; ++b) {
    k[b] = is_source(b) ? 0 : -1;
    if (k[b] == 0) queue_[tail++] = b;
  }
  while (head < tail) {
    const int b = queue_[head++];
    for (int i = offsets_[b]; i < offsets_[b + 1]; ++i) {
      const int c = neighbours_[i];
      if (k[c] < 0) {
        k[c] = k[b] + 1;
        queue_[tail++] = c;
      }
    }
  }
}

void SupportRule::Distances(std::span<const bool> in_contact, std::span<int> k) {
  TANDEM_ASSERT(in_contact.size() == parents_.size(), "contact flags must be (nbodies)");
  Search([&](int b) { return in_contact[b]; }, k);
}

void SupportRule::Weights(std::span<const bool> in_contact, const SupportRuleParams& params,
                          std::span<const double> overrides, std::span<double> y) {
  const size_t n = parents_.size();
  TANDEM_ASSERT(y.size() == n, "y must be (nbodies)");
  TANDEM_ASSERT(overrides.empty() || overrides.size() == n, "overrides must be empty or (nbodies)");
  TANDEM_ASSERT(!std::isnan(params.alpha), "alpha is NaN");
  const double alpha = std::clamp(params.alpha, 0.0, 1.0);
  if (alpha != powers_alpha_) {
    // pow(0, 0) = 1: supports keep y = 1 even at alpha = 0
    powers_.resize(n + 2);
    for (size_t e = 0; e < powers_.size(); ++e) powers_[e] = std::pow(alpha, static_cast<int>(e));
    powers_alpha_ = alpha;
  }
  const bool airborne =
      std::none_of(in_contact.begin(), in_contact.end(), [](bool c) { return c; });
  int shift = 0;
  if (airborne && params.airborne == AirborneRule::kFromRoot) {
    // a virtual support under every root: k = edges to the root + 1
    Search([&](int b) { return parents_[b] < 0; }, k_);
    shift = 1;
  } else {
    Distances(in_contact, k_);
  }
  for (size_t b = 0; b < n; ++b) {
    y[b] = k_[b] < 0 ? 0.0 : powers_[k_[b] + shift];
    if (!overrides.empty() && !std::isnan(overrides[b])) y[b] = std::clamp(overrides[b], 0.0, 1.0);
  }
}

std::vector<int> SupportDistances(std::span<const int> parents, std::span<const bool> in_contact) {
  std::vector<int> k(parents.size());
  SupportRule(parents).Distances(in_contact, k);
  return k;
}

void SupportWeights(std::span<const int> parents, std::span<const bool> in_contact,
                    const SupportRuleParams& params, std::span<const double> overrides,
                    std::span<double> y) {
  SupportRule(parents).Weights(in_contact, params, overrides, y);
}

SupportWeightFilter::SupportWeightFilter(double time_constant) : time_constant_(time_constant) {
  TANDEM_ASSERT(time_constant >= 0.0, "time constant must be >= 0");
}

std::span<const double> SupportWeightFilter::Update(std::span<const double> target, double dt) {
  TANDEM_ASSERT(dt > 0.0, "dt must be > 0");
  if (y_.size() != target.size() || time_constant_ == 0.0) {
    y_.assign(target.begin(), target.end());
    return y_;
  }
  const double gain = 1.0 - std::exp(-dt / time_constant_);
  for (size_t b = 0; b < y_.size(); ++b) y_[b] += gain * (target[b] - y_[b]);
  return y_;
}

}  // namespace tandem::control
