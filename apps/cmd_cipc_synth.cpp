// tandem cipc synth model.json -o OUTDIR [--distance-offset D] [--turn-offset W]
//   [--no-online-opt] [--baseline stitch] [--horizon S] [--takes A.bvh B.bvh] [--json] [--quiet]
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cipc_model_file.h"
#include "tandem/cipc/motion_map.h"
#include "tandem/cipc/synth.h"
#include "tandem/io/bvh.h"
#include "tandem/io/file.h"
#include "tandem/io/gltf.h"

namespace tandem::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct SynthArgs {
  std::string model;
  std::string output;
  double distance_offset = 0;
  double turn_offset = 0;
  bool no_online_opt = false;
  std::string baseline;
  double horizon = cipc::PlannerOptions{}.horizon;
  std::vector<std::string> takes;
  bool json = false;
  bool quiet = false;
};

// model.json read and parsed (cipc::CipcModelFromJson); errors name the file and key
Result<ModelFile> ReadModelFile(const std::string& path) {
  auto text = io::ReadFile(path, std::size_t{1} << 30);
  if (!text) return text.error();
  return cipc::CipcModelFromJson(*text, path);
}

// The take files: --takes, else the absolute paths in the model, else the names relative to the
// model's folder, else relative to the working directory.
Result<std::array<std::string, 2>> ResolveTakes(const std::string& model,
                                                const std::vector<std::string>& takes,
                                                const ModelFile& m) {
  std::array<std::string, 2> out;
  for (int c = 0; c < 2; ++c) {
    std::vector<fs::path> tried;
    if (!takes.empty()) {
      tried.push_back(takes[c]);
    } else {
      if (!m.take_paths[c].empty()) tried.push_back(m.take_paths[c]);
      tried.push_back(fs::path(model).parent_path() / m.take_names[c]);
      tried.push_back(m.take_names[c]);
    }
    for (const fs::path& p : tried) {
      std::error_code ec;
      if (fs::is_regular_file(p, ec)) {
        out[c] = p.string();
        break;
      }
    }
    if (out[c].empty()) {
      std::string list;
      for (const fs::path& p : tried) list += (list.empty() ? "" : ", ") + p.string();
      return Error{.what = "cannot find the captured take",
                   .where = fmt::format("{}: takes[{}]", model, c),
                   .why = fmt::format("none of {} is a file; pass --takes A.bvh B.bvh", list)};
    }
  }
  return out;
}

// Checks that the takes are the ones the model was fitted to.
Status CheckTakesMatch(const ModelFile& m, const cipc::PairCapture& capture,
                       const std::array<std::string, 2>& paths) {
  const int n = static_cast<int>(m.captured_com[0].size());
  const std::string both = fmt::format("{} and {}", paths[0], paths[1]);
  const auto mismatch = [&](std::string why) {
    return Error{
        .what = "the takes do not match the CIPC model", .where = both, .why = std::move(why)};
  };
  if (std::abs(capture.frame_rate - m.reference.frame_rate) > 1e-6 * m.reference.frame_rate) {
    return mismatch(fmt::format("the takes run at {:.6g} Hz, the model at {:.6g} Hz",
                                capture.frame_rate, m.reference.frame_rate));
  }
  if (capture.num_frames != n) {
    return mismatch(fmt::format("the takes have {} frames, the model {}", capture.num_frames, n));
  }
  for (int c = 0; c < 2; ++c) {
    for (int k = 0; k < n; ++k) {
      const double e = (capture.com[c][k] - m.captured_com[c][k]).norm();
      if (!(e < 1e-3)) {
        return mismatch(
            fmt::format("the centre of mass of {} is {:.3f} m from the model's at "
                        "frame {}; the model was fitted to other takes",
                        paths[c], e, k));
      }
    }
  }
  return {};
}

std::string CsvNumber(double v) { return fmt::format("{:.6g}", v); }

}  // namespace

