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

nlohmann::json Points(const std::vector<cipc::Vec2>& points) {
  nlohmann::json out = nlohmann::json::array();
  for (const cipc::Vec2& p : points) out.push_back({p.x(), p.y()});
  return out;
}

// The analysis result for synthesis (`tandem cipc synth`): the CIPC, its keyframes, the
// reference coupled pendulum trajectory and the fit figures (docs/cipc.md, "model.json").
nlohmann::json ModelJson(const cipc::PairCapture& capture, const cipc::CipcFit& fit,
                         const cipc::FitOptions& options, const models::BalanceWeights& weights,
                         double mass, const std::array<std::string, 2>& take_paths) {
  nlohmann::json pendulums = nlohmann::json::array();
  for (int c = 0; c < 2; ++c) {
    const models::CartPendulumParams& p = fit.model.pendulums[c];
    const models::BalanceController& b = fit.model.balance[c];
    pendulums.push_back({{"take", capture.names[c]},
                         {"cart_mass_kg", p.cart_mass},
                         {"pendulum_mass_kg", p.pendulum_mass},
                         {"length_m", p.length},
                         {"gravity_m_s2", p.gravity},
                         {"lqr_gain", {b.k(0), b.k(1), b.k(2)}},
                         {"care_residual", b.care_residual}});
  }
  const cipc::InteractionGains& g = fit.model.gains;
  nlohmann::json keyframes = nlohmann::json::array();
  for (const cipc::CipcKeyframe& k : fit.keyframes) {
    nlohmann::json both = nlohmann::json::array();
    for (const cipc::InteractionParams& p : k.params) {
      both.push_back({{"desired_distance_m", p.desired_distance},
                      {"desired_angular_velocity_rad_s", p.desired_angular_velocity},
                      {"feedforward_forward_m_s", p.feedforward_forward},
                      {"feedforward_lateral_m_s", p.feedforward_lateral}});
    }
    keyframes.push_back({{"time_s", k.time}, {"characters", both}});
  }
  nlohmann::json reference = nlohmann::json::array();
  for (int c = 0; c < 2; ++c) {
    std::vector<cipc::Vec2> cart(fit.states.size());
    nlohmann::json lean = nlohmann::json::array();
    for (std::size_t k = 0; k < fit.states.size(); ++k) {
      cart[k] = fit.states[k].pendulums[c].Cart();
      lean.push_back(
          {fit.states[k].pendulums[c].axes[0].angle, fit.states[k].pendulums[c].axes[1].angle});
    }
    reference.push_back({{"pendulum_com_m", Points(fit.pendulum_com[c])},
                         {"cart_m", Points(cart)},
                         {"lean_rad", lean},
                         {"captured_com_m", Points(capture.com[c])},
                         {"captured_com_height_m", capture.com_height[c]}});
  }
  nlohmann::json start = nlohmann::json::array();
  for (const cipc::PlanarPendulum& p : fit.states.front().pendulums) {
    nlohmann::json axes = nlohmann::json::array();
    for (const models::CartPendulumState& a : p.axes) {
      axes.push_back({a.position, a.velocity, a.angle, a.angular_velocity});
    }
    start.push_back(axes);
  }
  return {{"format", "tandem-cipc-model"},
          {"version", kCipcModelVersion},
          {"takes", capture.names},
          {"take_paths", take_paths},
          {"dynamics", fit.model.dynamics == cipc::PendulumDynamics::kLinear ? "linear" : "exact"},
          {"lqr_weights",
           {{"velocity", weights.velocity},
            {"mass_velocity", weights.mass_velocity},
            {"angle", weights.angle},
            {"angular_velocity", weights.angular_velocity},
            {"force", weights.force}}},
          {"start_state", start},
          {"frame_rate_hz", capture.frame_rate},
          {"num_frames", capture.num_frames},
          {"duration_s", capture.duration()},
          {"total_mass_kg", mass},
          {"pendulums", pendulums},
          {"gains",
           {{"k1_distance_1_s", g.distance},
            {"k3_angular_m", g.angular},
            {"min_radius_m", g.min_radius},
            {"max_speed_m_s", g.max_speed}}},
          {"fit_options",
           {{"keyframe_interval_s", options.keyframe_interval},
            {"stage_keyframes", options.stage_keyframes},
            {"window_keyframes", options.window_keyframes},
            {"max_iterations", options.max_iterations},
            {"regularization", options.regularization},
            {"lean_weight", options.lean_weight}}},
          {"keyframes", keyframes},
          {"reference", reference},
          {"figures",
           {{"com_rms_m", fit.com_rms_m},
            {"com_max_m", fit.com_max_m},
            {"fit_seconds", fit.fit_seconds},
            {"fit_cpu_seconds", fit.fit_cpu_seconds},
            {"realtime_factor", fit.realtime_factor},
            {"stages", fit.stages}}}};
}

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
  const nlohmann::json model_json =
      ModelJson(*capture, *fit, options, spec.weights, args.mass, take_paths);
  if (auto st = io::WriteFileAtomic(args.output, model_json.dump() + "\n"); !st) {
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
