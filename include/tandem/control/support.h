// The support rule of the KD controller (Eq. 8): per-body KD weights y = alpha^k, k the number
// of bodies on the shortest chain from the body to the nearest body touching the ground.
//
// Paper (section 4.3): the Cartesian forces stand in for the ground reactions that the joint
// tracker cannot produce, so they are strongest at the supports and fade with distance from them.
// Support bodies have k = 0, y = 1. k counts edges of the body tree (parent-child, undirected):
// on our 16-body model a standing foot gives shank 1, thigh 2, pelvis 3, so the pelvis feels
// alpha^3 = 1/8 of f_K at alpha = 1/2, the paper's worked example.
//
// Airborne (no body touches the ground) is not defined by the paper. AirborneRule::kPureDynamic
// (the default) sets every y = 0: there is no ground reaction to stand in for, so the flight is
// ballistic and momentum is conserved, which is what a jump or a character knocked off its feet
// should do; tracking over the flight then rests on the joint tracker and on the take-off
// having been tracked. kFromRoot pretends the root stands on a virtual support
// (y = alpha^(k_root + 1), pelvis alpha): the clip's flight path is followed at the price of
// an unphysical pull in the air; use it for stylised leaps whose landing spot matters more.
//
// Overrides (scene file): a body with a non-NaN override gets that y (clamped to [0, 1]).
// Smoothing: SupportWeightFilter low-passes y with a first-order filter so a contact change
// (heel strike, toe off) ramps the forces over a few tens of milliseconds instead of stepping
// them by 8x in one physics step.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "tandem/anim/body_model.h"

namespace tandem::control {

enum class AirborneRule : std::uint8_t {
  kPureDynamic,  // no contact: y = 0 everywhere (ballistic flight, momentum conserved)
  kFromRoot,     // no contact: y = alpha^(k_root + 1), a virtual support under the root
};

struct SupportRuleParams {
  double alpha = 0.5;  // [0, 1] discount per body; 0: only supports, 1: y = 1 everywhere
  AirborneRule airborne = AirborneRule::kPureDynamic;
  // [s] >= 0 time constant of SupportWeightFilter; 0 turns smoothing off. 20 ms is short
  // against a 100-150 ms double-support phase, long against a 1 ms step.
  double smoothing_time = 0.02;
};

// The body parents of a body model (parent -1 for the root), the input of the functions below.
std::vector<int> BodyParents(const anim::BodyModel& model);

// k per body: the number of parent-child edges to the nearest body with in_contact set, or -1
// for every body when none is in contact. parents (nbodies) are body indices or -1 for roots
// (a forest is fine); in_contact is (nbodies).
std::vector<int> SupportDistances(std::span<const int> parents, std::span<const bool> in_contact);

// Eq. 8: writes y (nbodies) for the contact state. `overrides` is empty or (nbodies), NaN = use
// the rule. No smoothing: see SupportWeightFilter.
void SupportWeights(std::span<const int> parents, std::span<const bool> in_contact,
                    const SupportRuleParams& params, std::span<const double> overrides,
                    std::span<double> y);

// The same rule for a per-step loop: the body tree's adjacency, the scratch of its breadth-first
// search and the powers of alpha are kept, so Weights allocates nothing.
class SupportRule {
 public:
  explicit SupportRule(std::span<const int> parents);

  // Eq. 8 into y (nbodies), as SupportWeights.
  void Weights(std::span<const bool> in_contact, const SupportRuleParams& params,
               std::span<const double> overrides, std::span<double> y);
  // k per body into `k` (nbodies), as SupportDistances.
  void Distances(std::span<const bool> in_contact, std::span<int> k);

 private:
  template <typename IsSource>
  void Search(IsSource is_source, std::span<int> k);

  std::vector<int> parents_;
  std::vector<int> offsets_, neighbours_;  // adjacency, compressed rows
  std::vector<int> queue_, k_;
  std::vector<double> powers_;  // alpha^k for k = 0 .. nbodies
  double powers_alpha_ = -1;
};

// First-order low-pass of per-body weights: y += (1 - exp(-dt / T)) (y_target - y), exact for
// a piecewise-constant target. The first Update after construction or Reset takes the target
// as is. T = 0 passes the target through.
class SupportWeightFilter {
 public:
  explicit SupportWeightFilter(double time_constant = 0.02);

  // Advances by dt [s] > 0 towards `target` (nbodies), returns the filtered weights.
  std::span<const double> Update(std::span<const double> target, double dt);
  void Reset() { y_.clear(); }
  std::span<const double> weights() const { return y_; }

 private:
  double time_constant_;  // [s]
  std::vector<double> y_;
};

}  // namespace tandem::control
