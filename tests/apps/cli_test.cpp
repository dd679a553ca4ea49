// The tandem executable end to end: exit codes, one-line errors, --json output, conversions of
// every shared capture file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.h"
#include "error_spread.h"
#include "mocap_data.h"
#include "tandem/anim/body_model.h"
#include "tandem/anim/sampling.h"
#include "tandem/io/bvh.h"

namespace {

namespace fs = std::filesystem;

using tandem::testing::CliRun;

std::string Quote(const std::string& s) { return tandem::testing::ShellQuote(s); }

CliRun Tandem(const std::string& args) { return tandem::testing::RunCli(TANDEM_CLI_PATH, args); }

fs::path Example() { return tandem::testing::SourceDir() / "examples" / "walk_wave.bvh"; }

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tandem_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(CliTest, HelpExitsZero) {
  for (const char* args : {"--help", "info --help", "convert --help"}) {
    const CliRun r = Tandem(args);
    EXPECT_EQ(r.exit_code, 0) << args;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << args;
  }
}

TEST_F(CliTest, UsageErrorsAreOneLineAndNonZero) {
  for (const char* args : {"", "frobnicate", "info", "convert a.bvh", "info x.bvh --scale -2"}) {
    const CliRun r = Tandem(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
}

TEST_F(CliTest, InfoJsonOnExample) {
  const CliRun r = Tandem("info --json " + Quote(Example().string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["joints"], 21);
  EXPECT_EQ(j["dof"], 66);
  EXPECT_EQ(j["frames"], 121);
  EXPECT_NEAR(j["frame_rate"].get<double>(), 30.0, 1e-3);
  EXPECT_NEAR(j["duration"].get<double>(), 4.0, 1e-3);
  EXPECT_EQ(j["unit"], "centimetres");
  EXPECT_NEAR(j["scale"].get<double>(), 0.01, 1e-12);
  EXPECT_NEAR(j["standing_height_m"].get<double>(), 1.69, 0.01);
  EXPECT_EQ(j["bounds_min_m"].size(), 3u);
  EXPECT_GT(j["bounds_max_m"][2].get<double>(), 1.6);
}

TEST_F(CliTest, InfoHumanReadableAndScaleOverride) {
  const CliRun r = Tandem("info " + Quote(Example().string()) + " --scale 0.0254");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("inches (0.0254 m per unit, from --scale)"), std::string::npos) << r.out;
}

TEST_F(CliTest, BadFileGivesOneLineWithPlace) {
  const fs::path bad = dir_ / "bad.bvh";
  FILE* f = std::fopen(bad.c_str(), "w");
  std::fputs("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Wrotation\n}\n", f);
  std::fclose(f);
  const CliRun r = Tandem("info " + Quote(bad.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "tandem: " + bad.string() +
                       ":5:12: cannot read BVH: unknown channel name 'Wrotation' (CHANNELS 1 "
                       "lists 0 so far)\n");
  const CliRun missing = Tandem("info " + Quote((dir_ / "none.bvh").string()));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("no such file"), std::string::npos);
}

TEST_F(CliTest, ConvertRangeAndFps) {
  const fs::path out = dir_ / "cut.bvh";
  const CliRun r = Tandem("convert " + Quote(Example().string()) + " " + Quote(out.string()) +
                          " --range 1:3 --fps 60 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 121);
  EXPECT_NEAR(j["duration"].get<double>(), 2.0, 1e-3);
  auto clip = tandem::io::ReadBvh(out);
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  EXPECT_EQ(clip->motion.num_frames, 121);
  EXPECT_NEAR(clip->motion.frame_rate, 60.0, 1e-6);
  EXPECT_EQ(clip->info.unit, tandem::io::LengthUnit::kCentimetres);
}

TEST_F(CliTest, ConvertRejectsBadArguments) {
  const std::string in = Quote(Example().string());
  const std::string out = Quote((dir_ / "x.bvh").string());
  for (const std::string& args :
       {"convert " + in + " " + Quote((dir_ / "x.fbx").string()),
        "convert " + in + " " + out + " --range 3", "convert " + in + " " + out + " --range 3:1",
        "convert " + in + " " + out + " --range 10:20", "convert " + in + " " + out + " --fps 0",
        "convert " + in + " " + Quote("/nonexistent/dir/x.bvh")}) {
    const CliRun r = Tandem(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "x.bvh"));
}

// The acceptance run: info --json and both conversions on every shared capture file.
TEST_F(CliTest, EveryCaptureFile) {
  for (const fs::path& file : tandem::testing::MocapFiles()) {
    SCOPED_TRACE(file.filename().string());
    const CliRun info = Tandem("info --json " + Quote(file.string()));
    ASSERT_EQ(info.exit_code, 0) << info.err;
    const auto j = nlohmann::json::parse(info.out);
    for (const char* key : {"joints", "dof", "frames", "frame_rate", "duration", "unit", "scale",
                            "standing_height_m", "bounds_min_m", "bounds_max_m"}) {
      EXPECT_TRUE(j.contains(key)) << key;
    }
    const fs::path bvh = dir_ / "out.bvh";
    const fs::path glb = dir_ / "out.glb";
    const CliRun to_bvh = Tandem("convert " + Quote(file.string()) + " " + Quote(bvh.string()));
    EXPECT_EQ(to_bvh.exit_code, 0) << to_bvh.err;
    const CliRun to_glb = Tandem("convert " + Quote(file.string()) + " " + Quote(glb.string()));
    EXPECT_EQ(to_glb.exit_code, 0) << to_glb.err;
    auto back = tandem::io::ReadBvh(bvh);
    ASSERT_TRUE(back.ok()) << back.error().message();
    EXPECT_EQ(back->motion.num_frames, j["frames"].get<int>());
    EXPECT_GT(fs::file_size(glb), 1000u);
  }
}

}  // namespace

namespace {

// Issue 5's LS scenario end to end (examples/hang.toml): a performer standing on the floor
// drives a character hanging from a bar; legs follow the example (x = 1), arms the performer
// (x = 0), and the gripping hand stays on the bar after repair, in the pose and in the
// simulated character. Tandem's own performer, then a shared capture on another rig.
TEST_F(CliTest, HangScenarioKeepsTheGripOnTheBar) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "hang.toml";
  const std::string performers[] = {
      "", (tandem::testing::MocapDir() / "bandai2_wave-right-hand_normal_001.bvh").string()};
  for (const std::string& performer : performers) {
    const CliRun r =
        Tandem("run " + Quote(scene.string()) + " -o " + Quote(dir_.string()) +
               " --duration 2 --json" + (performer.empty() ? "" : " --motion " + Quote(performer)));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    const auto& ls = j["characters"][0]["ls"];
    ASSERT_TRUE(ls.is_object()) << r.out;
    EXPECT_GT(ls["constrained_frames"].get<int>(), 50) << performer;
    EXPECT_GT(ls["constraint_error_before_max_m"].get<double>(), 0.3) << performer;
    EXPECT_LT(ls["constraint_error_max_m"].get<double>(), 0.01) << performer;
    EXPECT_LT(ls["simulated_constraint_error_max_m"].get<double>(), 0.01) << performer;
    for (const char* leg : {"thigh_l", "shank_r", "foot_l"}) {
      EXPECT_EQ(ls["x"][leg]["min"].get<double>(), 1.0) << leg << " " << performer;
    }
    for (const char* arm : {"upper_arm_l", "forearm_r", "hand_r"}) {
      EXPECT_EQ(ls["x"][arm]["max"].get<double>(), 0.0) << arm << " " << performer;
    }
  }
}

// metrics.csv of `tandem run` (docs/cli.md): the header's column names and a row of numbers per
// output frame.
struct MetricsCsv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  // the column named `name` (a missing one fails the test, and rows' .at() then throws)
  std::size_t Column(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << name;
    return static_cast<std::size_t>(it - header.begin());
  }
};

MetricsCsv ReadMetricsCsv(const fs::path& file) {
  MetricsCsv csv;
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line)) return csv;
  std::istringstream head(line);
  for (std::string cell; std::getline(head, cell, ',');) csv.header.push_back(cell);
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::vector<double>& v = csv.rows.emplace_back();
    for (std::string cell; std::getline(row, cell, ',');) v.push_back(std::stod(cell));
  }
  return csv;
}

