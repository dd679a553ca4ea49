// How the recognizer's threshold constants were chosen without the test set (docs/recognition.md,
// "Choosing the constants"): a validation protocol inside the training data of
// examples/recognition/actions.toml. It never reads test.toml.
//
// - Negatives, leave one clip out: for each [[negative]] clip, a model trained on the other
//   negatives (and the examples' own trimmed-off parts) is run on the held-out clip and on its
//   mirror image; every onset is a false positive.
// - Positives: the mirror images of the normal takes, scored with the model trained on all
//   negatives. A mirrored left-hand take is a right-hand performance by another take (wave-left
//   mirrored is a wave-right-hand), a mirrored both-hands take is the same action; actions named
//   neither way (punch, slash, kick, guide, byebye) have no mirrored positive.
//
// Usage: recognition_validation [negative_share,...] [distinct_share,...]
//   e.g. recognition_validation 0.5,0.6,0.7,0.8,1 0.1,0.2,0.3
// prints one line per setting (the grid docs/recognition.md reports).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "mocap_data.h"
#include "tandem/io/bvh.h"
#include "tandem/io/clip_sets.h"
#include "tandem/recognition/evaluation.h"
#include "tandem/recognition/recognizer.h"

namespace {

using namespace tandem;
using namespace tandem::recognition;

[[noreturn]] void Die(const std::string& message) {
  std::fprintf(stderr, "recognition_validation: %s\n", message.c_str());
  std::exit(1);
}

FeatureTrack Load(const std::filesystem::path& clip, const std::string& where) {
  auto bvh = io::ReadBvh(clip);
  if (!bvh) Die(bvh.error().message() + " (" + where + ")");
  auto track = ComputeFeatures(bvh->motion, {}, clip.string());
  if (!track) Die(track.error().message() + " (" + where + ")");
  return *track;
}

// The mirror image of a track in the heading frame's sagittal plane: y negated, left and right
// effectors (and their contact states) swapped.
FeatureTrack Mirror(const FeatureTrack& track) {
  constexpr int kSwap[kNumEffectors] = {0, 2, 1, 4, 3};
  FeatureTrack out = track;
  for (int f = 0; f < track.num_frames; ++f) {
    EffectorMask free = 0;
    for (int e = 0; e < kNumEffectors; ++e) {
      for (int i = 0; i < kValuesPerEffector; ++i) {
        double v = track.frame(f)[kSwap[e] * kValuesPerEffector + i];
        if (i == 1 || i == 4) v = -v;  // y of x and of v
        out.values[static_cast<std::size_t>(f) * kFeatureSize + e * kValuesPerEffector + i] = v;
      }
      if (track.free[f] & (1u << kSwap[e])) free |= MaskOf(static_cast<Effector>(e));
    }
    out.free[f] = free;
  }
  return out;
}

// The action a mirrored take of `name` performs, or "" if it has none (see the header).
std::string MirroredName(const std::string& name) {
  const auto swap = [&](const std::string& from, const std::string& to) {
    std::string out = name;
    out.replace(out.find(from), from.size(), to);
    return out;
  };
  if (name.find("left") != std::string::npos) return swap("left", "right");
  if (name.find("right") != std::string::npos) return swap("right", "left");
  if (name.find("both") != std::string::npos) return name;
  return "";
}

std::vector<double> ParseList(const char* text, std::vector<double> fallback) {
  if (!text) return fallback;
  std::vector<double> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) out.push_back(std::atof(item.c_str()));
  return out;
}

