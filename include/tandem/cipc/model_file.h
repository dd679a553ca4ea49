// model.json of `tandem cipc analyze` (docs/cipc.md, "model.json"), written and read back: what
// synthesis and `tandem serve --cipc` start from. Text in and out; the files stay in apps.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "tandem/cipc/capture.h"
#include "tandem/cipc/fit.h"
#include "tandem/cipc/synth.h"
#include "tandem/core/error.h"

namespace tandem::cipc {

// 2: linear pendulum dynamics, start_state, lqr_weights and absolute take_paths (synthesis).
// Version 1 files simulated the exact pendulum and cannot be replayed by this version.
inline constexpr int kCipcModelVersion = 2;

// What synthesis reads from model.json.
struct CipcModelFile {
  CipcReference reference;  // without the captured distance (that comes from the takes)
  std::array<std::string, 2> take_names;
  std::array<std::string, 2> take_paths;  // absolute, as analyze wrote them ("" if absent)
  double total_mass = 70;                 // [kg] > 0
  // (num_frames) [m] ground-projected COMs of each take and of the fitted pendulums
  std::array<std::vector<Vec2>, 2> captured_com;
  std::array<std::vector<Vec2>, 2> pendulum_com;
};

// model.json's text for a fit of `capture` (docs/cipc.md, "model.json"): the CIPC, its
// keyframes, the reference coupled pendulum trajectory, the fit's options and figures, and the
// takes' absolute paths.
std::string CipcModelToJson(const PairCapture& capture, const CipcFit& fit,
                            const FitOptions& options, const models::BalanceWeights& weights,
                            double total_mass, const std::array<std::string, 2>& take_paths);

// Parses a model file's text. Every number is finite; the LQR gains are those of the file's own
// pendulums and weights; keyframe times increase; both COM tracks have num_frames points.
// Errors name `source` and the key (for example "model.json: keyframes[3].time_s").
Result<CipcModelFile> CipcModelFromJson(std::string_view text, std::string_view source);

}  // namespace tandem::cipc
