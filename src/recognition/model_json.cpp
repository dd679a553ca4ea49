#include "tandem/recognition/model_json.h"

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>

namespace tandem::recognition {
namespace {

constexpr const char* kFormat = "tandem-recognizer";
// 2: options.negative_share; thresholds calibrated against negatives as the recognizer scores them
constexpr int kVersion = 2;
// the most frames an example clip may have: a day at 120 Hz, as the BVH reader's guard
constexpr int kMaxFrames = 10'000'000;
using Json = nlohmann::json;

// Reads fields of one JSON object, turning every problem into an Error at a JSON path.
class Reader {
 public:
  Reader(std::string_view source) : source_(source) {}

  Error Fail(const std::string& path, const std::string& why) const {
    return Error{"cannot read recognizer model", source_ + ": " + path, why};
  }
  Result<const Json*> Field(const Json& object, const std::string& path,
                            const std::string& key) const {
    if (!object.is_object()) return Fail(path, "must be an object");
    auto it = object.find(key);
    if (it == object.end()) return Fail(Join(path, key), "is missing");
    return &*it;
  }
  Result<double> Number(const Json& object, const std::string& path, const std::string& key) const {
    auto f = Field(object, path, key);
    if (!f) return f.error();
    if (!(*f)->is_number()) return Fail(Join(path, key), "must be a number");
    return (*f)->get<double>();
  }
  // A JSON integer in [lo, hi].
  Result<int> Integer(const Json& value, const std::string& path, int lo, int hi) const {
    if (!value.is_number_integer()) return Fail(path, "must be an integer");
    // an unsigned beyond int64's range would wrap in get<int64_t>
    const bool huge =
        value.is_number_unsigned() && value.get<std::uint64_t>() > static_cast<std::uint64_t>(hi);
    if (huge || value.get<std::int64_t>() < lo || value.get<std::int64_t>() > hi) {
      return Fail(path, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                            "], found " + value.dump());
    }
    return static_cast<int>(value.get<std::int64_t>());
  }
  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  std::string source_;
};

}  // namespace

std::string ModelToJson(const RecognizerModel& model) {
  Json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  const FeatureOptions& f = model.features;
  j["features"] = {{"frame_rate", f.frame_rate},
                   {"velocity_scale", f.velocity_scale},
                   {"contact_height_on", f.contacts.height_on},
                   {"contact_height_off", f.contacts.height_off},
                   {"contact_speed_on", f.contacts.speed_on},
                   {"contact_speed_off", f.contacts.speed_off}};
  const RecognizerOptions& o = model.options;
  j["options"] = {{"variance_share", o.variance_share},     {"alpha", o.alpha},
                  {"threshold_margin", o.threshold_margin}, {"tolerance", o.tolerance},
                  {"distinct_share", o.distinct_share},     {"rest_share", o.rest_share},
                  {"negative_share", o.negative_share},     {"hold", o.hold}};
  j["actions"] = Json::array();
  for (const ActionModel& a : model.actions) {
    j["actions"].push_back({{"name", a.name},
                            {"source_frames", a.source_frames},
                            {"start_time", a.start_time},
                            {"frame_rate", a.frame_rate},
                            {"frames", a.frames},
                            {"free", a.free},
                            {"threshold", a.threshold},
                            {"example", a.example}});
  }
  return j.dump() + "\n";
}

Result<RecognizerModel> ModelFromJson(std::string_view text, std::string_view source) {
  const Reader r(source);
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::exception& e) {
    // parse_error, and out_of_range for a number no double holds ("1e400")
    return Error{"cannot read recognizer model", std::string(source),
                 std::string("not valid JSON: ") + e.what()};
  }
  // not json::value("format", ...), which throws when "format" is not a string
  if (!j.is_object() || !j.contains("format") || j["format"] != kFormat) {
    return r.Fail("format", std::string("must be \"") + kFormat + "\" (not a recognizer model)");
  }
  if (!j.contains("version") || j["version"] != kVersion) {
    const std::string found = j.contains("version") ? j["version"].dump() : "missing";
    return r.Fail("version", "must be " + std::to_string(kVersion) + ", found " + found +
                                 (j.contains("version") && j["version"].is_number() &&
                                          j["version"].get<double>() < kVersion
                                      ? " (written by an older tandem: train the model again)"
                                      : ""));
  }
  RecognizerModel model;
  const std::pair<const char*, double*> feature_fields[] = {
      {"frame_rate", &model.features.frame_rate},
      {"velocity_scale", &model.features.velocity_scale},
      {"contact_height_on", &model.features.contacts.height_on},
      {"contact_height_off", &model.features.contacts.height_off},
      {"contact_speed_on", &model.features.contacts.speed_on},
      {"contact_speed_off", &model.features.contacts.speed_off}};
  auto features = r.Field(j, "", "features");
  if (!features) return features.error();
  for (auto [key, out] : feature_fields) {
    auto v = r.Number(**features, "features", key);
    if (!v) return v.error();
    *out = *v;
  }
  if (!model.features.Validate()) return r.Fail("features", "values out of range");
  const std::pair<const char*, double*> option_fields[] = {
      {"variance_share", &model.options.variance_share},
      {"alpha", &model.options.alpha},
      {"threshold_margin", &model.options.threshold_margin},
      {"tolerance", &model.options.tolerance},
      {"distinct_share", &model.options.distinct_share},
      {"rest_share", &model.options.rest_share},
      {"negative_share", &model.options.negative_share},
      {"hold", &model.options.hold}};
  auto options = r.Field(j, "", "options");
  if (!options) return options.error();
  for (auto [key, out] : option_fields) {
    auto v = r.Number(**options, "options", key);
    if (!v) return v.error();
    *out = *v;
  }
  if (!model.options.Validate()) return r.Fail("options", "values out of range");
  auto actions = r.Field(j, "", "actions");
  if (!actions) return actions.error();
  if (!(*actions)->is_array() || (*actions)->empty()) {
    return r.Fail("actions", "must be a non-empty array");
  }
  for (std::size_t k = 0; k < (*actions)->size(); ++k) {
    const Json& a = (**actions)[k];
    const std::string path = "actions[" + std::to_string(k) + "]";
    ActionModel action;
    try {
      for (const char* key : {"name", "source_frames", "start_time", "frame_rate", "frames", "free",
                              "threshold", "example"}) {
        if (auto f = r.Field(a, path, key); !f) return f.error();
      }
      if (!a["name"].is_string() || a["name"].get<std::string>().empty()) {
        return r.Fail(path + ".name", "must be a non-empty string");
      }
      action.name = a["name"].get<std::string>();
      // integers are read as JSON integers in range: nlohmann's get<int> of 1e10 or of 300 as
      // a mask would be undefined behaviour or a silent wrap
      auto source_frames = r.Integer(a["source_frames"], path + ".source_frames", 1, kMaxFrames);
      if (!source_frames) return source_frames.error();
      action.source_frames = *source_frames;
      action.start_time = a["start_time"].get<double>();
      action.frame_rate = a["frame_rate"].get<double>();
      if (!(action.frame_rate > 0) || !std::isfinite(action.frame_rate) ||
          !std::isfinite(action.start_time)) {
        return r.Fail(path + ".frame_rate", "must be > 0 (and start_time finite)");
      }
      if (!a["frames"].is_array()) return r.Fail(path + ".frames", "must be an array");
      for (std::size_t i = 0; i < a["frames"].size(); ++i) {
        auto f = r.Integer(a["frames"][i], path + ".frames[" + std::to_string(i) + "]", 0,
                           action.source_frames - 1);
        if (!f) return f.error();
        action.frames.push_back(*f);
      }
      if (!a["free"].is_array()) return r.Fail(path + ".free", "must be an array");
      for (std::size_t i = 0; i < a["free"].size(); ++i) {
        auto m =
            r.Integer(a["free"][i], path + ".free[" + std::to_string(i) + "]", 0, kAllEffectors);
        if (!m) return m.error();
        action.free.push_back(static_cast<EffectorMask>(*m));
      }
      if (!a["threshold"].is_array() || a["threshold"].size() != kNumMasks) {
        return r.Fail(path + ".threshold",
                      "must be an array of " + std::to_string(kNumMasks) + " numbers");
      }
      action.threshold = a["threshold"].get<std::array<double, kNumMasks>>();
      action.example = a["example"].get<std::vector<double>>();
    } catch (const Json::exception& e) {
      return r.Fail(path, std::string("has a field of the wrong type: ") + e.what());
    }
    action.num_frames = static_cast<int>(action.frames.size());
    if (action.free.size() != action.frames.size()) {
      return r.Fail(path + ".free", "must have one entry per frame");
    }
    if (action.example.size() != action.frames.size() * kFeatureSize) {
      return r.Fail(path + ".example", "must hold " + std::to_string(kFeatureSize) +
                                           " numbers per frame (" +
                                           std::to_string(action.frames.size()) + " frames)");
    }
    if (FindAction(model, action.name) >= 0) {
      return r.Fail(path + ".name", "\"" + action.name + "\" names two actions");
    }
    model.actions.push_back(std::move(action));
  }
  // the remaining consistency checks (thresholds, finite examples) are Recognizer::Create's
  return model;
}

}  // namespace tandem::recognition
