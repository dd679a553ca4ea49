// libFuzzer target for the CIPC model reader (model.json of `tandem cipc analyze`, read by
// `tandem cipc synth` and `tandem serve --cipc`).
//
// A model file comes from the user, so any bytes must give either a model or a tandem::Error
// with a reason, never a crash. A model that reads must hold what CipcModelFromJson promises
// (finite numbers, increasing keyframes, one COM per frame for both tracks), and planning from
// it must run: a few frames of InteractionPlanner with Eq. 7's optimization, which either gives
// finite pendulums or is the file's numbers diverging, never undefined behaviour.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "check.h"
#include "tandem/cipc/model_file.h"
#include "tandem/cipc/synth.h"

namespace {

using tandem::fuzz::Check;
using tandem::fuzz::Refused;

namespace cipc = tandem::cipc;

bool Finite(const cipc::Vec2& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto file = cipc::CipcModelFromJson(text, "fuzz.json");
  if (Refused(file, "CipcModelFromJson")) return 0;
  const cipc::CipcReference& reference = file->reference;
  Check(reference.frame_rate > 0 && std::isfinite(reference.frame_rate), "frame rate");
  Check(file->total_mass > 0 && std::isfinite(file->total_mass), "total mass");
  Check(!reference.keyframes.empty(), "no keyframes");
  for (std::size_t k = 0; k < reference.keyframes.size(); ++k) {
    const cipc::CipcKeyframe& key = reference.keyframes[k];
    Check(std::isfinite(key.time), "keyframe time not finite");
    if (k) Check(key.time > reference.keyframes[k - 1].time, "keyframe times do not increase");
    for (const cipc::InteractionParams& p : key.params) {
      Check(std::isfinite(p.desired_distance) && std::isfinite(p.desired_angular_velocity) &&
                std::isfinite(p.feedforward_forward) && std::isfinite(p.feedforward_lateral),
            "keyframe parameter not finite");
    }
  }
  const std::size_t n = file->captured_com[0].size();
  Check(n >= 2, "fewer than two frames");
  for (int c = 0; c < 2; ++c) {
    Check(file->captured_com[c].size() == n && file->pendulum_com[c].size() == n,
          "COM tracks of different lengths");
    for (std::size_t k = 0; k < n; ++k) {
      Check(Finite(file->captured_com[c][k]) && Finite(file->pendulum_com[c][k]), "COM not finite");
    }
  }

  // planning from the file, as synthesis does with the takes' distances
  cipc::CipcReference planned = reference;
  for (std::size_t k = 0; k < n; ++k) {
    planned.captured_distance.push_back(
        (file->captured_com[1][k] - file->captured_com[0][k]).norm());
  }
  auto planner = cipc::InteractionPlanner::Create(std::move(planned), {});
  if (Refused(planner, "InteractionPlanner::Create")) return 0;
  for (std::size_t k = 0; k < std::min<std::size_t>(n, 8); ++k) planner->Step();
  return 0;
}
