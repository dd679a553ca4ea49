// tandem info FILE.bvh [--json] [--scale S]: what a capture file holds.
#include <fmt/format.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.h"
#include "tandem/anim/body_model.h"
#include "tandem/anim/kinematics.h"
#include "tandem/control/simulation.h"
#include "tandem/io/bvh.h"

namespace tandem::apps {
namespace {

struct InfoArgs {
  std::string file;
  bool json = false;
  double scale = 0;  // 0: detect
};

nlohmann::json Vec(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

int RunInfo(const InfoArgs& args) {
  io::BvhReadOptions options;
  if (args.scale != 0) options.scale = args.scale;
  auto clip = io::ReadBvh(args.file, options);
  if (!clip) return Fail(clip.error().message());
  const anim::Motion& m = clip->motion;
  const io::BvhInfo& info = clip->info;
  const anim::Bounds bounds = anim::MotionBounds(m);
  const double height = info.rest_height_file_units * info.scale;
  // what simulating it would do to it (control::PrepareCharacter): the leading pasted-on pose
  // dropped, the floor found with the body model's feet and levelled, the resting feet planted;
  // rigs it cannot map have no body and no floor
  auto prepared = control::PrepareCharacter("capture", m);
  const control::CapturePreparation* prep = prepared ? &prepared->preparation : nullptr;
  const auto body = prepared ? Result<anim::BodyModel>(prepared->body)
                             : Result<anim::BodyModel>(prepared.error());
  const int end_sites =
      static_cast<int>(std::count_if(m.skeleton.end_sites.begin(), m.skeleton.end_sites.end(),
                                     [](const auto& e) { return e.has_value(); }));

  if (args.json) {
    nlohmann::json j;
    j["file"] = args.file;
    j["joints"] = m.num_joints();
    j["joint_names"] = m.skeleton.names;
    j["end_sites"] = end_sites;
    j["dof"] = m.skeleton.num_channels();
    j["frames"] = m.num_frames;
    j["frame_rate"] = m.frame_rate;
    j["frame_time"] = info.frame_time;
    j["duration"] = m.duration();
    j["unit"] = io::LengthUnitName(info.unit);
    j["scale"] = info.scale;
    j["scale_from_user"] = info.scale_from_user;
    j["standing_height_m"] = height;
    j["bounds_min_m"] = Vec(bounds.min);
    j["bounds_max_m"] = Vec(bounds.max);
    j["floor_height_m"] = prep ? nlohmann::json(prep->floor.height) : nlohmann::json(nullptr);
    j["floor_tilt_deg"] =
        prep ? nlohmann::json(prep->floor.tilt * 180 / kPi) : nlohmann::json(nullptr);
    j["leading_frames"] = prep ? nlohmann::json(prep->leading_frames) : nlohmann::json(nullptr);
    j["planted_max_m"] =
        prep ? nlohmann::json(prep->planting.max_correction) : nlohmann::json(nullptr);
    j["swing_lift_max_m"] =
        prep ? nlohmann::json(prep->planting.max_swing_lift) : nlohmann::json(nullptr);
    j["body_model"] = body ? nlohmann::json(body->num_bodies()) : nlohmann::json(body.error().why);
    j["warnings"] = info.warnings;
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("%s\n", args.file.c_str());
  std::printf("  joints          %d (%d end sites), root '%s'\n", m.num_joints(), end_sites,
              m.skeleton.names[0].c_str());
  std::printf("  dof             %d channels per frame\n", m.skeleton.num_channels());
  std::printf("  frames          %d at %.4g fps (frame time %.9g s)\n", m.num_frames, m.frame_rate,
              info.frame_time);
  std::printf("  duration        %.3f s\n", m.duration());
  std::printf("  unit            %s (%.6g m per unit%s)\n",
              std::string(io::LengthUnitName(info.unit)).c_str(), info.scale,
              info.scale_from_user ? ", from --scale" : ", detected from standing height");
  std::printf("  standing height %.3f m\n", height);
  std::printf("  bounds (Z up)   x %.3f..%.3f  y %.3f..%.3f  z %.3f..%.3f m\n", bounds.min.x(),
              bounds.max.x(), bounds.min.y(), bounds.max.y(), bounds.min.z(), bounds.max.z());
  if (prep) {
    if (prep->leading_frames > 0) {
      std::printf("  leading pose    %d frames (%.3f s) pasted on before the motion, skipped\n",
                  prep->leading_frames, prep->leading_time);
    }
    std::printf(
        "  floor           %.3f m, tilted %.2f deg (where the feet rest; simulation "
        "levels it to z = 0)\n",
        prep->floor.height, prep->floor.tilt * 180 / kPi);
    std::printf("  feet planted    by up to %.1f cm on %d + %d resting frames\n",
                100 * prep->planting.max_correction, prep->planting.stance_frames[0],
                prep->planting.stance_frames[1]);
    std::printf("  swings lifted   by up to %.1f cm on %d + %d frames (to clear the floor)\n",
                100 * prep->planting.max_swing_lift, prep->planting.lifted_swing_frames[0],
                prep->planting.lifted_swing_frames[1]);
    std::printf("  body model      %d bodies\n", body->num_bodies());
  } else {
    std::printf("  body model      none: %s\n", body.error().why.c_str());
  }
  for (const std::string& w : info.warnings) std::printf("  warning         %s\n", w.c_str());
  return 0;
}

}  // namespace

CommandRunner AddInfoCommand(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand("info", "Show what a BVH capture file holds");
  cmd->add_option("file", args->file, "BVH file")->required();
  cmd->add_flag("--json", args->json, "Print machine-readable JSON (keys in docs/cli.md)");
  cmd->add_option("--scale", args->scale, "Metres per file unit (overrides unit detection)")
      ->check(CLI::PositiveNumber);
  return [args] { return RunInfo(*args); };
}

}  // namespace tandem::apps
