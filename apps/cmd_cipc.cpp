// tandem cipc analyze A.bvh B.bvh -o model.json [--mass KG] [--json] [--quiet]
// (tandem cipc synth: cmd_cipc_synth.cpp)
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cipc_model_file.h"
#include "commands.h"
#include "tandem/cipc/fit.h"
#include "tandem/io/bvh.h"
#include "tandem/io/file.h"

namespace tandem::apps {
namespace {

struct AnalyzeArgs {
  std::string take_a;
  std::string take_b;
  std::string output;
  double mass = 70.0;
  bool json = false;
  bool quiet = false;
};

int RunAnalyze(const AnalyzeArgs& args) {
  std::array<anim::Motion, 2> takes;
  const std::array<const std::string*, 2> paths{&args.take_a, &args.take_b};
  for (int c = 0; c < 2; ++c) {
    auto clip = io::ReadBvh(*paths[c]);
    if (!clip) return Fail(clip.error().message());
    takes[c] = std::move(clip->motion);
  }
  auto capture = cipc::ExtractPairCapture(takes[0], args.take_a, takes[1], args.take_b,
                                          {.total_mass = args.mass});
  if (!capture) return Fail(capture.error().message());
  const cipc::CipcSpec spec = cipc::DefaultCipcSpec(*capture, args.mass);
  auto model = cipc::MakeCipcModel(spec);
  if (!model) return Fail(model.error().message());

  const bool progress = !args.quiet && !args.json && ::isatty(STDERR_FILENO);
  const cipc::FitOptions options;
  auto fit = cipc::FitCipc(*capture, *model, options, [&](int done, int total) {
    if (progress) {
      std::fprintf(stderr, "\rfitting the CIPC: stage %d of %d (%.1f of %.1f s)", done, total,
                   std::min(done * options.keyframe_interval, capture->duration()),
                   capture->duration());
    }
  });
  if (progress) std::fprintf(stderr, "\n");
  if (!fit) return Fail(fit.error().message());

  std::array<std::string, 2> take_paths;
  for (int c = 0; c < 2; ++c) {
    std::error_code ec;
    const std::filesystem::path abs = std::filesystem::absolute(*paths[c], ec);
    take_paths[c] = ec ? *paths[c] : abs.lexically_normal().string();
  }
  const std::string model_json =
      cipc::CipcModelToJson(*capture, *fit, options, spec.weights, args.mass, take_paths);
  if (auto st = io::WriteFileAtomic(args.output, model_json + "\n"); !st) {
    return Fail(st.error().message());
  }
  if (args.json) {
    const nlohmann::json summary{{"takes", capture->names},
                                 {"output", args.output},
                                 {"frames", capture->num_frames},
                                 {"duration_s", capture->duration()},
                                 {"keyframes", fit->keyframes.size()},
                                 {"com_rms_m", fit->com_rms_m},
                                 {"com_max_m", fit->com_max_m},
                                 {"fit_seconds", fit->fit_seconds},
                                 {"fit_cpu_seconds", fit->fit_cpu_seconds},
                                 {"realtime_factor", fit->realtime_factor}};
    std::printf("%s\n", summary.dump(2).c_str());
    return 0;
  }
  for (int c = 0; c < 2; ++c) {
    std::printf("%s: COM RMS %.2f cm, max %.2f cm\n", capture->names[c].c_str(),
                100 * fit->com_rms_m[c], 100 * fit->com_max_m[c]);
  }
  std::printf("fitted %.2f s of capture in %.2f s (%.1fx real time), %zu keyframes; wrote %s\n",
              capture->duration(), fit->fit_seconds, fit->realtime_factor, fit->keyframes.size(),
              args.output.c_str());
  return 0;
}

}  // namespace

CommandRunner AddCipcCommand(CLI::App& app) {
  auto args = std::make_shared<AnalyzeArgs>();
  CLI::App* cmd =
      app.add_subcommand("cipc", "Two-character coupled inverted pendulums (docs/cipc.md)");
  cmd->require_subcommand(1);
  CLI::App* analyze = cmd->add_subcommand(
      "analyze", "Fit the coupled pendulums to a two-person capture and write model.json");
  analyze->add_option("a", args->take_a, "BVH of the first performer")->required();
  analyze->add_option("b", args->take_b, "BVH of the second performer (same take)")->required();
  analyze->add_option("-o,--output", args->output, "model JSON to write")->required();
  analyze->add_option("--mass", args->mass, "Each performer's mass [kg]")
      ->check(CLI::PositiveNumber);
  analyze->add_flag("--json", args->json, "Print the figures as JSON (keys in docs/cli.md)");
  analyze->add_flag("--quiet", args->quiet, "No progress line");
  CommandRunner synth = AddCipcSynthSubcommand(*cmd);
  return [args, analyze, synth] { return analyze->parsed() ? RunAnalyze(*args) : synth(); };
}

}  // namespace tandem::apps
