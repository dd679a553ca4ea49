// model.json written and read back in the cipc module: a fit survives the round trip well enough
// to replay its reference (what `tandem cipc synth` checks), and bad files name the key.
#include "tandem/cipc/model_file.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "mocap_data.h"
#include "tandem/io/bvh.h"

namespace tandem::cipc {
namespace {

using nlohmann::json;

// A one-second fit of the salsa pair, without optimization (fast), as analyze writes it.
struct Written {
  PairCapture capture;
  CipcFit fit;
  CipcSpec spec;
  std::string text;
};

const Written& Fixture() {
  static const Written w = [] {
    Written out;
    const char* names[] = {"cmu_60_10_salsa_take10_personA_scaled.bvh",
                           "cmu_61_10_salsa_take10_personB_scaled.bvh"};
    auto a = io::ReadBvh(testing::MocapDir() / names[0]);
    auto b = io::ReadBvh(testing::MocapDir() / names[1]);
    EXPECT_TRUE(a.ok() && b.ok());
    auto pair = ExtractPairCapture(a->motion, names[0], b->motion, names[1]);
    EXPECT_TRUE(pair.ok()) << pair.error().message();
    out.capture = *pair;
    out.capture.num_frames = 121;
    for (int c = 0; c < 2; ++c) {
      out.capture.com[c].resize(121);
      out.capture.com_height[c].resize(121);
    }
    out.spec = DefaultCipcSpec(out.capture);
    auto model = MakeCipcModel(out.spec);
    EXPECT_TRUE(model.ok());
    auto fit = FitCipc(out.capture, *model, {.optimize = false});
    EXPECT_TRUE(fit.ok()) << fit.error().message();
    out.fit = *fit;
    out.text = CipcModelToJson(out.capture, out.fit, {.optimize = false}, out.spec.weights, 70,
                               {"/takes/a.bvh", "/takes/b.bvh"});
    return out;
  }();
  return w;
}

TEST(CipcModelFile, RoundTripReplaysTheReference) {
  const Written& w = Fixture();
  auto read = CipcModelFromJson(w.text, "model.json");
  ASSERT_TRUE(read.ok()) << read.error().message();
  EXPECT_EQ(read->take_names[1], w.capture.names[1]);
  EXPECT_EQ(read->take_paths[0], "/takes/a.bvh");
  EXPECT_EQ(read->total_mass, 70);
  ASSERT_EQ(read->reference.keyframes.size(), w.fit.keyframes.size());
  for (std::size_t k = 0; k < w.fit.keyframes.size(); ++k) {
    EXPECT_EQ(read->reference.keyframes[k].time, w.fit.keyframes[k].time);
    EXPECT_EQ(read->reference.keyframes[k].params[1].desired_distance,
              w.fit.keyframes[k].params[1].desired_distance);
  }
  ASSERT_EQ(read->captured_com[0].size(), 121u);
  EXPECT_EQ(read->captured_com[1][60], w.capture.com[1][60]);
  // the reference replays: planning from the file's start state with its keyframes and no edits
  // gives the pendulum COMs it stores
  CipcReference reference = read->reference;
  for (int k = 0; k < 121; ++k) {
    reference.captured_distance.push_back(
        (read->captured_com[1][k] - read->captured_com[0][k]).norm());
  }
  auto plan = PlanInteraction(reference, {.online_optimization = false});
  ASSERT_TRUE(plan.ok()) << plan.error().message();
  double worst = 0;
  for (int k = 0; k < 121; ++k) {
    for (int c = 0; c < 2; ++c) {
      worst = std::max(worst, (plan->frames[k].com[c] - read->pendulum_com[c][k]).norm());
    }
  }
  EXPECT_LT(worst, 1e-4);
}

// The file edited, and the error it gives (file and key first).
std::string ErrorOf(const std::function<void(json&)>& edit) {
  json j = json::parse(Fixture().text);
  edit(j);
  auto read = CipcModelFromJson(j.dump(), "m.json");
  return read.ok() ? "(read)" : read.error().message();
}

TEST(CipcModelFile, BadFilesNameTheKey) {
  const auto starts = [](const std::string& message, const std::string& prefix) {
    return message.rfind(prefix, 0) == 0;
  };
  auto text = CipcModelFromJson("[1, 2", "m.json");
  ASSERT_FALSE(text.ok());
  EXPECT_TRUE(starts(text.error().message(),
                     "m.json: (file): cannot read the CIPC model: not a "
                     "JSON object"))
      << text.error().message();
  EXPECT_TRUE(starts(CipcModelFromJson("{\"format\": 1e400}", "m.json").error().message(),
                     "m.json: (file):"));
  const std::pair<std::function<void(json&)>, std::string> cases[] = {
      {[](json& j) { j["version"] = -1; }, "m.json: version:"},
      {[](json& j) { j["version"] = 7.5; }, "m.json: version:"},
      {[](json& j) { j["total_mass_kg"] = 0; },
       "m.json: total_mass_kg: cannot read the CIPC "
       "model: must be > 0"},
      {[](json& j) { j["takes"] = {"a.bvh"}; },
       "m.json: takes: cannot read the CIPC model: "
       "must be two strings"},
      {[](json& j) { j["take_paths"][1] = 3; },
       "m.json: take_paths[1]: cannot read the CIPC "
       "model: must be a string"},
      {[](json& j) { j["pendulums"][0]["length_m"] = "long"; },
       "m.json: pendulums[0].length_m: cannot read the CIPC model: must be a number"},
      {[](json& j) {
         j["pendulums"][1]["lqr_gain"] = {1, 2};
       },
       "m.json: pendulums[1].lqr_gain: cannot read the CIPC model: must be 3 numbers"},
      {[](json& j) { j["lqr_weights"].erase("force"); },
       "m.json: lqr_weights.force: cannot read the CIPC model: missing or of the wrong type"},
      {[](json& j) { j["start_state"][1] = json::array(); },
       "m.json: start_state[1][0]: cannot read the CIPC model: missing or of the wrong type"},
      {[](json& j) { j["keyframes"][2]["characters"] = 5; },
       "m.json: keyframes[2].characters[0]: cannot read the CIPC model: missing or of the wrong "
       "type"},
      {[](json& j) { j["keyframes"][3]["time_s"] = 0.0; },
       "m.json: keyframes[3].time_s: cannot read the CIPC model: keyframe times must increase"},
      {[](json& j) { j["reference"][0]["captured_com_m"][5] = {1.0}; },
       "m.json: reference[0].captured_com_m: cannot read the CIPC model: must be 2 numbers"},
      {[](json& j) {
         j["reference"][1]["pendulum_com_m"] = {{"x", 1}};
       },
       "m.json: reference[1].pendulum_com_m: cannot read the CIPC model: must be an array of "
       "points"},
  };
  for (const auto& [edit, prefix] : cases) {
    const std::string message = ErrorOf(edit);
    EXPECT_TRUE(starts(message, prefix)) << message << "\n  expected: " << prefix;
  }
}

}  // namespace
}  // namespace tandem::cipc
