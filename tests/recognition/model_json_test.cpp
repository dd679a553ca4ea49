#include "tandem/recognition/model_json.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace tandem::recognition {
namespace {

RecognizerModel SmallModel() {
  RecognizerModel model;
  ActionModel a;
  a.name = "wave";
  a.source_frames = 5;
  a.start_time = 1.25;
  a.frame_rate = 30.0;
  a.num_frames = 3;
  a.frames = {0, 2, 4};
  a.free = {7, 7, 31};
  for (int i = 0; i < 3 * kFeatureSize; ++i) a.example.push_back(0.01 * i);
  for (int m = 0; m < kNumMasks; ++m) a.threshold[m] = 0.1 + m;
  model.actions.push_back(a);
  return model;
}

TEST(ModelJsonTest, RoundTripsExactly) {
  const RecognizerModel model = SmallModel();
  auto back = ModelFromJson(ModelToJson(model), "m.json");
  ASSERT_TRUE(back.ok()) << back.error().message();
  ASSERT_EQ(back->actions.size(), 1u);
  const ActionModel& a = back->actions[0];
  EXPECT_EQ(a.name, "wave");
  EXPECT_EQ(a.num_frames, 3);
  EXPECT_EQ(a.frames, model.actions[0].frames);
  EXPECT_EQ(a.free, model.actions[0].free);
  EXPECT_EQ(a.example, model.actions[0].example);  // bit-exact doubles
  EXPECT_EQ(a.threshold, model.actions[0].threshold);
  EXPECT_EQ(a.start_time, 1.25);
  EXPECT_EQ(a.frame_rate, 30.0);
  EXPECT_EQ(back->options.alpha, model.options.alpha);
  EXPECT_EQ(back->options.negative_share, model.options.negative_share);
  EXPECT_EQ(back->features.velocity_scale, model.features.velocity_scale);
}

TEST(ModelJsonTest, ErrorsNameTheField) {
  const auto expect = [](const nlohmann::json& j, const std::string& where_part) {
    auto m = ModelFromJson(j.dump(), "m.json");
    ASSERT_FALSE(m.ok()) << where_part;
    EXPECT_NE(m.error().where.find(where_part), std::string::npos)
        << m.error().where << " / " << m.error().why;
  };
  const nlohmann::json good = nlohmann::json::parse(ModelToJson(SmallModel()));
  nlohmann::json j = good;
  j["version"] = 3;
  expect(j, "version");
  j = good;
  j["version"] = 1;  // before negative_share: refused with a hint to retrain
  {
    auto old = ModelFromJson(j.dump(), "m.json");
    ASSERT_FALSE(old.ok());
    EXPECT_NE(old.error().why.find("found 1"), std::string::npos) << old.error().why;
    EXPECT_NE(old.error().why.find("train the model again"), std::string::npos) << old.error().why;
  }
  j = good;
  j["options"].erase("negative_share");
  expect(j, "options.negative_share");
  j = good;
  j["options"]["negative_share"] = 1.5;
  expect(j, "options");
  j = good;
  j.erase("features");
  expect(j, "features");
  j = good;
  j["options"]["variance_share"] = 2.0;
  expect(j, "options");
  j = good;
  j["actions"][0]["threshold"].erase(0);
  expect(j, "actions[0].threshold");
  j = good;
  j["actions"][0]["free"].push_back(7);
  expect(j, "actions[0].free");
  j = good;
  j["actions"][0]["name"] = 3;
  expect(j, "actions[0].name");
  j = good;
  j["actions"][0]["frames"] = "x";
  expect(j, "actions[0]");
  j = good;
  j["actions"][0]["frame_rate"] = 0;
  expect(j, "actions[0].frame_rate");
  j = good;
  j["actions"] = nlohmann::json::array();
  expect(j, "actions");
  // what the fuzzer (fuzz/model_fuzz.cpp) found: numbers that nlohmann's conversions would make
  // undefined behaviour or wrap silently, and a number no double holds
  j = good;
  j["format"] = 3;  // json::value("format", "") would throw
  expect(j, "format");
  j = good;
  j["actions"][0]["free"][1] = 168353;
  expect(j, "actions[0].free[1]");
  j = good;
  j["actions"][0]["free"][0] = 7.5;
  expect(j, "actions[0].free[0]");
  j = good;
  j["actions"][0]["source_frames"] = 1e10;
  expect(j, "actions[0].source_frames");
  j = good;
  j["actions"][0]["frames"][2] = 5;  // source_frames is 5
  expect(j, "actions[0].frames[2]");
  j = good;
  j["actions"][0]["frames"][0] = -1;
  expect(j, "actions[0].frames[0]");
  j = good;
  j["options"]["hold"] = -0.1;
  expect(j, "options");
  j = good;
  j["actions"].push_back(j["actions"][0]);
  expect(j, "actions[1].name");
  {
    std::string text = ModelToJson(SmallModel());
    text.replace(text.find("1.25"), 4, "1e400");  // start_time
    auto huge = ModelFromJson(text, "m.json");
    ASSERT_FALSE(huge.ok());
    EXPECT_EQ(huge.error().where, "m.json");
    EXPECT_NE(huge.error().why.find("not valid JSON"), std::string::npos) << huge.error().why;
  }
  auto junk = ModelFromJson("[1, 2", "m.json");
  ASSERT_FALSE(junk.ok());
  EXPECT_EQ(junk.error().where, "m.json");
}

}  // namespace
}  // namespace tandem::recognition