int Onsets(const std::vector<Recognition>& frames) {
  int onsets = 0;
  int previous = -1;
  for (const Recognition& r : frames) {
    onsets += r.action >= 0 && r.action != previous;
    previous = r.action;
  }
  return onsets;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<double> negative_shares =
      ParseList(argc > 1 ? argv[1] : nullptr, {0.5, 0.6, 0.7, 0.8, 1.0});
  const std::vector<double> distinct_shares =
      ParseList(argc > 2 ? argv[2] : nullptr, {0.1, 0.2, 0.3});

  // the training set, its clip paths pointed at the shared captures
  const std::filesystem::path file =
      testing::SourceDir() / "examples" / "recognition" / "actions.toml";
  std::ifstream in(file);
  std::stringstream buffer;
  buffer << in.rdbuf();
  std::string text = buffer.str();
  const std::string from = "../../../shared/data/mocap";
  const std::string to = testing::MocapDir().string();
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at)) {
    text.replace(at, from.size(), to);
    at += to.size();
  }
  auto set = io::ParseTrainingSet(text, file);
  if (!set) Die(set.error().message());

  std::vector<ActionExample> examples;
  std::vector<FeatureTrack> trimmed;  // the examples' parts outside the action: always negatives
  for (const io::ClipSegmentSpec& spec : set->actions) {
    FeatureTrack track = Load(spec.clip, spec.where);
    const auto [first, last] = ActiveRange(track);
    if (first > 3) trimmed.push_back(SliceTrack(track, 0, first - 1));
    if (last < track.num_frames - 4) {
      trimmed.push_back(SliceTrack(track, last + 1, track.num_frames - 1));
    }
    examples.push_back({spec.label, std::move(track), first, last});
  }
  std::vector<FeatureTrack> negatives;
  for (const io::ClipSegmentSpec& spec : set->negatives) {
    negatives.push_back(Load(spec.clip, spec.where));
  }
  std::map<std::string, int> index;
  for (std::size_t k = 0; k < examples.size(); ++k) index[examples[k].name] = static_cast<int>(k);
  std::vector<std::pair<int, FeatureTrack>> positives;  // (truth, mirrored take)
  for (const ActionExample& ex : examples) {
    const std::string mirrored = MirroredName(ex.name);
    if (mirrored.empty() || !index.count(mirrored)) continue;
    positives.emplace_back(index[mirrored], Mirror(ex.track));
  }

  std::printf(
      "%zu actions, %zu negative clips (%zu held out in turn, each also mirrored), "
      "%zu mirrored positives\n",
      examples.size(), negatives.size(), negatives.size(), positives.size());
  std::printf(
      "negative_share distinct_share  detected  first_named_right  false_pos  minutes  "
      "fp_per_min  median_latency\n");
  const auto train = [&](const std::vector<FeatureTrack>& negs, const RecognizerOptions& options) {
    auto model = TrainRecognizer(examples, negs, {}, options);
    if (!model) Die(model.error().message());
    auto recognizer = Recognizer::Create(*model);
    if (!recognizer) Die(recognizer.error().message());
    return std::move(*recognizer);
  };
  for (double negative_share : negative_shares) {
    for (double distinct_share : distinct_shares) {
      RecognizerOptions options;
      options.negative_share = negative_share;
      options.distinct_share = distinct_share;
      if (!options.Validate()) Die("options out of range");
      std::vector<SegmentOutcome> outcomes;
      std::vector<FeatureTrack> all = trimmed;
      all.insert(all.end(), negatives.begin(), negatives.end());
      Recognizer full = train(all, options);
      for (const auto& [truth, track] : positives) {
        outcomes.push_back({truth, track.frame_rate, RecognizeTrack(full, track)});
      }
      int false_positives = 0;
      for (std::size_t held = 0; held < negatives.size(); ++held) {
        std::vector<FeatureTrack> rest = trimmed;
        for (std::size_t j = 0; j < negatives.size(); ++j) {
          if (j != held) rest.push_back(negatives[j]);
        }
        Recognizer fold = train(rest, options);
        for (const FeatureTrack& track : {negatives[held], Mirror(negatives[held])}) {
          auto frames = RecognizeTrack(fold, track);
          false_positives += Onsets(frames);
          outcomes.push_back({-1, track.frame_rate, std::move(frames)});
        }
      }
      const Evaluation ev = Evaluate(outcomes, static_cast<int>(examples.size()));
      int first_right = 0;
      for (std::size_t k = 0; k < examples.size(); ++k) first_right += ev.confusion[k][k];
      std::printf("%14.2f %14.2f  %4d / %-3d  %17d  %9d  %7.2f  %10.2f  %14.2f\n", negative_share,
                  distinct_share, ev.detected, ev.action_segments, first_right, false_positives,
                  ev.none_minutes, ev.false_positives_per_min, ev.median_latency_fraction);
    }
  }
  return 0;
}
