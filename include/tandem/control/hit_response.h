// Hit response (ours, not the paper's): a body struck by an object or another character goes
// limp for a moment and regains its strength over recovery_time.
//
// The support rule of Eq. 8 makes the bodies far from the ground compliant in their Cartesian
// servo, but the joint tracker of Eq. 7 is not scaled by y, and it holds the upper body to the
// pelvis. Measured on a Bandai walk at alpha = 0.5, a 1 kg ball at 6 m/s moves the chest by
// 1.6 cm with the rule alone (docs/kd-control.md): the character shrugs off a blow that should
// rock it. PuppetMaster and Unreal's physical animation solve this the same way: on impact they
// lower the pin and muscle weights near the hit and blend them back.
//
// Per body, the impulse received from dynamic objects and other characters is accumulated with
// a short leak (impulse_window); its excess over min_impulse, as a share of full_impulse -
// min_impulse, is the relaxation r of the hit body, spread to the others as r spread^k (k the
// edges of the body tree between them). r falls back to 0 linearly over recovery_time. The
// controller multiplies both the body's y and its joint tracker torque by
//   gain_scale = 1 - (1 - relaxed_gain) r.
//
// Usage:
//   HitResponse hits(parents, params);
//   each step: hits.Update(impulses, dt);   // impulses [N s] per body this step
//              y_b *= hits.gain_scale()[b];
#pragma once

#include <span>
#include <vector>

namespace tandem::control {

struct HitResponseParams {
  bool enabled = true;
  double min_impulse = 1.0;      // [N s] >= 0, below this a contact is a touch, not a hit
  double full_impulse = 5.0;     // [N s] > min_impulse, this much relaxes the hit body fully
  double impulse_window = 0.05;  // [s] > 0, leak time constant of the accumulated impulse
  double relaxed_gain = 0.05;    // [0, 1] gain scale at full relaxation
  double spread = 0.9;           // [0, 1] relaxation factor per body away from the hit
  double recovery_time = 0.6;    // [s] > 0, from full relaxation back to full gains
};

class HitResponse {
 public:
  // `parents` (nbodies): body parents, -1 for the root (BodyParents).
  HitResponse(std::span<const int> parents, const HitResponseParams& params);

  // Advances by dt [s] > 0 with the impulses [N s] each body received from hits this step
  // (nbodies, >= 0).
  void Update(std::span<const double> impulses, double dt);

  // (nbodies) in [relaxed_gain, 1]: the multiplier of each body's y and joint torque.
  std::span<const double> gain_scale() const { return gain_scale_; }
  // (nbodies) in [0, 1]: the current relaxation.
  std::span<const double> relaxation() const { return relaxation_; }

 private:
  HitResponseParams params_;
  std::vector<std::vector<int>> distances_;  // (nbodies x nbodies) tree edges between bodies
  std::vector<double> accumulated_;          // (nbodies) [N s] leaky impulse sum
  std::vector<double> relaxation_;           // (nbodies)
  std::vector<double> gain_scale_;           // (nbodies)
};

}  // namespace tandem::control
