// tandem convert IN.bvh OUT.(bvh|glb) [--fps F] [--range START:END] [--scale S] [--json]
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "tandem/anim/sampling.h"
#include "tandem/io/bvh.h"
#include "tandem/io/gltf.h"

namespace tandem::apps {
namespace {

struct ConvertArgs {
  std::string input;
  std::string output;
  double fps = 0;     // 0: keep
  std::string range;  // "START:END" [s], either side may be empty
  double scale = 0;   // 0: detect
  bool json = false;
};

// Parses "START:END" in seconds; an empty side means the clip's start or end.
bool ParseRange(const std::string& text, double duration, double& start, double& end,
                std::string& why) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    why = fmt::format("--range '{}' must be START:END in seconds", text);
    return false;
  }
  auto parse = [&](std::string_view s, double fallback, double& out) {
    if (s.empty()) {
      out = fallback;
      return true;
    }
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(out);
  };
  const std::string_view sv(text);
  if (!parse(sv.substr(0, colon), 0.0, start) || !parse(sv.substr(colon + 1), duration, end)) {
    why = fmt::format("--range '{}' must be START:END in seconds", text);
    return false;
  }
  if (start < 0 || end < start) {
    why = fmt::format("--range {}:{} must have 0 <= START <= END", start, end);
    return false;
  }
  if (start > duration + 1e-9) {
    why = fmt::format("--range starts at {} s, after the clip's end at {:.3f} s", start, duration);
    return false;
  }
  return true;
}

int RunConvert(const ConvertArgs& args) {
  const std::filesystem::path out_path(args.output);
  const std::string ext = out_path.extension().string();
  if (ext != ".bvh" && ext != ".glb") {
    return Fail(fmt::format("{}: output must end in .bvh or .glb, not '{}'", args.output, ext));
  }
  io::BvhReadOptions options;
  if (args.scale != 0) options.scale = args.scale;
  auto clip = io::ReadBvh(args.input, options);
  if (!clip) return Fail(clip.error().message());
  anim::Motion motion = std::move(clip->motion);

  if (!args.range.empty()) {
    double start = 0, end = 0;
    std::string why;
    if (!ParseRange(args.range, motion.duration(), start, end, why)) return Fail(why);
    motion = anim::ExtractRange(motion, start, end);
  }
  if (args.fps != 0) motion = anim::ResampleMotion(motion, args.fps);

  Status written =
      ext == ".bvh" ? io::WriteBvh(motion, out_path, io::BvhWriteOptions{.scale = clip->info.scale})
                    : io::WriteGlb(motion, out_path);
  if (!written) return Fail(written.error().message());

  if (args.json) {
    nlohmann::json j{{"input", args.input},
                     {"output", args.output},
                     {"format", ext.substr(1)},
                     {"frames", motion.num_frames},
                     {"frame_rate", motion.frame_rate},
                     {"duration", motion.duration()},
                     {"joints", motion.num_joints()}};
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("wrote %s (%d frames at %.4g fps, %.3f s)\n", args.output.c_str(),
                motion.num_frames, motion.frame_rate, motion.duration());
  }
  return 0;
}

}  // namespace

CommandRunner AddConvertCommand(CLI::App& app) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert a BVH capture to BVH or glTF (.glb)");
  cmd->add_option("input", args->input, "BVH file to read")->required();
  cmd->add_option("output", args->output, "Output file: .bvh or .glb")->required();
  cmd->add_option("--fps", args->fps, "Resample to this frame rate [Hz]")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--range", args->range, "Keep START:END seconds (either side may be empty)");
  cmd->add_option("--scale", args->scale, "Metres per input file unit (overrides detection)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--json", args->json, "Print machine-readable JSON (keys in docs/cli.md)");
  return [args] { return RunConvert(*args); };
}

}  // namespace tandem::apps
