// libFuzzer target for the recognizer model reader (the file `tandem recognize train` writes and
// `tandem recognize run|eval` and scene files read).
//
// A model file comes from the user, so any bytes must give either a model or a tandem::Error
// with a reason, never a crash. A model that reads must either be refused by Recognizer::Create
// (with a reason) or give a recognizer whose every answer is in range on the frames it is fed,
// and it must survive ModelToJson -> ModelFromJson unchanged.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "check.h"
#include "tandem/recognition/features.h"
#include "tandem/recognition/model_json.h"
#include "tandem/recognition/recognizer.h"

namespace {

using tandem::fuzz::Check;
using tandem::fuzz::Fail;

namespace rec = tandem::recognition;

bool SameModel(const rec::RecognizerModel& a, const rec::RecognizerModel& b) {
  if (a.actions.size() != b.actions.size()) return false;
  for (std::size_t k = 0; k < a.actions.size(); ++k) {
    const rec::ActionModel& x = a.actions[k];
    const rec::ActionModel& y = b.actions[k];
    if (x.name != y.name || x.source_frames != y.source_frames || x.frames != y.frames ||
        x.free != y.free || x.example != y.example || x.threshold != y.threshold ||
        x.start_time != y.start_time || x.frame_rate != y.frame_rate) {
      return false;
    }
  }
  return a.options.alpha == b.options.alpha && a.options.hold == b.options.hold &&
         a.features.frame_rate == b.features.frame_rate &&
         a.features.velocity_scale == b.features.velocity_scale;
}

// Checks one answer of the recognizer against the model's sizes.
void CheckRecognition(const rec::Recognition& r, const rec::RecognizerModel& model,
                      const rec::Recognizer& recognizer) {
  const int n = static_cast<int>(model.actions.size());
  Check(r.action >= -1 && r.action < n, "action index out of range", std::to_string(r.action));
  Check(std::isfinite(r.confidence) && r.confidence >= 0 && r.confidence <= 1,
        "confidence outside [0, 1]", std::to_string(r.confidence));
  Check(std::isfinite(r.phase) && r.phase >= 0 && r.phase <= 1, "phase outside [0, 1]",
        std::to_string(r.phase));
  if (r.action >= 0) {
    const rec::ActionModel& a = model.actions[r.action];
    Check(r.example_frame >= 0 && r.example_frame < a.source_frames,
          "example frame outside the example", std::to_string(r.example_frame));
  }
  Check(recognizer.score_ratios().size() == model.actions.size(), "one score ratio per action");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto model = rec::ModelFromJson(text, "fuzz.json");
  if (!model) {
    Check(!model.error().why.empty(), "an error without a reason", model.error().message());
    return 0;
  }
  auto again = rec::ModelFromJson(rec::ModelToJson(*model), "written.json");
  if (!again) Fail("a model that read does not read back once written", again.error().message());
  Check(SameModel(*model, *again), "the model changed through ModelToJson -> ModelFromJson");

  auto recognizer = rec::Recognizer::Create(*model);
  if (!recognizer) {
    Check(!recognizer.error().why.empty(), "a refusal without a reason");
    return 0;
  }
  // frames to feed: standing still, each action's first example frame, and one far away, under
  // every free set, so each per-set model and the hold rule run
  std::array<double, rec::kFeatureSize> w{};
  for (int mask = 0; mask < rec::kNumMasks; ++mask) {
    CheckRecognition(recognizer->Step(w, static_cast<rec::EffectorMask>(mask)), *model,
                     *recognizer);
  }
  for (const rec::ActionModel& a : model->actions) {
    for (int repeat = 0; repeat < 8; ++repeat) {
      CheckRecognition(recognizer->Step({a.example.data(), rec::kFeatureSize}, rec::kAllEffectors),
                       *model, *recognizer);
    }
  }
  w.fill(1e6);
  CheckRecognition(recognizer->Step(w, rec::kAllEffectors), *model, *recognizer);
  recognizer->Reset();
  return 0;
}
