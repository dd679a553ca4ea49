#include "tandem/control/support.h"

#include <algorithm>
#include <cmath>
#include <queue>

#include "tandem/core/assert.h"

namespace tandem::control {

std::vector<int> BodyParents(const anim::BodyModel& model) {
  std::vector<int> parents;
  parents.reserve(model.bodies.size());
  for (const anim::Body& body : model.bodies) parents.push_back(body.parent);
  return parents;
}

namespace {

// Parent-child edges from every body to the nearest body with is_source set; -1 if none.
template <typename IsSource>
std::vector<int> TreeDistances(std::span<const int> parents, IsSource is_source) {
  const int n = static_cast<int>(parents.size());
  // undirected adjacency of the body tree
  std::vector<std::vector<int>> neighbours(n);
  for (int b = 0; b < n; ++b) {
    const int p = parents[b];
    TANDEM_ASSERT(p >= -1 && p < n && p != b, "parent must be a body index or -1");
    if (p >= 0) {
      neighbours[b].push_back(p);
      neighbours[p].push_back(b);
    }
  }
  // breadth-first search from every source at once
  std::vector<int> k(n, -1);
  std::queue<int> open;
  for (int b = 0; b < n; ++b) {
    if (is_source(b)) {
      k[b] = 0;
      open.push(b);
    }
  }
  while (!open.empty()) {
    const int b = open.front();
    open.pop();
    for (int c : neighbours[b]) {
      if (k[c] < 0) {
        k[c] = k[b] + 1;
        open.push(c);
      }
    }
  }
  return k;
}

}  // namespace

std::vector<int> SupportDistances(std::span<const int> parents, std::span<const bool> in_contact) {
  TANDEM_ASSERT(in_contact.size() == parents.size(), "contact flags must be (nbodies)");
  return TreeDistances(parents, [&](int b) { return in_contact[b]; });
}

void SupportWeights(std::span<const int> parents, std::span<const bool> in_contact,
                    const SupportRuleParams& params, std::span<const double> overrides,
                    std::span<double> y) {
  const size_t n = parents.size();
  TANDEM_ASSERT(y.size() == n, "y must be (nbodies)");
  TANDEM_ASSERT(overrides.empty() || overrides.size() == n, "overrides must be empty or (nbodies)");
  TANDEM_ASSERT(!std::isnan(params.alpha), "alpha is NaN");
  const double alpha = std::clamp(params.alpha, 0.0, 1.0);
  const std::vector<int> k = SupportDistances(parents, in_contact);
  const bool airborne =
      std::none_of(in_contact.begin(), in_contact.end(), [](bool c) { return c; });

  std::vector<int> exponent = k;
  if (airborne && params.airborne == AirborneRule::kFromRoot) {
    // a virtual support under every root: k = edges to the root + 1
    exponent = TreeDistances(parents, [&](int b) { return parents[b] < 0; });
    for (int& e : exponent) ++e;
  }
  for (size_t b = 0; b < n; ++b) {
    // pow(0, 0) = 1: supports keep y = 1 even at alpha = 0
    y[b] = exponent[b] < 0 ? 0.0 : std::pow(alpha, exponent[b]);
    if (!overrides.empty() && !std::isnan(overrides[b])) y[b] = std::clamp(overrides[b], 0.0, 1.0);
  }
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
