// Interaction planning (coupled-inverted-pendulum.txt, Section 5.1, Eq. 7): a new coupled
// pendulum trajectory from the fitted keyframes and the user's edits, with the online
// distance-keeping optimization, one frame at a time.
//
// The user's edits follow Section 6: d̂ ← d̂ + D for both characters, and θ̂̇ ← θ̂̇ + sign(θ̂̇) W
// (the turning is exaggerated in whichever direction it goes). Both are applied to the keyframes,
// and the edited keyframes are interpolated: editing the interpolated θ̂̇ instead would jump by
// 2W wherever it crosses zero between two keyframes.
//
// Editing moves the pair out of the captured context; the online optimization (Eq. 7) then
// chooses, at every frame i, an offset Δd̂_i of both characters' desired distance so that the
// distance the CIPC will have over the next K frames (the `horizon`; the paper's 0.2 s, 0.4 s
// here, see PlannerOptions) follows the captured distance plus D:
//
//   Δd̂_i = argmin_Δ Σ_{i < k ≤ i+K} (d^c_k + D − d^p_k(Δ))² + (λ Δ)²                  (Eq. 7)
//
// d^p_k(Δ) is predicted by simulating the CIPC forward from its current state with Δ held over
// the horizon. The problem is one-dimensional and nearly linear in Δ, so one Gauss-Newton step
// (the derivative by a forward difference: two predictions per frame) solves it; the previous
// frame's Δ is only the linearization point. λ (our addition) keeps Δ finite where the horizon
// barely sees the distance respond.
#pragma once

#include <array>
#include <vector>

#include "tandem/cipc/cipc.h"
#include "tandem/cipc/fit.h"
#include "tandem/core/error.h"

namespace tandem::cipc {

// What synthesis needs from the analysis: the CIPC, its keyframes, its start state and the
// captured distance between the performers.
struct CipcReference {
  CipcModel model;
  std::vector<CipcKeyframe> keyframes;    // non-empty, increasing times
  double frame_rate = 0;                  // [Hz] of the capture, > 0
  std::vector<double> captured_distance;  // (num_frames >= 2) [m] d^c between the captured COMs
  CipcState start;                        // the reference trajectory's first state

  int num_frames() const { return static_cast<int>(captured_distance.size()); }
};

// The reference of a fit: its model, keyframes and first state, and the capture's distances.
CipcReference MakeCipcReference(const PairCapture& capture, const CipcFit& fit);

struct PlannerOptions {
  double distance_offset = 0;       // D [m], added to both characters' d̂ and to the target
  double turn_offset = 0;           // W [rad/s], added to |θ̂̇| of both characters
  bool online_optimization = true;  // Eq. 7
  // [s] > 0: Eq. 7's look-ahead (K frames). The paper's 0.2 s makes the loop unstable here: the
  // distance answers a change of d̂ only after the balance loop's lag (about 0.15 s), so a 0.2 s
  // window sees little of it and the step overshoots (docs/cipc.md, "Synthesis")
  double horizon = 0.4;
  double regularization = 0.05;  // λ >= 0 on Δd̂ in Eq. 7 [1]
  double max_adjustment = 1.0;   // [m] >= 0: bound on |Δd̂|
};

// Fails with an Error naming the option if one is out of range.
Status ValidatePlannerOptions(const PlannerOptions& options);

// The planned coupled pendulums at one frame.
struct PlannedFrame {
  int frame = 0;                      // capture frame index (time = frame / frame_rate)
  CipcState state;                    // the pendulums at this frame
  std::array<Vec2, 2> com{};          // [m] ground-projected pendulum COMs
  std::array<LocalFrame, 2> local{};  // Eq. 1 from the two COMs
  double distance = 0;                // d^p [m] between the pendulum COMs
  double desired_distance = 0;        // d^c + D [m], the target of Eq. 7
  // Δd̂ [m] and the edited, adjusted parameters of the step that led to this frame (frame 0: 0
  // and the unset defaults)
  double adjustment = 0;
  std::array<InteractionParams, 2> params{};
};

// Interaction planning as a stepper, so a live loop can advance it frame by frame and change the
// offsets between frames. Past the capture's last frame the last keyframe and the last captured
// distance hold; from one horizon before it, Δd̂ is held (the targets ahead are unknown).
class InteractionPlanner {
 public:
  // Fails if the options are out of range or the reference is incomplete.
  static Result<InteractionPlanner> Create(CipcReference reference, const PlannerOptions& options);

  // The current frame (frame 0, the reference's start state, before the first Step).
  const PlannedFrame& current() const { return current_; }
  // Advances the pendulums by one capture frame; returns the new current frame.
  const PlannedFrame& Step();
  // New offsets, from the next Step on (a user steering one character, Section 6).
  void SetOffsets(double distance_offset, double turn_offset);

  const CipcReference& reference() const { return reference_; }
  const PlannerOptions& options() const { return options_; }

 private:
  InteractionPlanner(CipcReference reference, const PlannerOptions& options);
  void EditKeyframes();
  std::array<InteractionParams, 2> ParamsAt(int frame, double adjustment) const;
  double Target(int frame) const;
  void Describe(PlannedFrame& f) const;
  // residuals of Eq. 7 from the current state with Δ held over the horizon
  void Predict(double adjustment, std::vector<double>& residuals) const;
  double Optimize();

  CipcReference reference_;
  PlannerOptions options_;
  std::vector<CipcKeyframe> edited_;  // the keyframes with the user's offsets
  double dt_ = 0;
  int horizon_frames_ = 1;
  PlannedFrame current_;
  double last_adjustment_ = 0;
  mutable std::vector<double> r0_, r1_;
};

struct PlanResult {
  std::vector<PlannedFrame> frames;  // (num_frames)
  double distance_rms_m = 0;         // RMS (d^p − (d^c + D)) over the frames
  double max_lean_rad = 0;           // largest |φ| of any pendulum
};

// Plans the whole capture length with an InteractionPlanner. Fails, naming the frame, if a
// pendulum falls (lean beyond 90 degrees; only the exact dynamics can get there) or diverges.
Result<PlanResult> PlanInteraction(const CipcReference& reference, const PlannerOptions& options);

}  // namespace tandem::cipc
