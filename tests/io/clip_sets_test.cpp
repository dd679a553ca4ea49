// The clip lists of `tandem recognize` (io/clip_sets.h): what they hold, and the error of every
// bad field, located at file:line:column.
#include "tandem/io/clip_sets.h"

#include <gtest/gtest.h>

#include <string>

namespace tandem::io {
namespace {

const std::filesystem::path kFile = "/data/actions.toml";

TEST(ClipSetsTest, ActionsNegativesAndSegments) {
  auto set = ParseTrainingSet(R"([[action]]
name = "wave"
clip = "clips/wave.bvh"
start = 1
end = 2.5
  [[action.constraint]]
  effector = "hand_l"
  target = [0, 0, 2]

[[negative]]
clip = "/abs/walk.bvh"
)",
                              kFile);
  ASSERT_TRUE(set.ok()) << set.error().message();
  ASSERT_EQ(set->actions.size(), 1u);
  const ClipSegmentSpec& wave = set->actions[0];
  EXPECT_EQ(wave.label, "wave");
  EXPECT_EQ(wave.clip, std::filesystem::path("/data/clips/wave.bvh"));
  EXPECT_EQ(wave.start, 1.0);
  EXPECT_EQ(wave.end, 2.5);
  EXPECT_EQ(wave.where, "/data/actions.toml:1:1");
  ASSERT_EQ(wave.constraints.size(), 1u);
  ASSERT_EQ(set->negatives.size(), 1u);
  EXPECT_EQ(set->negatives[0].label, "none");
  EXPECT_EQ(set->negatives[0].clip, std::filesystem::path("/abs/walk.bvh"));
  EXPECT_FALSE(set->negatives[0].start);

  auto segments = ParseSegmentSet("[[segment]]\naction = \"none\"\nclip = \"walk.bvh\"\n", kFile);
  ASSERT_TRUE(segments.ok()) << segments.error().message();
  EXPECT_EQ((*segments)[0].label, "none");
}

struct BadCase {
  const char* name;
  const char* text;
  const char* where;  // the error's file:line:column
  const char* why;    // a part of its reason
};

class ClipSetsErrorTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(ClipSetsErrorTest, NamesThePlaceAndTheField) {
  const BadCase& c = GetParam();
  auto set = ParseTrainingSet(c.text, kFile);
  ASSERT_FALSE(set.ok()) << c.name;
  EXPECT_EQ(set.error().what, "cannot read action list");
  EXPECT_EQ(set.error().where, c.where) << set.error().message();
  EXPECT_NE(set.error().why.find(c.why), std::string::npos) << set.error().message();
}

INSTANTIATE_TEST_SUITE_P(
    Bad, ClipSetsErrorTest,
    ::testing::Values(
        BadCase{"Misspelt", "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\nstrat = 1\n",
                "/data/actions.toml:4:1",
                "unknown key 'strat' in action[0], did you mean 'start'? (known: name, clip, "
                "start, end, constraint)"},
        BadCase{"NameInANegative",
                "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\n[[negative]]\n"
                "name = \"walk\"\nclip = \"w.bvh\"\n",
                "/data/actions.toml:5:1", "unknown key 'name' in negative[0]"},
        BadCase{"NoClip", "[[action]]\nname = \"a\"\n", "/data/actions.toml:1:1",
                "action[0].clip is missing"},
        BadCase{"EmptyName", "[[action]]\nname = \"\"\nclip = \"a.bvh\"\n",
                "/data/actions.toml:2:8", "action[0].name must not be empty"},
        BadCase{"ClipNotAString", "[[action]]\nname = \"a\"\nclip = 3\n", "/data/actions.toml:3:8",
                "action[0].clip must be a string, got an integer"},
        BadCase{"NoneIsReserved", "[[action]]\nname = \"none\"\nclip = \"a.bvh\"\n",
                "/data/actions.toml:2:8", "action[0].name 'none' is reserved"},
        BadCase{"Twice",
                "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\n[[action]]\nname = \"a\"\n"
                "clip = \"b.bvh\"\n",
                "/data/actions.toml:5:8", "action[1].name 'a' is used twice"},
        BadCase{"NegativeStart", "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\nstart = -1\n",
                "/data/actions.toml:4:9", "action[0].start must be >= 0, got -1"},
        BadCase{"StartNotANumber", "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\nstart = \"1\"\n",
                "/data/actions.toml:4:9", "action[0].start must be a number, got a string"},
        BadCase{"EndBeforeStart",
                "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\nstart = 2\nend = 1\n",
                "/data/actions.toml:5:7", "action[0].end (1 s) must be after start (2 s)"},
        // Found by the fuzzer: without a start the segment begins at 0, so end = -0.0 is empty.
        BadCase{"EndAtClipStart", "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\nend = -0.0\n",
                "/data/actions.toml:4:7", "action[0].end (-0 s) must be after start (0 s)"},
        BadCase{"UnknownTopLevel", "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\n[[segment]]\n",
                "/data/actions.toml:4:3", "unknown key 'segment'"},
        BadCase{"NoActions", "[[negative]]\nclip = \"w.bvh\"\n", "/data/actions.toml",
                "no [[action]] tables"},
        // [[action.constraint]] tables (io/example_constraints.h)
        BadCase{"ConstraintKey",
                "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\n"
                "[[action.constraint]]\neffector = \"hand_l\"\ntraget = [0, 0, 2]\n",
                "/data/actions.toml:6:1",
                "unknown key 'traget' in action[0].constraint[0], did you mean 'target'?"},
        BadCase{"ConstraintWithoutEffector",
                "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\n"
                "[[action.constraint]]\nstart = 1\n",
                "/data/actions.toml:4:1", "action[0].constraint[0].effector is missing"},
        BadCase{"ConstraintEffector",
                "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\n"
                "[[action.constraint]]\neffector = \"elbow_l\"\n",
                "/data/actions.toml:5:12",
                "action[0].constraint[0].effector must be one of hand_l, hand_r"},
        BadCase{"ConstraintPhaseAndTimes",
                "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\n"
                "[[action.constraint]]\neffector = \"hand_l\"\nstart = 1\nphase = [0, 1]\n",
                "/data/actions.toml:7:9", "has both phase and start/end"},
        BadCase{"ConstraintPhaseRange",
                "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\n"
                "[[action.constraint]]\neffector = \"hand_l\"\nphase = [0.5, 1.5]\n",
                "/data/actions.toml:6:15",
                "action[0].constraint[0].phase[1] must be in [0, 1], got 1.5"},
        BadCase{"ConstraintTarget",
                "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\n"
                "[[action.constraint]]\neffector = \"hand_l\"\ntarget = [0, 2]\n",
                "/data/actions.toml:6:10",
                "action[0].constraint[0].target must be an array of 3 numbers"},
        BadCase{"ConstraintTargetWord",
                "[[action]]\nname = \"a\"\nclip = \"a.bvh\"\n"
                "[[action.constraint]]\neffector = \"hand_l\"\ntarget = \"bar\"\n",
                "/data/actions.toml:6:10",
                "target must be \"example\" or a world point [x, y, z] [m], got 'bar'"}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace tandem::io