Result<CipcSession> LoadCipcSession(const std::string& model,
                                    const std::vector<std::string>& takes) {
  CipcSession out;
  auto file = ReadModelFile(model);
  if (!file) return file.error();
  out.file = std::move(*file);
  auto paths = ResolveTakes(model, takes, out.file);
  if (!paths) return paths.error();
  out.take_paths = *paths;
  for (int c = 0; c < 2; ++c) {
    auto clip = io::ReadBvh(out.take_paths[c]);
    if (!clip) return clip.error();
    out.clips[c] = std::move(*clip);
  }
  auto capture =
      cipc::ExtractPairCapture(out.clips[0].motion, out.take_paths[0], out.clips[1].motion,
                               out.take_paths[1], {.total_mass = out.file.total_mass});
  if (!capture) return capture.error();
  out.capture = std::move(*capture);
  if (auto st = CheckTakesMatch(out.file, out.capture, out.take_paths); !st) return st.error();
  out.reference = out.file.reference;
  out.reference.captured_distance.resize(out.capture.num_frames);
  for (int k = 0; k < out.capture.num_frames; ++k) {
    out.reference.captured_distance[k] = (out.capture.com[1][k] - out.capture.com[0][k]).norm();
  }
  return out;
}

namespace {

int RunSynth(const SynthArgs& args) {
  const bool progress = !args.quiet && !args.json && ::isatty(STDERR_FILENO);
  const bool stitch = args.baseline == "stitch";
  if (!args.baseline.empty() && !stitch) {
    return Fail(
        fmt::format("--baseline: \"{}\" is not a baseline (only \"stitch\")", args.baseline));
  }
  auto session = LoadCipcSession(args.model, args.takes);
  if (!session) return Fail(session.error().message());
  auto file = &session->file;
  auto paths = &session->take_paths;
  auto& clips = session->clips;
  auto capture = &session->capture;
  const cipc::CipcReference& reference = session->reference;
  const int n = capture->num_frames;

  const cipc::PlannerOptions options{.distance_offset = args.distance_offset,
                                     .turn_offset = args.turn_offset,
                                     .online_optimization = !args.no_online_opt,
                                     .horizon = args.horizon};
  // the reference coupled pendulums (no edits) give the frames the capture is attached to
  auto replay = cipc::InteractionPlanner::Create(reference, {.online_optimization = false});
  auto planner = cipc::InteractionPlanner::Create(reference, options);
  if (!replay) return Fail(replay.error().message());
  if (!planner) return Fail(planner.error().message());
  // for the summary's comparison: the other setting of the online optimization
  cipc::PlannerOptions other = options;
  other.online_optimization = !options.online_optimization;
  auto planner_other = cipc::InteractionPlanner::Create(reference, other);
  if (!planner_other) return Fail(planner_other.error().message());

  const cipc::MappingOptions mapping{.total_mass = file->total_mass};
  std::array<std::optional<cipc::CapturedCharacter>, 2> characters;
  for (int c = 0; c < 2; ++c) {
    auto ch = cipc::PrepareCharacter(clips[c].motion, (*paths)[c], mapping);
    if (!ch) return Fail(ch.error().message());
    characters[c] = std::move(*ch);
  }
  const cipc::MappingMode mode =
      stitch ? cipc::MappingMode::kStitch : cipc::MappingMode::kFootsteps;
  std::array<cipc::MotionMapper, 2> mappers{cipc::MotionMapper(*characters[0], mode, mapping),
                                            cipc::MotionMapper(*characters[1], mode, mapping)};
  std::array<cipc::MotionMapper, 2> stitchers{
      cipc::MotionMapper(*characters[0], cipc::MappingMode::kStitch, mapping),
      cipc::MotionMapper(*characters[1], cipc::MappingMode::kStitch, mapping)};

  // the reference trajectory must follow from the file's keyframes and start state
  double replay_error = 0;

  std::array<anim::Motion, 2> out;
  for (int c = 0; c < 2; ++c) {
    out[c].skeleton = clips[c].motion.skeleton;
    out[c].frame_rate = clips[c].motion.frame_rate;
  }
  std::string csv =
      "frame,time_s,distance_m,desired_distance_m,captured_distance_m,adjustment_m,"
      "foot_skate_a_m,foot_skate_b_m,lowest_foot_a_m,lowest_foot_b_m,ik_error_a_m,ik_error_b_m\n";
  double sum_sq = 0, sum_sq_other = 0;
  std::array<double, 2> skate_sum{}, stitch_skate_sum{};
  std::array<long, 2> contact_frames{};
  double lowest = 1e9;
  double max_ik_error = 0;
  double max_foot_jump = 0;  // largest per-frame foot step beyond the captured foot's
  double busy_seconds = 0;
  std::array<std::array<Vec3, 2>, 2> last_foot, last_stitch_foot;
  for (auto* feet : {&last_foot, &last_stitch_foot}) {
    for (auto& c : *feet) c.fill(Vec3::Zero());
  }
  int last_percent = -1;
  for (int f = 0; f < n; ++f) {
    const auto tick = std::chrono::steady_clock::now();
    if (f > 0) {
      replay->Step();
      planner->Step();
    }
    const cipc::PlannedFrame& ref = replay->current();
    const cipc::PlannedFrame& plan = planner->current();
    const auto ref_frames = cipc::MakePendulumFrames(reference.model, ref.state);
    const auto plan_frames = cipc::MakePendulumFrames(reference.model, plan.state);
    std::array<cipc::MappedFrame, 2> mapped;
    for (int c = 0; c < 2; ++c) mapped[c] = mappers[c].Map(f, ref_frames[c], plan_frames[c]);
    busy_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - tick).count();

    // comparisons, outside the timed part
    if (f > 0) planner_other->Step();
    const double e_other =
        planner_other->current().distance - planner_other->current().desired_distance;
    sum_sq_other += e_other * e_other;
    for (int c = 0; c < 2; ++c) {
      replay_error = std::max(replay_error, (ref.com[c] - file->pendulum_com[c][f]).norm());
    }

    const double e = plan.distance - plan.desired_distance;
    sum_sq += e * e;
    std::array<double, 2> skate{};
    for (int c = 0; c < 2; ++c) {
      const cipc::MappedFrame stitched =
          stitch ? mapped[c] : stitchers[c].Map(f, ref_frames[c], plan_frames[c]);
      for (int k = 0; k < 2; ++k) {
        const bool held = f > 0 && characters[c]->contact[k][f] && characters[c]->contact[k][f - 1];
        if (held) {
          const double travel = (mapped[c].foot_w[k] - last_foot[c][k]).head<2>().norm();
          skate[c] += travel;
          skate_sum[c] += travel;
          stitch_skate_sum[c] += (stitched.foot_w[k] - last_stitch_foot[c][k]).head<2>().norm();
          ++contact_frames[c];
        }
        if (f > 0) {
          const int j = characters[c]->foot_joint[k];
          const double captured = (characters[c]->joint_w(f, j).translation -
                                   characters[c]->joint_w(f - 1, j).translation)
                                      .norm();
          max_foot_jump =
              std::max(max_foot_jump, (mapped[c].foot_w[k] - last_foot[c][k]).norm() - captured);
        }
        last_foot[c][k] = mapped[c].foot_w[k];
        last_stitch_foot[c][k] = stitched.foot_w[k];
      }
      lowest = std::min(lowest, mapped[c].lowest_foot_above_floor);
      max_ik_error = std::max(max_ik_error, mapped[c].ik_error);
      out[c].AppendFrame(mapped[c].pose);
    }
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n", f,
                       CsvNumber(f / reference.frame_rate), CsvNumber(plan.distance),
                       CsvNumber(plan.desired_distance), CsvNumber(reference.captured_distance[f]),
                       CsvNumber(plan.adjustment), CsvNumber(skate[0]), CsvNumber(skate[1]),
                       CsvNumber(mapped[0].lowest_foot_above_floor),
                       CsvNumber(mapped[1].lowest_foot_above_floor), CsvNumber(mapped[0].ik_error),
                       CsvNumber(mapped[1].ik_error));
    const int percent = static_cast<int>(100.0 * (f + 1) / n);
    if (progress && percent != last_percent) {
      std::fprintf(stderr, "\rsynthesizing: %3d%% (%.2f of %.2f s)", percent,
                   f / reference.frame_rate, capture->duration());
      last_percent = percent;
    }
  }
  if (progress) std::fprintf(stderr, "\n");
  if (!(replay_error < 1e-4)) {
    return Fail(
        Error{.what = "cannot read the CIPC model",
              .where = args.model + ": reference",
              .why = fmt::format("the pendulum COMs do not follow from the keyframes and the "
                                 "start state (off by {:.3g} m); the file was edited or "
                                 "written by another version",
                                 replay_error)}
            .message());
  }

  std::error_code ec;
  fs::create_directories(args.output, ec);
  if (ec) {
    return Fail(fmt::format("cannot create the output folder {}: {}", args.output, ec.message()));
  }
  const fs::path dir(args.output);
  const std::array<std::string, 2> stems{"character_a", "character_b"};
  for (int c = 0; c < 2; ++c) {
    // the original skeleton in the original length unit
    if (auto st = io::WriteBvh(out[c], dir / (stems[c] + ".bvh"), {.scale = clips[c].info.scale});
        !st) {
      return Fail(st.error().message());
    }
    if (auto st = io::WriteGlb(out[c], dir / (stems[c] + ".glb"), {.animation_name = stems[c]});
        !st) {
      return Fail(st.error().message());
    }
  }
  const auto mean = [](const std::array<double, 2>& sum, const std::array<long, 2>& count) {
    const long total = count[0] + count[1];
    return total > 0 ? (sum[0] + sum[1]) / total : 0.0;
  };
  const double distance_rms = std::sqrt(sum_sq / n);
  const double distance_rms_other = std::sqrt(sum_sq_other / n);
  const double foot_skate = mean(skate_sum, contact_frames);
  const double stitch_skate = mean(stitch_skate_sum, contact_frames);
  const double ms_per_frame = 1e3 * busy_seconds / n;
  const json summary{{"model", args.model},
                     {"takes", *paths},
                     {"output", args.output},
                     {"frames", n},
                     {"duration_s", capture->duration()},
                     {"distance_offset_m", args.distance_offset},
                     {"turn_offset_rad_s", args.turn_offset},
                     {"online_optimization", options.online_optimization},
                     {"horizon_s", options.horizon},
                     {"baseline", stitch ? "stitch" : "none"},
                     {"distance_rms_m", distance_rms},
                     {options.online_optimization ? "distance_rms_without_online_opt_m"
                                                  : "distance_rms_with_online_opt_m",
                      distance_rms_other},
                     {"foot_skate_m", foot_skate},
                     {"foot_skate_per_character_m",
                      {contact_frames[0] ? skate_sum[0] / contact_frames[0] : 0.0,
                       contact_frames[1] ? skate_sum[1] / contact_frames[1] : 0.0}},
                     {"foot_skate_stitch_m", stitch_skate},
                     {"contact_foot_frames", contact_frames[0] + contact_frames[1]},
                     {"lowest_foot_above_floor_m", lowest},
                     {"max_ik_error_m", max_ik_error},
                     {"max_foot_jump_m", max_foot_jump},
                     {"ms_per_frame", ms_per_frame},
                     {"files",
                      {stems[0] + ".bvh", stems[1] + ".bvh", stems[0] + ".glb", stems[1] + ".glb",
                       "metrics.csv", "summary.json"}}};
  if (auto st = io::WriteFileAtomic(dir / "metrics.csv", csv); !st)
    return Fail(st.error().message());
  if (auto st = io::WriteFileAtomic(dir / "summary.json", summary.dump(2) + "\n"); !st) {
    return Fail(st.error().message());
  }
  if (args.json) {
    std::printf("%s\n", summary.dump(2).c_str());
    return 0;
  }
  std::printf(
      "distance RMS %.2f cm to the captured distance %+.2f m (%.2f cm %s the online "
      "optimization)\n",
      100 * distance_rms, args.distance_offset, 100 * distance_rms_other,
      options.online_optimization ? "without" : "with");
  std::printf(
      "foot skate %.2f mm per contact frame (stitching: %.2f mm); lowest foot %.2f cm "
      "above the floor\n",
      1e3 * foot_skate, 1e3 * stitch_skate, 100 * lowest);
  std::printf("%d frames, %.3f ms per frame for both characters; wrote %s\n", n, ms_per_frame,
              args.output.c_str());
  return 0;
}

}  // namespace

