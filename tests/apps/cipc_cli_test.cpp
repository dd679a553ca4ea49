// tandem cipc analyze and synth end to end: the fit figures as JSON, the model file, the
// synthesized characters and their figures, precise one-line errors for takes that do not pair
// up and for bad model files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_run.h"
#include "mocap_data.h"

namespace {

namespace fs = std::filesystem;

using tandem::testing::CliRun;

std::string Quote(const std::string& s) { return tandem::testing::ShellQuote(s); }

CliRun Tandem(const std::string& args) { return tandem::testing::RunCli(TANDEM_CLI_PATH, args); }

std::string Mocap(const char* name) { return Quote((tandem::testing::MocapDir() / name).string()); }

class CipcCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tandem_cipc_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(CipcCliTest, AnalyzeWritesModelAndPrintsFigures) {
  const fs::path out = dir_ / "model.json";
  const CliRun r = Tandem("cipc analyze " + Mocap("cmu_60_10_salsa_take10_personA_scaled.bvh") +
                          " " + Mocap("cmu_61_10_salsa_take10_personB_scaled.bvh") + " -o " +
                          Quote(out.string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["com_rms_m"].size(), 2u);
  for (const auto& rms : j["com_rms_m"]) EXPECT_LE(rms.get<double>(), 0.03);
  EXPECT_GT(j["realtime_factor"].get<double>(), 0.0);
  EXPECT_EQ(j["frames"], 1197);
  std::ifstream file(out);
  const auto model = nlohmann::json::parse(file);
  EXPECT_EQ(model["format"], "tandem-cipc-model");
  EXPECT_EQ(model["keyframes"].size(), j["keyframes"]);
  EXPECT_EQ(model["reference"][0]["pendulum_com_m"].size(), 1197u);
  EXPECT_EQ(model["figures"]["com_rms_m"], j["com_rms_m"]);
}

TEST_F(CipcCliTest, MismatchedTakesGiveOneLineErrorNamingBoth) {
  const fs::path out = dir_ / "model.json";
  const std::string a = Mocap("cmu_60_10_salsa_take10_personA_scaled.bvh");
  const std::string b = Mocap("cmu_61_05_salsa_take05_personB_scaled.bvh");
  const CliRun r = Tandem("cipc analyze " + a + " " + b + " -o " + Quote(out.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("cmu_60_10_salsa_take10_personA_scaled.bvh and "), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("lengths differ (1197 and 1678 frames)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CipcCliTest, SkeletonWithoutLimbsAndMissingFileAreOneLine) {
  const fs::path out = dir_ / "model.json";
  const std::string fixture = Mocap("parser_pybvh_rotation_first_root.bvh");
  const CliRun limbs =
      Tandem("cipc analyze " + fixture + " " + fixture + " -o " + Quote(out.string()));
  EXPECT_EQ(limbs.exit_code, 1);
  EXPECT_EQ(std::count(limbs.err.begin(), limbs.err.end(), '\n'), 1) << limbs.err;
  EXPECT_NE(limbs.err.find("parser_pybvh_rotation_first_root.bvh: cannot analyse the two-person "
                           "capture: cannot build the body model"),
            std::string::npos)
      << limbs.err;
  const CliRun missing = Tandem("cipc analyze " + Quote((dir_ / "none.bvh").string()) + " " +
                                fixture + " -o " + Quote(out.string()));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("none.bvh"), std::string::npos) << missing.err;
  EXPECT_FALSE(fs::exists(out));
}

// One analysis of the take-10 pair for the synth tests.
class CipcSynthCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("tandem_cipc_synth_cli_" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    const CliRun r = Tandem("cipc analyze " + Mocap("cmu_60_10_salsa_take10_personA_scaled.bvh") +
                            " " + Mocap("cmu_61_10_salsa_take10_personB_scaled.bvh") + " -o " +
                            Quote(Model()) + " --quiet");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static std::string Model() { return (*dir_ / "model.json").string(); }
  static nlohmann::json ReadJson(const fs::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
  }
  // model.json with one edit applied
  static std::string EditedModel(const std::string& name,
                                 const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = ReadJson(Model());
    edit(j);
    const fs::path p = *dir_ / name;
    std::ofstream(p) << j.dump();
    return p.string();
  }
  static void ExpectOneLineError(const CliRun& r, const std::string& part) {
    EXPECT_EQ(r.exit_code, 1) << r.out;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(part), std::string::npos) << r.err;
  }
  static inline fs::path* dir_ = nullptr;
};

// Issue 6 acceptance on take 10 with D = 0.2 m, W = 0.3 rad/s: distance RMS <= 5 cm and
// clearly lower than without Eq. 7; foot skate at least 50 % below the stitch baseline; no foot
// more than 1 cm below the floor; both characters written.
TEST_F(CipcSynthCliTest, SynthWritesBothCharactersAndMeetsTheFigures) {
  const fs::path out = *dir_ / "synth";
  const CliRun r = Tandem("cipc synth " + Quote(Model()) + " -o " + Quote(out.string()) +
                          " --distance-offset 0.2 --turn-offset 0.3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_LE(j["distance_rms_m"].get<double>(), 0.05);
  EXPECT_LT(j["distance_rms_m"].get<double>(),
            0.6 * j["distance_rms_without_online_opt_m"].get<double>());
  EXPECT_LE(j["foot_skate_m"].get<double>(), 0.5 * j["foot_skate_stitch_m"].get<double>());
  EXPECT_GT(j["foot_skate_stitch_m"].get<double>(), 0.0);
  EXPECT_GE(j["lowest_foot_above_floor_m"].get<double>(), -0.01);
  EXPECT_GT(j["contact_foot_frames"].get<int>(), 500);
  EXPECT_EQ(ReadJson(out / "summary.json"), j);
  for (const char* f :
       {"character_a.bvh", "character_b.bvh", "character_a.glb", "character_b.glb"}) {
    EXPECT_GT(fs::file_size(out / f), 1000u) << f;
  }
  // both BVHs are read back on the original skeletons, every frame
  for (const char* f : {"character_a.bvh", "character_b.bvh"}) {
    const CliRun info = Tandem("info " + Quote((out / f).string()) + " --json");
    ASSERT_EQ(info.exit_code, 0) << info.err;
    EXPECT_EQ(nlohmann::json::parse(info.out)["frames"], 1197) << info.out;
  }
  std::ifstream csv(out / "metrics.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("frame,time_s,distance_m,desired_distance_m,", 0), 0u) << header;
  EXPECT_NE(header.find("foot_skate_a_m"), std::string::npos);
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 1197);

  // the baseline: the same plan, the captured limbs; its skate is the comparison figure above
  const CliRun s =
      Tandem("cipc synth " + Quote(Model()) + " -o " + Quote((*dir_ / "stitch").string()) +
             " --distance-offset 0.2 --turn-offset 0.3 --baseline stitch --json");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto b = nlohmann::json::parse(s.out);
  EXPECT_EQ(b["baseline"], "stitch");
  EXPECT_DOUBLE_EQ(b["foot_skate_m"].get<double>(), j["foot_skate_stitch_m"].get<double>());
  EXPECT_DOUBLE_EQ(b["distance_rms_m"].get<double>(), j["distance_rms_m"].get<double>());
  const CliRun off =
      Tandem("cipc synth " + Quote(Model()) + " -o " + Quote((*dir_ / "off").string()) +
             " --distance-offset 0.2 --turn-offset 0.3 --no-online-opt --json");
  ASSERT_EQ(off.exit_code, 0) << off.err;
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(off.out)["distance_rms_m"].get<double>(),
                   j["distance_rms_without_online_opt_m"].get<double>());
}

TEST_F(CipcSynthCliTest, TakesThatDoNotMatchTheModel) {
  const std::string out = Quote((*dir_ / "bad").string());
  const std::string m = Quote(Model());
  // other takes: lengths differ from the model's
  ExpectOneLineError(Tandem("cipc synth " + m + " -o " + out + " --takes " +
                            Mocap("cmu_60_05_salsa_take05_personA_scaled.bvh") + " " +
                            Mocap("cmu_61_05_salsa_take05_personB_scaled.bvh")),
                     "the takes do not match the CIPC model: the takes have 1678 frames, the "
                     "model 1197");
  // the partners swapped: same length, other COMs
  ExpectOneLineError(Tandem("cipc synth " + m + " -o " + out + " --takes " +
                            Mocap("cmu_61_10_salsa_take10_personB_scaled.bvh") + " " +
                            Mocap("cmu_60_10_salsa_take10_personA_scaled.bvh")),
                     "the model was fitted to other takes");
  // one take from another capture
  ExpectOneLineError(Tandem("cipc synth " + m + " -o " + out + " --takes " +
                            Mocap("cmu_60_10_salsa_take10_personA_scaled.bvh") + " " +
                            Mocap("cmu_61_05_salsa_take05_personB_scaled.bvh")),
                     "lengths differ (1197 and 1678 frames)");
  // a skeleton without legs
  const std::string fixture = Mocap("parser_pybvh_rotation_first_root.bvh");
  ExpectOneLineError(
      Tandem("cipc synth " + m + " -o " + out + " --takes " + fixture + " " + fixture),
      "cannot build the body model");
  // the model's takes are gone
  const std::string moved = EditedModel("moved.json", [](nlohmann::json& j) {
    j["take_paths"] = {"/nonexistent/a.bvh", "/nonexistent/b.bvh"};
    j["takes"] = {"a.bvh", "b.bvh"};
  });
  ExpectOneLineError(Tandem("cipc synth " + Quote(moved) + " -o " + out),
                     "cannot find the captured take");
  EXPECT_FALSE(fs::exists(*dir_ / "bad"));
}

TEST_F(CipcSynthCliTest, BadModelFiles) {
  const std::string out = Quote((*dir_ / "bad").string());
  const auto synth = [&](const std::string& model) {
    return Tandem("cipc synth " + Quote(model) + " -o " + out);
  };
  const fs::path text = *dir_ / "text.json";
  std::ofstream(text) << "not json {";
  ExpectOneLineError(synth(text.string()),
                     "text.json: (file): cannot read the CIPC model: not a JSON object");
  ExpectOneLineError(
      synth(EditedModel("v1.json", [](nlohmann::json& j) { j["version"] = 1; })),
      "v1.json: version: cannot read the CIPC model: is 1, this tandem reads version 2");
  ExpectOneLineError(
      synth(EditedModel("format.json", [](nlohmann::json& j) { j["format"] = "other"; })),
      "format.json: format:");
  // not a string, and a count no int holds: once an uncaught exception and undefined behaviour
  ExpectOneLineError(synth(EditedModel("format3.json", [](nlohmann::json& j) { j["format"] = 3; })),
                     "format3.json: format:");
  ExpectOneLineError(
      synth(EditedModel("frames.json", [](nlohmann::json& j) { j["num_frames"] = 1e10; })),
      "frames.json: frame_rate_hz / num_frames:");
  ExpectOneLineError(
      synth(EditedModel("nokeys.json",
                        [](nlohmann::json& j) {
                          j["keyframes"][4]["characters"][1].erase("desired_distance_m");
                        })),
      "nokeys.json: keyframes[4].characters[1].desired_distance_m: cannot read the CIPC model: "
      "missing or of the wrong type");
  ExpectOneLineError(
      synth(EditedModel("gain.json",
                        [](nlohmann::json& j) { j["pendulums"][0]["lqr_gain"][1] = 5.0; })),
      "gain.json: pendulums[0].lqr_gain:");
  ExpectOneLineError(
      synth(EditedModel("mass.json",
                        [](nlohmann::json& j) { j["pendulums"][1]["length_m"] = -1.0; })),
      "mass.json: pendulum 2: length: cannot read the CIPC model: must be > 0");
  ExpectOneLineError(
      synth(EditedModel("short.json",
                        [](nlohmann::json& j) { j["reference"][1]["pendulum_com_m"].erase(0); })),
      "short.json: reference[1].pendulum_com_m: cannot read the CIPC model: has 1196 points, "
      "num_frames is 1197");
  ExpectOneLineError(
      synth(EditedModel("keys.json",
                        [](nlohmann::json& j) {
                          j["keyframes"][10]["characters"][0]["desired_distance_m"] = 3.0;
                        })),
      "keys.json: reference: cannot read the CIPC model: the pendulum COMs do not follow");
  ExpectOneLineError(Tandem("cipc synth " + Quote(Model()) + " -o " + out + " --baseline magic"),
                     "--baseline: \"magic\" is not a baseline");
  EXPECT_FALSE(fs::exists(*dir_ / "bad"));
}

TEST_F(CipcCliTest, UsageErrors) {
  for (const char* args :
       {"cipc", "cipc analyze", "cipc analyze a.bvh", "cipc synth", "cipc synth model.json"}) {
    const CliRun r = Tandem(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
}

}  // namespace
