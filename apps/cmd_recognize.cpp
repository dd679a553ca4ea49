// tandem recognize train ACTIONS.toml -o MODEL.json
// tandem recognize run MODEL.json PERFORMANCE.bvh [--json] [--scores SCORES.csv]
// tandem recognize eval MODEL.json TEST.toml [--json]
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "tandem/io/bvh.h"
#include "tandem/io/clip_sets.h"
#include "tandem/io/file.h"
#include "tandem/recognition/dtw.h"
#include "tandem/recognition/evaluation.h"
#include "tandem/recognition/model_json.h"
#include "tandem/recognition/recognizer.h"

namespace tandem::apps {
namespace {

using recognition::FeatureTrack;

struct RecognizeArgs {
  std::string input;   // ACTIONS.toml or MODEL.json
  std::string second;  // PERFORMANCE.bvh or TEST.toml
  std::string output;  // -o
  bool json = false;
  std::string method = "pca";  // eval and run: "pca" or "dtw" (the baseline)
  std::string scores;          // run --scores: per-frame score ratios CSV to write
};

// The features of a clip, errors prefixed with the TOML table that named it.
Result<FeatureTrack> LoadTrack(const std::filesystem::path& clip,
                               const recognition::FeatureOptions& options,
                               const std::string& named_at) {
  auto bvh = io::ReadBvh(clip);
  if (!bvh) {
    Error e = bvh.error();
    if (!named_at.empty()) e.why += " (clip named at " + named_at + ")";
    return e;
  }
  auto track = recognition::ComputeFeatures(bvh->motion, options, clip.string());
  if (!track) {
    Error e = track.error();
    if (!named_at.empty()) e.why += " (clip named at " + named_at + ")";
    return e;
  }
  return track;
}

// The frames [first, last] of a track that a spec's start/end [s] select (whole track if unset).
std::pair<int, int> FramesOf(const FeatureTrack& track, const io::ClipSegmentSpec& spec) {
  const auto frame = [&](double t) {
    return static_cast<int>(std::lround((t - track.start_time) * track.frame_rate));
  };
  const int first = spec.start ? std::clamp(frame(*spec.start), 0, track.num_frames - 1) : 0;
  const int last =
      spec.end ? std::clamp(frame(*spec.end), first, track.num_frames - 1) : track.num_frames - 1;
  return {first, last};
}

Result<recognition::RecognizerModel> LoadModel(const std::string& file) {
  auto text = io::ReadFile(file, recognition::kMaxModelFileBytes);
  if (!text) return text.error();
  return recognition::ModelFromJson(*text, file);
}

int RunTrain(const RecognizeArgs& args) {
  auto set = io::ReadTrainingSet(args.input);
  if (!set) return Fail(set.error().message());
  const std::vector<io::ClipSegmentSpec>* specs = &set->actions;
  const recognition::FeatureOptions features;
  const recognition::RecognizerOptions options;
  std::vector<recognition::ActionExample> examples;
  std::vector<FeatureTrack> negatives;
  const std::size_t total = specs->size() + set->negatives.size();
  for (std::size_t i = 0; i < specs->size(); ++i) {
    const io::ClipSegmentSpec& spec = (*specs)[i];
    std::fprintf(stderr, "[%zu/%zu] %s\n", i + 1, total, spec.label.c_str());
    auto track = LoadTrack(spec.clip, features, spec.where);
    if (!track) return Fail(track.error().message());
    // the action part: as given, else the active range; the rest of the clip is a negative
    const auto [first, last] =
        spec.start || spec.end ? FramesOf(*track, spec) : recognition::ActiveRange(*track);
    if (first > 3) negatives.push_back(recognition::SliceTrack(*track, 0, first - 1));
    if (last < track->num_frames - 4) {
      negatives.push_back(recognition::SliceTrack(*track, last + 1, track->num_frames - 1));
    }
    examples.push_back({spec.label, std::move(*track), first, last});
  }
  // [[negative]] tables: motion known to hold none of the actions (locomotion, idle)
  for (std::size_t i = 0; i < set->negatives.size(); ++i) {
    const io::ClipSegmentSpec& spec = set->negatives[i];
    std::fprintf(stderr, "[%zu/%zu] negative %s\n", specs->size() + i + 1, total,
                 spec.clip.filename().string().c_str());
    auto track = LoadTrack(spec.clip, features, spec.where);
    if (!track) return Fail(track.error().message());
    const auto [first, last] = FramesOf(*track, spec);
    negatives.push_back(recognition::SliceTrack(*track, first, last));
  }
  auto model = recognition::TrainRecognizer(examples, negatives, features, options);
  if (!model) return Fail(model.error().message());
  if (Status s = io::WriteFileAtomic(args.output, recognition::ModelToJson(*model)); !s) {
    return Fail(s.error().message());
  }
  if (args.json) {
    nlohmann::json j;
    j["model"] = args.output;
    j["negatives"] = set->negatives.size();
    for (const auto& a : model->actions) {
      j["actions"].push_back(
          {{"name", a.name}, {"frames", a.num_frames}, {"source_frames", a.source_frames}});
    }
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("trained %zu actions (%zu negative clips) -> %s\n", model->actions.size(),
                set->negatives.size(), args.output.c_str());
    for (const auto& a : model->actions) {
      std::printf("  %-24s %d of %d frames learnt\n", a.name.c_str(), a.num_frames,
                  a.source_frames);
    }
  }
  return 0;
}

int RunPerformance(const RecognizeArgs& args) {
  auto model = LoadModel(args.input);
  if (!model) return Fail(model.error().message());
  auto recognizer = recognition::Recognizer::Create(*model);
  if (!recognizer) return Fail(recognizer.error().message());
  auto track = LoadTrack(args.second, model->features, "");
  if (!track) return Fail(track.error().message());
  std::vector<recognition::Recognition> out;
  out.reserve(track->num_frames);
  // per frame: what was recognized and every action's E_t / tau_k (< 1: under its threshold),
  // so a user can see how close an action came where it was not recognized
  std::string csv = "time,free,recognized";
  for (const auto& a : model->actions) csv += "," + a.name;
  csv += "\n";
  recognizer->Reset();
  for (int f = 0; f < track->num_frames; ++f) {
    out.push_back(recognizer->Step(track->frame(f), track->free[f]));
    if (args.scores.empty()) continue;
    std::string free;  // the unconstrained effectors D, e.g. "head+hand_l+hand_r"
    for (int e = 0; e < recognition::kNumEffectors; ++e) {
      if (!(track->free[f] & (1u << e))) continue;
      if (!free.empty()) free += "+";
      free += recognition::EffectorName(static_cast<recognition::Effector>(e));
    }
    csv += fmt::format("{:.4f},{},{}", track->start_time + f / track->frame_rate, free,
                       out.back().action >= 0 ? model->actions[out.back().action].name : "none");
    for (double r : recognizer->score_ratios()) csv += fmt::format(",{:.4g}", r);
    csv += "\n";
  }
  if (!args.scores.empty()) {
    if (Status s = io::WriteFileAtomic(args.scores, csv); !s) return Fail(s.error().message());
  }
  // the timeline: runs of frames with the same recognized action
  nlohmann::json events = nlohmann::json::array();
  for (int f = 0; f < track->num_frames;) {
    const int action = out[f].action;
    int g = f;
    double confidence = 0;
    while (g < track->num_frames && out[g].action == action) confidence += out[g++].confidence;
    if (action >= 0) {
      events.push_back(
          {{"action", model->actions[action].name},
           {"onset", track->start_time + f / track->frame_rate},
           {"end", track->start_time + (g - 1) / track->frame_rate},
           {"phase_at_onset", out[f].phase},
           // where q_exp is: the matched frame's time in the example's BVH
           {"example_time_at_onset", model->actions[action].ExampleTime(out[f].example_frame)},
           {"example_time_at_end", model->actions[action].ExampleTime(out[g - 1].example_frame)},
           {"phase_at_end", out[g - 1].phase},
           {"mean_confidence", confidence / (g - f)}});
    }
    f = g;
  }
  if (args.json) {
    nlohmann::json j;
    j["performance"] = args.second;
    j["frames"] = track->num_frames;
    j["frame_rate"] = track->frame_rate;
    j["events"] = events;
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("%s: %zu recognized actions\n", args.second.c_str(), events.size());
  for (const auto& e : events) {
    std::printf("  %7.2f-%7.2f s  %-24s phase %.2f -> %.2f  confidence %.2f\n",
                e["onset"].get<double>(), e["end"].get<double>(),
                e["action"].get<std::string>().c_str(), e["phase_at_onset"].get<double>(),
                e["phase_at_end"].get<double>(), e["mean_confidence"].get<double>());
  }
  return 0;
}

int RunEval(const RecognizeArgs& args) {
  auto model = LoadModel(args.input);
  if (!model) return Fail(model.error().message());
  auto recognizer = recognition::Recognizer::Create(*model);
  if (!recognizer) return Fail(recognizer.error().message());
  auto dtw = recognition::DtwRecognizer::Create(*model);
  if (!dtw) return Fail(dtw.error().message());
  const bool use_dtw = args.method == "dtw";
  double seconds = 0;  // recognition time only (not reading or features)
  long frames = 0;
  auto specs = io::ReadSegmentSet(args.second);
  if (!specs) return Fail(specs.error().message());
  std::vector<recognition::SegmentOutcome> outcomes;
  std::map<std::string, FeatureTrack> cache;  // a clip used by several segments is read once
  for (std::size_t i = 0; i < specs->size(); ++i) {
    const io::ClipSegmentSpec& spec = (*specs)[i];
    int truth = -1;
    if (spec.label != "none") {
      truth = recognition::FindAction(*model, spec.label);
      if (truth < 0) {
        return Fail(fmt::format("{}: cannot evaluate: action '{}' is not in the model {}",
                                spec.where, spec.label, args.input));
      }
    }
    std::fprintf(stderr, "[%zu/%zu] %s\n", i + 1, specs->size(), spec.clip.string().c_str());
    auto found = cache.find(spec.clip.string());
    if (found == cache.end()) {
      auto track = LoadTrack(spec.clip, model->features, spec.where);
      if (!track) return Fail(track.error().message());
      found = cache.emplace(spec.clip.string(), std::move(*track)).first;
    }
    const auto [first, last] = FramesOf(found->second, spec);
    const FeatureTrack segment = recognition::SliceTrack(found->second, first, last);
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<recognition::Recognition> out =
        use_dtw ? recognition::RecognizeTrack(*dtw, segment)
                : recognition::RecognizeTrack(*recognizer, segment);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    frames += segment.num_frames;
    outcomes.push_back({truth, segment.frame_rate, std::move(out)});
  }
  const int num_actions = static_cast<int>(model->actions.size());
  const recognition::Evaluation ev = recognition::Evaluate(outcomes, num_actions);
  std::vector<std::string> labels;
  for (const auto& a : model->actions) labels.push_back(a.name);
  labels.push_back("none");
  if (args.json) {
    nlohmann::json j;
    j["method"] = args.method;
    j["segments"] = outcomes.size();
    j["microseconds_per_frame"] = frames > 0 ? 1e6 * seconds / frames : 0.0;
    j["action_segments"] = ev.action_segments;
    j["detected"] = ev.detected;
    j["detection_rate"] = ev.detection_rate;
    j["none_minutes"] = ev.none_minutes;
    j["false_positives"] = ev.false_positives;
    j["false_positives_per_min"] = ev.false_positives_per_min;
    j["median_latency_fraction"] = ev.median_latency_fraction;
    j["latency_fractions"] = ev.latency_fractions;
    j["labels"] = labels;
    // per segment: what was named first, and when the right action was first named
    for (std::size_t i = 0; i < outcomes.size(); ++i) {
      const auto& o = outcomes[i];
      int first_named = -1;
      int first_right = -1;
      for (std::size_t f = 0; f < o.frames.size(); ++f) {
        const int a = o.frames[f].action;
        if (a >= 0 && first_named < 0) first_named = a;
        if (a >= 0 && a == o.truth && first_right < 0) first_right = static_cast<int>(f);
      }
      j["per_segment"].push_back(
          {{"clip", (*specs)[i].clip.filename().string()},
           {"truth", o.truth < 0 ? "none" : labels[o.truth]},
           {"first_recognized", first_named < 0 ? "none" : labels[first_named]},
           {"detected", first_right >= 0},
           {"latency_fraction",
            first_right >= 0 && o.frames.size() > 1
                ? nlohmann::json(static_cast<double>(first_right) / (o.frames.size() - 1))
                : nlohmann::json(nullptr)}});
    }
    j["confusion"] = ev.confusion;
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("method                   %s (%.1f us per frame)\n", args.method.c_str(),
              frames > 0 ? 1e6 * seconds / frames : 0.0);
  std::printf("detection rate           %.1f %% (%d of %d action segments)\n",
              100 * ev.detection_rate, ev.detected, ev.action_segments);
  std::printf("false positives          %.2f per min (%d in %.2f min of none)\n",
              ev.false_positives_per_min, ev.false_positives, ev.none_minutes);
  std::printf("median latency           %.1f %% of the action\n", 100 * ev.median_latency_fraction);
  std::printf("confusion (rows truth, columns first recognized):\n");
  for (std::size_t r = 0; r < labels.size(); ++r) {
    std::printf("  %-24s", labels[r].c_str());
    for (int v : ev.confusion[r]) std::printf(" %3d", v);
    std::printf("\n");
  }
  return 0;
}

}  // namespace

CommandRunner AddRecognizeCommand(CLI::App& app) {
  auto args = std::make_shared<RecognizeArgs>();
  auto mode = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("recognize", "Train, run and evaluate intention recognition");
  cmd->require_subcommand(1);
  CLI::App* train = cmd->add_subcommand("train", "Train a recognizer from ACTIONS.toml");
  train
      ->add_option(
          "actions", args->input,
          "ACTIONS.toml ([[action]] name, clip, start, end; [[negative]] clip, start, end)")
      ->required();
  train->add_option("-o,--output", args->output, "Model JSON to write")->required();
  train->add_flag("--json", args->json, "Print machine-readable JSON");
  CLI::App* run = cmd->add_subcommand("run", "Recognize actions in a performance");
  run->add_option("model", args->input, "Model JSON from `recognize train`")->required();
  run->add_option("performance", args->second, "Performance BVH")->required();
  run->add_flag("--json", args->json, "Print machine-readable JSON");
  run->add_option("--scores", args->scores,
                  "Write every frame's E_t / tau per action (under 1: under threshold) as CSV");
  CLI::App* eval = cmd->add_subcommand("eval", "Score a recognizer on labelled segments");
  eval->add_option("model", args->input, "Model JSON from `recognize train`")->required();
  eval->add_option("test", args->second, "TEST.toml ([[segment]] clip, action, start, end)")
      ->required();
  eval->add_flag("--json", args->json, "Print machine-readable JSON");
  eval->add_option("--method", args->method, "pca (the recognizer) or dtw (the baseline)")
      ->check(CLI::IsMember({"pca", "dtw"}));
  return [args, train, run, eval] {
    if (train->parsed()) return RunTrain(*args);
    if (run->parsed()) return RunPerformance(*args);
    if (eval->parsed()) return RunEval(*args);
    return Fail("recognize needs train, run or eval (see tandem recognize --help)");
  };
}

}  // namespace tandem::apps