CommandRunner AddCipcSynthSubcommand(CLI::App& cipc) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* synth = cipc.add_subcommand(
      "synth", "Edit a two-person capture through its fitted CIPC and write both characters");
  synth->add_option("model", args->model, "model.json of tandem cipc analyze")->required();
  synth->add_option("-o,--output", args->output, "output folder")->required();
  synth->add_option("--distance-offset", args->distance_offset,
                    "D [m] added to the desired distance (Section 6)");
  synth->add_option("--turn-offset", args->turn_offset,
                    "W [rad/s] added to |desired angular velocity| (Section 6)");
  synth->add_flag("--no-online-opt", args->no_online_opt, "Turn off the Eq. 7 optimization");
  synth->add_option("--baseline", args->baseline,
                    "stitch: captured motion moved by the new root only (Fig. 10a)");
  synth->add_option("--horizon", args->horizon, "Eq. 7 look-ahead [s]")->check(CLI::PositiveNumber);
  synth->add_option("--takes", args->takes, "The two BVH takes (default: the model's)")
      ->expected(2);
  synth->add_flag("--json", args->json, "Print the summary as JSON");
  synth->add_flag("--quiet", args->quiet, "No progress line");
  return [args] { return RunSynth(*args); };
}

}  // namespace tandem::apps
