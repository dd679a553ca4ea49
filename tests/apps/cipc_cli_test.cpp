// tandem cipc analyze end to end: the fit figures as JSON, the model file, precise one-line
// errors for takes that do not pair up.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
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

TEST_F(CipcCliTest, UsageErrors) {
  for (const char* args : {"cipc", "cipc analyze", "cipc analyze a.bvh"}) {
    const CliRun r = Tandem(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
}

}  // namespace