// The physically hanging character (examples/hang_physical.toml): the grip carries the body, the
// KD weights count from the gripping hand, and a ball swings the body on the grip.
TEST_F(CliTest, PhysicalHangHoldsTheBarAndSwingsWhenHit) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "hang_physical.toml";
  const CliRun r =
      Tandem("run " + Quote(scene.string()) + " -o " + Quote(dir_.string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& c = j["characters"][0];
  EXPECT_FALSE(c["fell"].get<bool>());
  EXPECT_EQ(c["divergences"].get<int>(), 0);
  ASSERT_EQ(c["grips"].size(), 1u) << r.out;
  const auto& grip = c["grips"][0];
  EXPECT_EQ(grip["body"], "hand_l");
  EXPECT_NEAR(grip["held_s"].get<double>(), j["sim_time_s"].get<double>(), 0.01);
  EXPECT_LT(grip["error_max_m"].get<double>(), 0.01) << "the wrist left the bar";
  EXPECT_LT(c["ls"]["simulated_constraint_error_max_m"].get<double>(), 0.01);

  // metrics.csv: y per body, the root's height, the pelvis's tracking error over time
  const MetricsCsv csv = ReadMetricsCsv(dir_ / "metrics.csv");
  ASSERT_FALSE(csv.rows.empty());
  const std::size_t time = csv.Column("time_s"), root = csv.Column("hanger.root_height_m"),
                    y_foot = csv.Column("hanger.y.foot_l"), y_hand = csv.Column("hanger.y.hand_l"),
                    pelvis = csv.Column("hanger.error_m.pelvis");
  double before_hit = 0, after_hit = 0, lowest_root = 1e9, largest_leg_y = 0, lowest_hand_y = 1;
  for (const std::vector<double>& v : csv.rows) {
    const double t = v.at(time);
    if (t < 0.1) continue;  // the first frames: the weights ramp from their start
    lowest_root = std::min(lowest_root, v.at(root));
    largest_leg_y = std::max(largest_leg_y, v.at(y_foot));
    if (t < 3.0) lowest_hand_y = std::min(lowest_hand_y, v.at(y_hand));
    if (t >= 2.0 && t < 3.0) before_hit = std::max(before_hit, v.at(pelvis));
    if (t >= 3.1 && t < 4.0) after_hit = std::max(after_hit, v.at(pelvis));
  }
  EXPECT_GT(lowest_root, 1.0) << "the body sank toward the floor";
  EXPECT_LT(largest_leg_y, 0.01) << "the legs, seven bodies from the grip, should be dynamic";
  EXPECT_GT(lowest_hand_y, 0.99) << "the gripping hand is the support (y = 1)";
  EXPECT_GT(after_hit, 1.5 * before_hit) << "the ball did not swing the body";
}

// examples/hang_letgo.toml: the hanging character of hang_physical.toml lets go at 3.5 s. The
// LS constraint on the gripping hand ends with the grip (control::CreateLsPolicy), so the hand
// is free: the repair no longer puts it on the bar, it is no longer a support (y), and the body
// drops to the floor. Without the coupling the repaired hand stayed on the bar, touching it, as
// a y = 1 support whose servo held the body up (the pelvis 2 cm lower, the wrist 3.5 cm off).
TEST_F(CliTest, HangLetGoDropsTheBodyFromTheBar) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "hang_letgo.toml";
  const CliRun r =
      Tandem("run " + Quote(scene.string()) + " -o " + Quote(dir_.string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& c = j["characters"][0];
  EXPECT_EQ(c["divergences"].get<int>(), 0);
  ASSERT_EQ(c["grips"].size(), 1u) << r.out;
  const auto& grip = c["grips"][0];
  const double let_go = 3.5;  // [s] the grip's end
  EXPECT_NEAR(grip["held_s"].get<double>(), let_go, 0.01);
  EXPECT_LT(grip["error_max_m"].get<double>(), 0.01) << "the wrist left the bar while holding";
  // the policy's constraint held over the frames before the let-go only
  const auto& ls = c["ls"];
  EXPECT_NEAR(ls["constrained_frames"].get<int>(), let_go * 30, 1.5);  // stand_wave.bvh: 30 Hz
  EXPECT_LT(ls["constraint_error_max_m"].get<double>(), 0.01);

  const MetricsCsv csv = ReadMetricsCsv(dir_ / "metrics.csv");
  ASSERT_FALSE(csv.rows.empty());
  const std::size_t time = csv.Column("time_s"), root = csv.Column("hanger.root_height_m"),
                    wrist = csv.Column("hanger.grip_distance_m.0"),
                    y_hand = csv.Column("hanger.y.hand_l");
  double held_wrist = 0, hanging_root = 1e9, free_wrist = 0, lowest_root = 1e9, falling_hand_y = 0;
  for (const std::vector<double>& v : csv.rows) {
    const double t = v.at(time);
    if (t < let_go) {
      held_wrist = std::max(held_wrist, v.at(wrist));
      if (t >= 0.1) hanging_root = std::min(hanging_root, v.at(root));
    } else {
      free_wrist = std::max(free_wrist, v.at(wrist));
      lowest_root = std::min(lowest_root, v.at(root));
    }
    // in the air, 0.1 s after letting go (the weights' filter has let the hand's y go by then)
    if (t >= let_go + 0.1 && t < let_go + 0.15) {
      falling_hand_y = std::max(falling_hand_y, v.at(y_hand));
    }
  }
  RecordProperty("free_wrist_from_bar_max_m", std::to_string(free_wrist));
  RecordProperty("pelvis_drop_m", std::to_string(hanging_root - lowest_root));
  EXPECT_LT(held_wrist, 0.01) << "the wrist left the bar before letting go";
  EXPECT_GT(hanging_root, 1.0) << "the body did not hang before letting go";
  EXPECT_GT(free_wrist, 0.3) << "the hand did not come away from the bar";
  // the feet hang 1 m above the floor; landed on them, the pelvis dips to 0.79 m (measured)
  EXPECT_GT(hanging_root - lowest_root, 0.3) << "the body did not drop";
  EXPECT_LT(falling_hand_y, 0.05) << "the hand that let go is still a support";
}

// examples/hang_letgo.toml for 6 s: after the drop the feet touch the floor, which the performer
// stands on, so they are constrained for the character too (control/ls_stream.h): x goes to 0 on
// the legs, the root to the performer's, and the character stands. With the character's
// constraint states from the example's constraints only, the landed feet stayed "free", the
// legs and the root kept the hanging example's, the foot servos pulled the feet toward it and
// the body fell over (pelvis 0.13 m at 5.48 s), then was thrown back up to 0.61 m at 5.83 s.
TEST_F(CliTest, HangLetGoLandsAndStandsOnTheFeetItTouchesWith) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "hang_letgo.toml";
  const CliRun r = Tandem("run " + Quote(scene.string()) + " -o " + Quote(dir_.string()) +
                          " --duration 6 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& c = j["characters"][0];
  EXPECT_FALSE(c["fell"].get<bool>());
  EXPECT_EQ(c["divergences"].get<int>(), 0);
  EXPECT_LT(c["grips"][0]["error_max_m"].get<double>(), 0.01);
  EXPECT_EQ(c["ls"]["frames"].get<int>(), 181);  // the run reaches stand_wave.bvh's last frame
  EXPECT_LT(c["ls"]["x"]["shank_l"]["min"].get<double>(), 0.01);

  const MetricsCsv csv = ReadMetricsCsv(dir_ / "metrics.csv");
  ASSERT_FALSE(csv.rows.empty());
  const std::size_t time = csv.Column("time_s"), root = csv.Column("hanger.root_height_m"),
                    x_thigh = csv.Column("hanger.x.thigh_l"),
                    x_shank = csv.Column("hanger.x.shank_r"),
                    foot_l = csv.Column("hanger.touching.foot_l"),
                    foot_r = csv.Column("hanger.touching.foot_r");
  double landed = -1, lowest = 1e9, highest = 0, x_largest = 0;
  int untouched = 0;
  for (const std::vector<double>& v : csv.rows) {
    const double t = v.at(time);
    if (t < 3.5) {
      EXPECT_EQ(v.at(x_thigh), 1.0) << t;  // hanging: the legs follow the example
      EXPECT_EQ(v.at(foot_l) + v.at(foot_r), 0.0) << t;
      continue;
    }
    if (landed < 0 && v.at(foot_l) + v.at(foot_r) > 0) landed = t;
    if (landed < 0 || t < landed + 0.5) continue;
    lowest = std::min(lowest, v.at(root));
    highest = std::max(highest, v.at(root));
    // held up by nothing but its feet, it may take a step or two to find its balance; a second
    // and a half after landing it stands on both
    if (t < landed + 1.5) continue;
    x_largest = std::max({x_largest, v.at(x_thigh), v.at(x_shank)});
    untouched += v.at(foot_l) + v.at(foot_r) < 2;
  }
  RecordProperty("landed_s", std::to_string(landed));
  RecordProperty("pelvis_after_landing_min_m", std::to_string(lowest));
  RecordProperty("pelvis_after_landing_max_m", std::to_string(highest));
  RecordProperty("leg_x_after_landing_max", std::to_string(x_largest));
  ASSERT_GT(landed, 3.5) << "the feet never touched the floor";
  EXPECT_LT(landed, 3.9);  // 0.25 s of free fall
  EXPECT_EQ(untouched, 0) << "the feet left the floor after landing";
  EXPECT_LT(x_largest, 0.01) << "the landed legs still follow the example";
  // standing: the performer's pelvis height (0.96 m), neither lying nor thrown back up
  EXPECT_GT(lowest, 0.85);
  EXPECT_LT(highest, 1.1);
}

// examples/hang_follow.toml: the performer waves 1.5 s later and at 0.8 times the tempo of the
// example's wave; while the recognizer follows, q_exp's time is where the performer is in the
// example (the example's own clock would be 1.8-2.4 s off over the same frames).
TEST_F(CliTest, HangFollowScenarioTracksThePerformersWave) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "hang_follow.toml";
  const CliRun r =
      Tandem("run " + Quote(scene.string()) + " -o " + Quote(dir_.string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& ls = j["characters"][0]["ls"];
  ASSERT_TRUE(ls.is_object()) << r.out;
  EXPECT_EQ(ls["example_clock"], "recognizer");
  EXPECT_LT(ls["constraint_error_max_m"].get<double>(), 0.01);
  const auto times = ls["example_times"].get<std::vector<double>>();
  const auto followed = ls["followed"].get<std::vector<int>>();
  ASSERT_EQ(times.size(), followed.size());
  const double rate = 30;  // stand_wave_late.bvh
  std::vector<double> errors;
  for (std::size_t f = 0; f < times.size(); ++f) {
    if (!followed[f]) continue;
    const double performer_in_example = std::max(0.0, 0.8 * (f / rate - 1.5));
    errors.push_back(std::abs(times[f] - performer_in_example));
  }
  // the wave is performed over 2.75-6.0 s: most of it followed
  ASSERT_GT(errors.size(), 60u);
  const tandem::testing::ErrorSpread spread = tandem::testing::SpreadOf(errors);
  EXPECT_LT(spread.median, 0.1);
  EXPECT_LT(spread.max, 0.3);
}

// events.jsonl says when a body touches something: once per footfall, although the solver's
// contacts of a planted foot come and go every few milliseconds (before the 0.1 s gap this
// scene logged 119 contact_begin events, 117 of them the right foot).
TEST_F(CliTest, ContactEventsAreOnePerTouch) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "ball_hit.toml";
  const CliRun r = Tandem("run " + Quote(scene.string()) + " -o " + Quote(dir_.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream events(dir_ / "events.jsonl");
  ASSERT_TRUE(events) << "no events.jsonl";
  int foot = 0, ball = 0;
  for (std::string line; std::getline(events, line);) {
    const auto e = nlohmann::json::parse(line);
    if (e["kind"] != "contact_begin") continue;
    const std::string detail = e["detail"];
    foot += detail.starts_with("foot_") && detail.ends_with("touches ground");
    ball += detail.ends_with("touches ball");
  }
  RecordProperty("foot_contact_begins", std::to_string(foot));
  // 4 s of walk_wave.bvh: measured 7 footfalls of the right foot (the left stays planted)
  EXPECT_GE(foot, 4);
  EXPECT_LE(foot, 10);
  EXPECT_GE(ball, 1);  // the ball hits the chest at 1.5 s
  EXPECT_LE(ball, 5);  // thorax, abdomen, an arm: each body once
}

// A supervised walker (examples/bump.toml): kinematic on its passive floor, dynamic from the
// step after the ball touches it, back on its clip once it has followed the walk through.
TEST_F(CliTest, BumpSwitchesToPhysicsAtTheTouchAndBack) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "bump.toml";
  const CliRun r = Tandem("run " + Quote(scene.string()) + " -o " + Quote(dir_.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream events(dir_ / "events.jsonl");
  double first_touch = -1;
  std::vector<nlohmann::json> switches;
  for (std::string line; std::getline(events, line);) {
    const auto e = nlohmann::json::parse(line);
    if (e["kind"] == "contact_begin" && first_touch < 0 &&
        e["detail"].get<std::string>().ends_with("touches ball")) {
      first_touch = e["time_s"];
    }
    if (e["kind"] == "controller_switch") switches.push_back(e);
  }
  ASSERT_GE(first_touch, 1.5);
  ASSERT_EQ(switches.size(), 2u);
  EXPECT_NEAR(switches[0]["time_s"].get<double>(), first_touch, 1e-6);  // at the touching step
  EXPECT_TRUE(switches[0]["detail"].get<std::string>().starts_with("K->D walk -> walk.tracking"));
  EXPECT_TRUE(switches[1]["detail"].get<std::string>().starts_with("D->K walk.tracking -> walk"));
  // measured: back at 2.89 s, 1.2 s after the touch (1 s of settling)
  EXPECT_GT(switches[1]["time_s"].get<double>(), first_touch + 1.0);
  EXPECT_LT(switches[1]["time_s"].get<double>(), first_touch + 2.0);
  std::ifstream f(dir_ / "summary.json");
  const auto summary = nlohmann::json::parse(f);
  const auto& walker = summary["characters"][0];
  EXPECT_EQ(walker["controller_switches"].size(), 2u);
  EXPECT_EQ(walker["controller_switches"][0]["transition"], "K->D");
  EXPECT_FALSE(walker["fell"].get<bool>());
  // measured 0.5 cm mean, 8.1 cm max
  EXPECT_LT(walker["tracking_error_mean_m"].get<double>(), 0.01);
  EXPECT_LT(walker["tracking_error_max_m"].get<double>(), 0.16);
  // metrics.csv: the controller of every frame
  std::ifstream csv(dir_ / "metrics.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_NE(header.find(",walker.controller,walker.dynamic"), std::string::npos);
  int tracking_frames = 0;
  for (std::string line; std::getline(csv, line);) {
    tracking_frames += line.find(",walk.tracking,1") != std::string::npos;
  }
  EXPECT_GT(tracking_frames, 60);  // 1.2 s at 60 Hz
  // the replay's states say which controller has the walker (the viewer's HUD line)
  std::ifstream replay(dir_ / "replay.html");
  const std::string html((std::istreambuf_iterator<char>(replay)), {});
  EXPECT_NE(html.find(R"("controller":"walk.tracking","dynamic":true)"), std::string::npos);
  EXPECT_NE(html.find(R"("controller":"walk","dynamic":false)"), std::string::npos);
}

// examples/trip.toml: the walker steps on the ball, goes dynamic, falls with its hands out
// before its head reaches the ground, lies still, gets up by a CMU 140 get-up capture and walks
// on.
TEST_F(CliTest, TripFallsOnItsHandsGetsUpAndWalksOn) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "trip.toml";
  const CliRun r = Tandem("run " + Quote(scene.string()) + " -o " + Quote(dir_.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream events(dir_ / "events.jsonl");
  std::vector<std::string> transitions;
  double hands = -1, head = -1, fall = -1;
  for (std::string line; std::getline(events, line);) {
    const auto e = nlohmann::json::parse(line);
    const std::string detail = e["detail"];
    const double t = e["time_s"];
    if (e["kind"] == "controller_switch") transitions.push_back(detail.substr(0, detail.find(':')));
    if (e["kind"] == "fall" && fall < 0) fall = t;
    if (e["kind"] != "contact_begin" || !detail.ends_with("touches ground")) continue;
    if (hands < 0 && (detail.starts_with("hand_") || detail.starts_with("forearm_"))) hands = t;
    if (head < 0 && detail.starts_with("head ")) head = t;
  }
  const std::vector<std::string> expected = {"K->D walk -> walk.tracking",
                                             "D->D walk.tracking -> protect",
                                             "D->K protect -> getup", "K->K getup -> walk"};
  EXPECT_EQ(transitions, expected);
  EXPECT_GT(fall, 0);
  ASSERT_GT(hands, 0);
  EXPECT_TRUE(head < 0 || hands < head) << "hands " << hands << " s, head " << head << " s";
  std::ifstream f(dir_ / "summary.json");
  const auto summary = nlohmann::json::parse(f);
  EXPECT_TRUE(summary["characters"][0]["fell"].get<bool>());
  // up and walking at the end: the pelvis at walking height, the last frame under walk
  std::ifstream csv(dir_ / "metrics.csv");
  std::string header, line, first, last;
  std::getline(csv, header);
  std::getline(csv, first);
  while (std::getline(csv, line)) last = line;
  EXPECT_NE(last.find(",walk,0"), std::string::npos) << last;
  // the pelvis back at 90 % of its height at the start (measured 0.93 m against 0.91 m)
  const auto column = [&](const std::string& row, const std::string& name) {
    std::stringstream h(header), v(row);
    for (std::string key, value; std::getline(h, key, ',') && std::getline(v, value, ',');) {
      if (key == name) return std::stod(value);
    }
    return -1.0;
  };
  EXPECT_GE(column(last, "walker.root_height_m"), 0.9 * column(first, "walker.root_height_m"));
}

// The first touches of `object` on `who` (body names) and the controller switches of a run.
struct SupervisedRun {
  std::vector<std::string> switches;  // "K->D walk -> duck"
  std::vector<std::string> touches;   // bodies of `who` that `object` touched, in order
};
SupervisedRun ReadSupervisedRun(const fs::path& dir, const std::string& who,
                                const std::string& object) {
  SupervisedRun out;
  std::ifstream events(dir / "events.jsonl");
  for (std::string line; std::getline(events, line);) {
    const auto e = nlohmann::json::parse(line);
    const std::string detail = e["detail"];
    if (e["who"] != who) continue;
    if (e["kind"] == "controller_switch")
      out.switches.push_back(detail.substr(0, detail.find(':')));
    const std::string touch = " touches " + object;
    if (e["kind"] == "contact_begin" && detail.ends_with(touch)) {
      out.touches.push_back(detail.substr(0, detail.size() - touch.size()));
    }
  }
  return out;
}

// examples/kick.toml: the kicker stays kinematic through its kick (a secondary motion); the one
// kicked switches at the touch, falls with its hands first, gets up and stands on (measured:
// K->D 1.95 s, D->D 2.18 s, hand 2.60 s, D->K 4.90 s, K->K 10.85 s).
TEST_F(CliTest, KickKnocksTheOtherDownAndItGetsUp) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "kick.toml";
  const CliRun r =
      Tandem("run " + Quote(scene.string()) + " --duration 11 -o " + Quote(dir_.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const SupervisedRun kicker = ReadSupervisedRun(dir_, "kicker", "stander");
  EXPECT_TRUE(kicker.switches.empty()) << kicker.switches.front();
  const SupervisedRun stander = ReadSupervisedRun(dir_, "stander", "ground");
  const std::vector<std::string> expected = {"K->D stand -> stand.tracking",
                                             "D->D stand.tracking -> protect",
                                             "D->K protect -> getup", "K->K getup -> stand"};
  EXPECT_EQ(stander.switches, expected);
  // the ground's touches in order (the feet first, standing): a hand or forearm before the head
  const auto first = [&](auto is) {
    return std::find_if(stander.touches.begin(), stander.touches.end(), is);
  };
  const auto hands = first(
      [](const std::string& b) { return b.starts_with("hand_") || b.starts_with("forearm_"); });
  const auto head = first([](const std::string& b) { return b == "head"; });
  ASSERT_NE(hands, stander.touches.end());
  EXPECT_TRUE(head == stander.touches.end() || hands < head);
}

// examples/knockdown.toml: a "motion" controller (the character's own motion, a performer's
// under serve) knocked over by a ball, protected, got up and given back (measured: K->D 1.16 s,
// D->D 1.38 s, D->K 3.30 s, K->K 10.85 s).
TEST_F(CliTest, KnockdownGivesTheCharacterBackToItsMotion) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "knockdown.toml";
  const CliRun r = Tandem("run " + Quote(scene.string()) + " -o " + Quote(dir_.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream events(dir_ / "events.jsonl");
  std::vector<std::string> transitions;
  for (std::string line; std::getline(events, line);) {
    const auto e = nlohmann::json::parse(line);
    const std::string detail = e["detail"];
    if (e["kind"] != "controller_switch") continue;
    transitions.push_back(detail.substr(0, detail.find(':')));
    // the same in the event's fields, for programs
    EXPECT_EQ(e["transition"].get<std::string>() + " " + e["from"].get<std::string>() + " -> " +
                  e["to"].get<std::string>(),
              transitions.back());
    EXPECT_FALSE(e["reason"].get<std::string>().empty());
  }
  const std::vector<std::string> expected = {"K->D performer -> performer.tracking",
                                             "D->D performer.tracking -> protect",
                                             "D->K protect -> getup", "K->K getup -> performer"};
  EXPECT_EQ(transitions, expected);
}

// examples/reflex.toml: the reflex interrupts the walk 0.45 s before the ball would reach the
// head; the hands take it and the head is never touched. The same throw with the reflex taken out
// of the pool hits the head (measured: reflex at 1.51 s, right hand 1.89 s; without it, head
// and thorax at 1.95 s).
TEST_F(CliTest, ReflexRaisesTheArmsBeforeTheBallReachesTheHead) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "reflex.toml";
  const CliRun r = Tandem("run " + Quote(scene.string()) + " --duration 3.5 -o " +
                          Quote((dir_ / "reflex").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const SupervisedRun with = ReadSupervisedRun(dir_ / "reflex", "walker", "ball");
  ASSERT_GE(with.switches.size(), 2u);
  EXPECT_EQ(with.switches[0], "K->D walk -> duck");
  EXPECT_EQ(with.switches[1], "D->K duck -> walk");
  ASSERT_FALSE(with.touches.empty());
  EXPECT_TRUE(with.touches[0].starts_with("hand_") || with.touches[0].starts_with("forearm_"))
      << with.touches[0];
  EXPECT_EQ(std::count(with.touches.begin(), with.touches.end(), "head"), 0);
  // without the reflex (the same controller slot made protective, which only bids in a fall)
  std::ifstream in(scene);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.replace(text.find("type = \"reflex\""), 15, "type = \"protective\"");
  const fs::path without = dir_ / "without.toml";
  const std::string walk = "\"walk_wave.bvh\"";
  text.replace(text.find(walk), walk.size(),
               "\"" + (scene.parent_path() / "walk_wave.bvh").string() + "\"");
  std::ofstream(without) << text;
  const CliRun w = Tandem("run " + Quote(without.string()) + " --duration 3.5 -o " +
                          Quote((dir_ / "without").string()));
  ASSERT_EQ(w.exit_code, 0) << w.err;
  const SupervisedRun bare = ReadSupervisedRun(dir_ / "without", "walker", "ball");
  EXPECT_NE(std::count(bare.touches.begin(), bare.touches.end(), "head"), 0);
}

// examples/soccer.toml: the kicked ball flies at the goalie, whose reflex takes it on the hands
// (measured: save at 1.99 s, right hand 2.35 s, back on its stance at 3.37 s); the kicker stays
// kinematic.
TEST_F(CliTest, SoccerGoalieTakesTheKickedBallOnItsHands) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "soccer.toml";
  const CliRun r = Tandem("run " + Quote(scene.string()) + " -o " + Quote(dir_.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const SupervisedRun kicker = ReadSupervisedRun(dir_, "kicker", "ball");
  EXPECT_TRUE(kicker.switches.empty());
  EXPECT_FALSE(kicker.touches.empty());  // it kicked the ball
  const SupervisedRun goalie = ReadSupervisedRun(dir_, "goalie", "ball");
  const std::vector<std::string> expected = {"K->D stand -> save", "D->K save -> stand"};
  EXPECT_EQ(goalie.switches, expected);
  ASSERT_FALSE(goalie.touches.empty());
  EXPECT_TRUE(goalie.touches[0].starts_with("hand_")) << goalie.touches[0];
}

// What `tandem run` says of how a capture was prepared and held (docs/cli.md): the CMU Daz
// release's pasted rest pose skipped, its sloped floor levelled, the motion's end before the
// scene's, per-foot contact in metrics.csv, the residual support in the summary.
TEST_F(CliTest, RunReportsHowTheCaptureWasPreparedAndHeld) {
  const fs::path scene = tandem::testing::SourceDir() / "examples" / "track.toml";
  const fs::path walk = tandem::testing::MocapDir() / "cmu_07_01_walk.bvh";
  const CliRun r = Tandem("run " + Quote(scene.string()) + " --motion " + Quote(walk.string()) +
                          " --duration 3.2 --json -o " + Quote(dir_.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("skipped the capture's first 5 frames"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the motion ended at 2.59 s"), std::string::npos) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  const auto& s = summary["characters"][0]["support"];
  EXPECT_EQ(s["leading_frames_skipped"].get<int>(), 5);
  EXPECT_NEAR(s["floor"]["tilt_deg"].get<double>(), 1.06, 0.2);
  EXPECT_NEAR(s["motion_end_s"].get<double>(), 2.592, 0.01);
  for (const char* key :
       {"residual_impulse_ns", "residual_force_max_n", "residual_share", "grip_impulse_ns",
        "unsupported_s", "released_s", "initial_kinetic_energy_j", "capture_kinetic_energy_j"}) {
    EXPECT_TRUE(s.contains(key)) << key;
  }
  // y = 1 holds the character from outside: the residual is its whole weight and more
  EXPECT_GT(s["residual_share"].get<double>(), 0.5);
  EXPECT_LT(s["initial_kinetic_energy_j"].get<double>(),
            1.5 * s["capture_kinetic_energy_j"].get<double>());
  for (const char* side : {"left", "right"}) {
    const auto& foot = s["feet"][side];
    EXPECT_GT(foot["capture_stance_s"].get<double>(), 1.0) << side;
    EXPECT_GT(foot["contact_fraction"].get<double>(), 0.8) << side;
    EXPECT_LT(foot["stance_height_mean_m"].get<double>(), 0.01) << side;
  }
  const MetricsCsv csv = ReadMetricsCsv(dir_ / "metrics.csv");
  ASSERT_GT(csv.rows.size(), 100u);
  const std::size_t contact = csv.Column("actor.foot_l.contact");
  const std::size_t capture = csv.Column("actor.foot_l.capture_contact");
  const std::size_t height = csv.Column("actor.foot_l.height_m");
  csv.Column("actor.foot_r.touch");
  csv.Column("actor.residual_force_n");
  int stance = 0, both = 0;
  for (const auto& row : csv.rows) {
    stance += row.at(capture) > 0.5;
    both += row.at(capture) > 0.5 && row.at(contact) > 0.5 && row.at(height) < 0.02;
  }
  EXPECT_GT(stance, 50);
  EXPECT_GT(both, 0.8 * stance);
}

TEST_F(CliTest, HangScenarioErrorsNameTheTable) {
  const fs::path examples = tandem::testing::SourceDir() / "examples";
  const fs::path scene = dir_ / "hang.toml";
  {
    FILE* f = std::fopen(scene.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fprintf(f,
                 "duration = 1.0\n[[character]]\nname = \"c\"\nmotion = \"%s\"\n"
                 "controller = \"kinematic\"\n  [character.ls]\n  actions = \"%s\"\n"
                 "  action = \"no-such-action\"\n",
                 (examples / "stand_wave.bvh").c_str(), (examples / "hang_actions.toml").c_str());
    std::fclose(f);
  }
  const CliRun r = Tandem("run " + Quote(scene.string()) + " -o " + Quote((dir_ / "o").string()));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("hang.toml:8:12"), std::string::npos) << r.err;  // the action key
  EXPECT_NE(r.err.find("character[0].ls.action: no action 'no-such-action'"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("(it has: hang-swing"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

void WriteText(const fs::path& path, const std::string& text) {
  FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr) << path;
  std::fputs(text.c_str(), f);
  std::fclose(f);
}

// Issue 5: the recognizer's phase drives q_exp. The example is a shared Bandai take of raising
// the right hand; a model trained on it by `tandem recognize train`; the performer is that take
// performed 1.4 times as fast. Where the clock follows the performance, q_exp's time is where
// the performance is in the example.
class LsRecognizerCliTest : public CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    const fs::path clip =
        tandem::testing::MocapDir() / "bandai2_raise-up-right-hand_normal_001.bvh";
    WriteText(dir_ / "actions.toml",
              "[[action]]\nname = \"raise\"\nclip = " + Quote(clip.string()) + "\n");
    const CliRun train = Tandem("recognize train " + Quote((dir_ / "actions.toml").string()) +
                                " -o " + Quote((dir_ / "model.json").string()));
    ASSERT_EQ(train.exit_code, 0) << train.err;
    // the performer: the take after its leading pose, at 1.4x its tempo
    auto read = tandem::io::ReadBvh(clip);
    ASSERT_TRUE(read.ok()) << read.error().message();
    const tandem::anim::Motion& m = read->motion;
    lead_time_ = tandem::anim::LeadingPoseFrames(m) / m.frame_rate;
    tandem::anim::Motion fast{.skeleton = m.skeleton, .frame_rate = m.frame_rate};
    for (int i = 0; lead_time_ + kTempo * i / m.frame_rate <= m.duration(); ++i) {
      fast.AppendFrame(tandem::anim::SampleMotion(m, lead_time_ + kTempo * i / m.frame_rate));
    }
    ASSERT_TRUE(tandem::io::WriteBvh(fast, dir_ / "fast.bvh", {.scale = read->info.scale}));
    frame_rate_ = m.frame_rate;
  }

  std::string Scene(const std::string& ls_keys) const {
    return "duration = 1.5\n[[character]]\nname = \"c\"\nmotion = \"fast.bvh\"\n"
           "controller = \"kinematic\"\n  [character.ls]\n" +
           ls_keys;
  }

  static constexpr double kTempo = 1.4;
  double lead_time_ = 0;
  double frame_rate_ = 30;
};

TEST_F(LsRecognizerCliTest, TheRecognizedPhaseDrivesTheExample) {
  WriteText(dir_ / "scene.toml", Scene("  actions = \"actions.toml\"\n  action = \"raise\"\n"
                                       "  recognizer = \"model.json\"\n"));
  const CliRun r = Tandem("run " + Quote((dir_ / "scene.toml").string()) + " -o " +
                          Quote((dir_ / "out").string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto ls = nlohmann::json::parse(r.out)["characters"][0]["ls"];
  ASSERT_TRUE(ls.is_object()) << r.out;
  EXPECT_EQ(ls["example_clock"], "recognizer");
  const auto times = ls["example_times"].get<std::vector<double>>();
  const auto followed = ls["followed"].get<std::vector<int>>();
  ASSERT_EQ(times.size(), followed.size());
  // the performer file has no leading pose (LeadingPoseFrames finds none), the example part
  // starts after the take's: performer frame i is at example time 1.4 i / rate
  std::vector<double> errors;
  for (std::size_t i = 0; i < times.size(); ++i) {
    if (followed[i]) errors.push_back(std::abs(times[i] - kTempo * i / frame_rate_));
  }
  ASSERT_GT(errors.size(), times.size() / 3) << r.out;
  const tandem::testing::ErrorSpread spread = tandem::testing::SpreadOf(errors);
  RecordProperty("median_s", std::to_string(spread.median));
  RecordProperty("p90_s", std::to_string(spread.p90));
  EXPECT_LT(spread.median, 0.1);
  EXPECT_LT(spread.p90, 0.15);
  // before the recognizer has seen the raise, the example's own clock
  EXPECT_EQ(followed[0], 0);
  EXPECT_NEAR(times[3], 3 / frame_rate_, 1e-3);
}

// unrecognized = "hold": until the recognizer follows, q_exp stays at the example part's start
// instead of playing it on its own clock.
TEST_F(LsRecognizerCliTest, UnrecognizedHoldKeepsTheExampleWhereItIs) {
  WriteText(dir_ / "scene.toml", Scene("  actions = \"actions.toml\"\n  action = \"raise\"\n"
                                       "  recognizer = \"model.json\"\n"
                                       "  unrecognized = \"hold\"\n"));
  const CliRun r = Tandem("run " + Quote((dir_ / "scene.toml").string()) + " -o " +
                          Quote((dir_ / "out").string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto ls = nlohmann::json::parse(r.out)["characters"][0]["ls"];
  const auto times = ls["example_times"].get<std::vector<double>>();
  const auto followed = ls["followed"].get<std::vector<int>>();
  const auto first = std::find(followed.begin(), followed.end(), 1);
  ASSERT_NE(first, followed.end()) << "the raise is never followed";
  const std::size_t onset = static_cast<std::size_t>(first - followed.begin());
  ASSERT_GT(onset, 3u);
  for (std::size_t i = 0; i < onset; ++i) EXPECT_EQ(times[i], 0.0) << i;
  EXPECT_GT(times[onset], 0.1);  // then where the performer is
}

TEST_F(LsRecognizerCliTest, ModelErrorsNameTheKeyAndWhy) {
  WriteText(dir_ / "bad.json", "{\"format\": \"tandem-recognizer\", \"version\": 2}");
  const struct {
    std::string keys, where, why;
  } cases[] = {
      {"  actions = \"actions.toml\"\n  recognizer = \"missing.json\"\n", "scene.toml:8:16",
       "character[0].ls.recognizer: cannot read the model"},
      {"  actions = \"actions.toml\"\n  recognizer = \"bad.json\"\n", "scene.toml:8:16",
       "is not a recognizer model"},
      {"  example = \"fast.bvh\"\n  action = \"wave\"\n  recognizer = \"model.json\"\n",
       "scene.toml:8:12", "character[0].ls.action: no action 'wave' in the model"},
  };
  for (const auto& c : cases) {
    WriteText(dir_ / "scene.toml", Scene(c.keys));
    const CliRun r = Tandem("run " + Quote((dir_ / "scene.toml").string()) + " -o " +
                            Quote((dir_ / "out").string()));
    EXPECT_NE(r.exit_code, 0) << c.keys;
    EXPECT_NE(r.err.find(c.where), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.why), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

}  // namespace
