// Interaction parameter estimation (coupled-inverted-pendulum.txt, Section 4.4, Eq. 6 and Fig. 7):
// the keyframed interaction parameters that make the CIPC's pendulum COMs follow the captured
// COMs of both performers, ground-projected.
//
//   {d̂}, {θ̂̇} = argmin Σ_k ‖project(x^c_k − x^p_k)‖²                                  (Eq. 6)
//
// Keyframes every `keyframe_interval` (0.2 s) hold, per character, the desired distance d̂, the
// desired angular velocity θ̂̇ and the feed-forward terms k2, k4; parameters between keyframes are
// linear in time. The feed-forward terms and the starting d̂, θ̂̇ come from the capture (its COM
// velocity in its own local frame, averaged over each keyframe's interval; Fig. 4a). The
// optimizer then moves d̂ and θ̂̇ (the unknowns of Eq. 6; k2 and k4 would only duplicate them,
// since α depends on k1 d̂ + k2 alone) by the multi-stage scheme of Fig. 7: stage f optimizes
// keyframes f .. f+stage_keyframes−1 and scores the frames up to keyframe f+window_keyframes,
// simulated from the saved state of the last frozen keyframe and warm-started from the previous
// stage. The solver is Ceres (Levenberg-Marquardt on the per-frame COM residuals, central
// differences through the simulation); see docs/cipc.md for why.
#pragma once

#include <array>
#include <functional>
#include <vector>

#include "tandem/cipc/capture.h"
#include "tandem/cipc/cipc.h"
#include "tandem/core/error.h"

namespace tandem::cipc {

struct FitOptions {
  double keyframe_interval = 0.2;  // [s] > 0, between keyframes (the paper's 12 frames at 60 Hz)
  int stage_keyframes = 3;         // >= 1, keyframes optimized per stage (Fig. 7: 3)
  int window_keyframes = 5;        // >= stage_keyframes, keyframes scored per stage (Fig. 7: 5)
  int max_iterations = 25;         // >= 1, Levenberg-Marquardt iterations per stage
  // weight of the pull towards the capture-derived starting values, per unit of d̂ [m] and
  // θ̂̇ [rad/s]; keeps keyframes near the end of the take (that barely move the COMs) in place
  double regularization = 0.01;
  // [m/rad] weight of the pendulums' lean angles in the residuals: keeps a stage from leaving a
  // pendulum close to falling, which no later stage could recover from
  double lean_weight = 0.03;
  bool optimize = true;  // false: keep the capture-derived keyframes (the paper's Fig. 4a)
};

struct CipcKeyframe {
  double time = 0;                          // [s] from the first frame
  std::array<InteractionParams, 2> params;  // per character
};

struct CipcFit {
  CipcModel model;                      // the pendulums and gains the fit used
  std::vector<CipcKeyframe> keyframes;  // every keyframe_interval, the last at or after the end
  std::vector<CipcState> states;        // (num_frames) the reference coupled pendulum trajectory
  std::array<std::vector<Vec2>, 2> pendulum_com;  // (num_frames) [m] ground-projected
  std::array<double, 2> com_rms_m{};              // [m] RMS ‖x^c − x^p‖ per character
  std::array<double, 2> com_max_m{};              // [m] largest ‖x^c − x^p‖ per character
  std::array<double, 2> initial_com_rms_m{};      // [m] with the capture-derived keyframes
  double fit_seconds = 0;                         // wall time of the fit
  double fit_cpu_seconds = 0;  // CPU time of the calling thread (the fit uses one core)
  double realtime_factor = 0;  // captured duration / fit_seconds
  int stages = 0;
  long simulated_frames = 0;  // pendulum-pair steps simulated in total (cost measure)
};

// Called after each stage with (stages done, stages in total).
using FitProgress = std::function<void(int, int)>;

// Fits the CIPC to a capture. Fails if the options are out of range.
Result<CipcFit> FitCipc(const PairCapture& capture, const CipcModel& model,
                        const FitOptions& options = {}, const FitProgress& progress = {});

// The CIPC spec for a capture: each pendulum's length is its performer's mean COM height, its
// mass the performer's (pendulum_mass_fraction on the point mass, the rest on the cart).
CipcSpec DefaultCipcSpec(const PairCapture& capture, double total_mass = 70.0,
                         double pendulum_mass_fraction = 6.0 / 7.0);

// The parameters at time t [s]: linear between keyframes, held before the first and after the
// last.
std::array<InteractionParams, 2> SampleKeyframes(const std::vector<CipcKeyframe>& keyframes,
                                                 double t);

}  // namespace tandem::cipc
