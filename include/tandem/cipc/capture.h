// The two performers of a two-person capture as centre-of-mass trajectories: the input of the
// CIPC analysis (coupled-inverted-pendulum.txt, Section 4.1 and 4.4).
//
// Each performer's COM comes from the anthropometric segment model (anim/body_model.h), frame by
// frame, without a simulator; the fit uses its ground projection (x, y; Z is up).
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "tandem/anim/motion.h"
#include "tandem/core/error.h"
#include "tandem/core/math.h"

namespace tandem::cipc {

using Vec2 = Eigen::Vector2d;

struct PairCaptureOptions {
  double total_mass = 70.0;  // [kg] each performer's, for the segment model (COM is mass-free)
};

struct PairCapture {
  double frame_rate = 0;                          // [Hz] of both takes
  int num_frames = 0;                             // of both takes, >= 2
  std::array<std::string, 2> names;               // the two takes' names, for messages
  std::array<std::vector<Vec2>, 2> com;           // (num_frames) [m] ground-projected COM
  std::array<std::vector<double>, 2> com_height;  // (num_frames) [m] COM height above the floor
  std::array<double, 2> mean_com_height{};        // [m] over the take

  double duration() const { return (num_frames - 1) / frame_rate; }
};

// The COM trajectories of the two takes of one capture (same world frame, same clock). Fails
// with an Error naming the take and the reason if the takes differ in frame rate or length, are
// shorter than two frames, or a skeleton lacks the joints of the segment model.
Result<PairCapture> ExtractPairCapture(const anim::Motion& a, std::string_view name_a,
                                       const anim::Motion& b, std::string_view name_b,
                                       const PairCaptureOptions& options = {});

}  // namespace tandem::cipc
