// Scene files: every field is read, defaults apply, paths resolve, and every bad field is an Error
// naming the line, the column and the field's path.
#include "tandem/io/scene.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>
#include <vector>

namespace tandem::io {
namespace {

namespace fs = std::filesystem;

// A scene that sets every key; the error cases below break one thing in it.
//  1 duration = 6.0
//  2 timestep = 0.002
//  3 gravity = [0, 0, -9.8]
//  4 ground_friction = 0.9
//  5 output_rate = 30
//  6
//  7 [[character]]
//  8 name = "actor"
//  9 motion = "clips/walk_wave.bvh"
// 10 start = 0.5
// 11 loop = true
// 12 offset = [1, 2, 0]
// 13 yaw = 1.5
// 14 mass = 80
// 15 mapping = "mapping.toml"
// 16 scale = 0.01
// 17 controller = "kd"
// 18
// 19 [character.kd]
// 20 y = 0.25
// 21 alpha = 0.6
// 22 airborne = "from_root"
// 23 kp = 3000
// 24 dp = 120
// 25 max_force = 2000
// 26 saturation_s = 20
// 27 saturation = "paper"
// 28 damping = "absolute"
// 29 kq = 300
// 30 dq = 30
// 31 tracker = "stable_pd"
// 32 strength_scale = 1.5
// 33
// 34 [character.kd.y_overrides]
// 35 head = 0.0
// 36 hand_l = 1
// 37
// 38 [[character]]
// 39 name = "partner-2"
// 40 motion = "/data/idle.bvh"
// 41 controller = "ragdoll"
// 42
// 43 [[object]]
// 44 name = "ball"
// 45 shape = "sphere"
// 46 radius = 0.12
// 47 mass = 0.5
// 48 dynamic = true
// 49 position = [0, 0, 1]
// 50 rotation = [0, 0, 0.5]
// 51 velocity = [1, 0, 0]
// 52 friction = 0.7
// 53
// 54 [[object.launch]]
// 55 time = 1.5
// 56 target = "actor:thorax"
// 57 from = [2.0, 0.0, 0.3]
// 58 speed = 7
// 59
// 60 [[object.launch]]
// 61 time = 3
// 62 position = [0, 3, 1]
// 63 velocity = [0, -5, 2]
// 64
// 65 [[object]]
// 66 name = "crate"
// 67 shape = "box"
// 68 half_extents = [0.2, 0.3, 0.4]
// 69 dynamic = false
// 70
// 71 [[object]]
// 72 name = "pole"
// 73 shape = "capsule"
// 74 radius = 0.05
// 75 half_length = 0.5
const std::string kFull = R"(duration = 6.0
timestep = 0.002
gravity = [0, 0, -9.8]
ground_friction = 0.9
output_rate = 30

[[character]]
name = "actor"
motion = "clips/walk_wave.bvh"
start = 0.5
loop = true
offset = [1, 2, 0]
yaw = 1.5
mass = 80
mapping = "mapping.toml"
scale = 0.01
controller = "kd"

[character.kd]
y = 0.25
alpha = 0.6
airborne = "from_root"
kp = 3000
dp = 120
max_force = 2000
saturation_s = 20
saturation = "paper"
damping = "absolute"
kq = 300
dq = 30
tracker = "stable_pd"
strength_scale = 1.5

[character.kd.y_overrides]
head = 0.0
hand_l = 1

[[character]]
name = "partner-2"
motion = "/data/idle.bvh"
controller = "ragdoll"

[[object]]
name = "ball"
shape = "sphere"
radius = 0.12
mass = 0.5
dynamic = true
position = [0, 0, 1]
rotation = [0, 0, 0.5]
velocity = [1, 0, 0]
friction = 0.7

[[object.launch]]
time = 1.5
target = "actor:thorax"
from = [2.0, 0.0, 0.3]
speed = 7

[[object.launch]]
time = 3
position = [0, 3, 1]
velocity = [0, -5, 2]

[[object]]
name = "crate"
shape = "box"
half_extents = [0.2, 0.3, 0.4]
dynamic = false

[[object]]
name = "pole"
shape = "capsule"
radius = 0.05
half_length = 0.5
)";

const fs::path kSceneFile = "/scenes/demo/scene.toml";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(SceneTest, FullSceneReadsEveryField) {
  auto parsed = ParseScene(kFull, kSceneFile);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message();
  const Scene& s = *parsed;
  EXPECT_EQ(s.file, kSceneFile);
  EXPECT_EQ(s.duration, 6.0);
  EXPECT_EQ(s.timestep, 0.002);
  EXPECT_EQ(s.gravity, Vec3(0, 0, -9.8));
  EXPECT_EQ(s.ground_friction, 0.9);
  EXPECT_EQ(s.output_rate, 30);

  ASSERT_EQ(s.characters.size(), 2u);
  const SceneCharacter& a = s.characters[0];
  EXPECT_EQ(a.name, "actor");
  EXPECT_EQ(a.motion, fs::path("/scenes/demo/clips/walk_wave.bvh"));
  EXPECT_EQ(a.start, 0.5);
  EXPECT_TRUE(a.loop);
  EXPECT_EQ(a.offset, Vec3(1, 2, 0));
  EXPECT_EQ(a.yaw, 1.5);
  EXPECT_EQ(a.mass, 80);
  ASSERT_TRUE(a.mapping.has_value());
  EXPECT_EQ(*a.mapping, fs::path("/scenes/demo/mapping.toml"));
  EXPECT_EQ(a.scale, 0.01);
  EXPECT_EQ(a.controller, SceneController::kKd);
  EXPECT_EQ(a.kd.y, 0.25);
  EXPECT_EQ(a.kd.alpha, 0.6);
  EXPECT_EQ(a.kd.y_overrides, (std::map<std::string, double>{{"head", 0.0}, {"hand_l", 1.0}}));
  EXPECT_EQ(a.kd.airborne, "from_root");
  EXPECT_EQ(a.kd.kp, 3000);
  EXPECT_EQ(a.kd.dp, 120);
  EXPECT_EQ(a.kd.max_force, 2000);
  EXPECT_EQ(a.kd.saturation_s, 20);
  EXPECT_EQ(a.kd.saturation, "paper");
  EXPECT_EQ(a.kd.damping, "absolute");
  EXPECT_EQ(a.kd.kq, 300);
  EXPECT_EQ(a.kd.dq, 30);
  EXPECT_EQ(a.kd.tracker, "stable_pd");
  EXPECT_EQ(a.kd.strength_scale, 1.5);

  const SceneCharacter& b = s.characters[1];
  EXPECT_EQ(b.name, "partner-2");
  EXPECT_EQ(b.motion, fs::path("/data/idle.bvh"));  // absolute paths stay as written
  EXPECT_EQ(b.controller, SceneController::kRagdoll);

  ASSERT_EQ(s.objects.size(), 3u);
  const SceneObject& ball = s.objects[0];
  EXPECT_EQ(ball.name, "ball");
  EXPECT_EQ(ball.shape, "sphere");
  EXPECT_EQ(ball.radius, 0.12);
  EXPECT_EQ(ball.mass, 0.5);
  EXPECT_TRUE(ball.dynamic);
  EXPECT_EQ(ball.position, Vec3(0, 0, 1));
  EXPECT_EQ(ball.rotation, Vec3(0, 0, 0.5));
  EXPECT_EQ(ball.velocity, Vec3(1, 0, 0));
  EXPECT_EQ(ball.friction, 0.7);
  ASSERT_EQ(ball.launches.size(), 2u);
  const SceneLaunch& aimed = ball.launches[0];
  EXPECT_EQ(aimed.time, 1.5);
  EXPECT_EQ(aimed.target, "actor:thorax");
  EXPECT_EQ(aimed.from, Vec3(2, 0, 0.3));
  EXPECT_EQ(aimed.speed, 7);
  EXPECT_FALSE(aimed.position.has_value());
  EXPECT_FALSE(aimed.velocity.has_value());
  const SceneLaunch& thrown = ball.launches[1];
  EXPECT_EQ(thrown.time, 3);
  EXPECT_EQ(thrown.position, Vec3(0, 3, 1));
  EXPECT_EQ(thrown.velocity, Vec3(0, -5, 2));
  EXPECT_FALSE(thrown.target.has_value());

  const SceneObject& crate = s.objects[1];
  EXPECT_EQ(crate.shape, "box");
  EXPECT_EQ(crate.half_extents, Vec3(0.2, 0.3, 0.4));
  EXPECT_FALSE(crate.dynamic);
  const SceneObject& pole = s.objects[2];
  EXPECT_EQ(pole.shape, "capsule");
  EXPECT_EQ(pole.radius, 0.05);
  EXPECT_EQ(pole.half_length, 0.5);
}

TEST(SceneTest, DefaultsWhenOmitted) {
  auto parsed = ParseScene(
      "[[character]]\nname = \"a\"\nmotion = \"m.bvh\"\n[[object]]\nname = \"o\"\n", kSceneFile);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message();
  const Scene& s = *parsed;
  const Scene d;
  EXPECT_EQ(s.duration, d.duration);
  EXPECT_EQ(s.timestep, d.timestep);
  EXPECT_EQ(s.gravity, d.gravity);
  EXPECT_EQ(s.ground_friction, d.ground_friction);
  EXPECT_EQ(s.output_rate, d.output_rate);

  ASSERT_EQ(s.characters.size(), 1u);
  const SceneCharacter& c = s.characters[0];
  const SceneCharacter dc;
  EXPECT_EQ(c.start, dc.start);
  EXPECT_EQ(c.loop, dc.loop);
  EXPECT_EQ(c.offset, dc.offset);
  EXPECT_EQ(c.yaw, dc.yaw);
  EXPECT_EQ(c.mass, dc.mass);
  EXPECT_FALSE(c.mapping.has_value());
  EXPECT_FALSE(c.scale.has_value());
  EXPECT_EQ(c.controller, SceneController::kKd);
  EXPECT_FALSE(c.kd.y.has_value());
  EXPECT_EQ(c.kd.alpha, 0.5);
  EXPECT_TRUE(c.kd.y_overrides.empty());
  EXPECT_EQ(c.kd.airborne, "from_root");
  EXPECT_FALSE(c.kd.kp || c.kd.dp || c.kd.max_force || c.kd.saturation_s || c.kd.kq || c.kd.dq);
  EXPECT_EQ(c.kd.saturation, "bounded");
  EXPECT_EQ(c.kd.damping, "velocity_error");
  EXPECT_EQ(c.kd.tracker, "pd");
  EXPECT_EQ(c.kd.strength_scale, 1.0);

  ASSERT_EQ(s.objects.size(), 1u);
  const SceneObject& o = s.objects[0];
  const SceneObject dob;
  EXPECT_EQ(o.shape, "sphere");
  EXPECT_EQ(o.radius, dob.radius);
  EXPECT_EQ(o.half_length, dob.half_length);
  EXPECT_EQ(o.half_extents, dob.half_extents);
  EXPECT_EQ(o.mass, dob.mass);
  EXPECT_TRUE(o.dynamic);
  EXPECT_EQ(o.position, dob.position);
  EXPECT_EQ(o.rotation, dob.rotation);
  EXPECT_EQ(o.velocity, dob.velocity);
  EXPECT_EQ(o.friction, dob.friction);
  EXPECT_TRUE(o.launches.empty());
}

TEST(SceneTest, HitResponseKeys) {
  const std::string head = "[[character]]\nname = \"a\"\nmotion = \"m.bvh\"\n[character.kd]\n";
  auto parsed = ParseScene(
      head + "hit_response = false\nhit_relaxed_gain = 0.2\nhit_recovery_time = 1.5\n", kSceneFile);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message();
  const SceneKd& kd = parsed->characters[0].kd;
  EXPECT_FALSE(kd.hit_response);
  EXPECT_EQ(kd.hit_relaxed_gain, 0.2);
  EXPECT_EQ(kd.hit_recovery_time, 1.5);
  EXPECT_TRUE(ParseScene(head, kSceneFile)->characters[0].kd.hit_response);

  auto bad = ParseScene(head + "hit_relaxed_gain = 1.5\n", kSceneFile);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message().find("character[0].kd.hit_relaxed_gain"), std::string::npos)
      << bad.error().message();
  EXPECT_EQ(bad.error().line, 5);
}

TEST(SceneTest, GripsOfASimulatedCharacter) {
  const std::string head = "[[character]]\nname = \"a\"\nmotion = \"m.bvh\"\n";
  auto parsed = ParseScene(head +
                               "[[character.grip]]\nsegment = \"hand_l\"\ntarget = [0, 0.5, 2.2]\n"
                               "[[character.grip]]\nsegment = \"hand_r\"\ntarget = [0, -0.5, 2.2]\n"
                               "start = 1.0\nend = 2.5\n",
                           kSceneFile);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message();
  const auto& grips = parsed->characters[0].grips;
  ASSERT_EQ(grips.size(), 2u);
  EXPECT_EQ(grips[0].segment, anim::Segment::kHandLeft);
  EXPECT_EQ(grips[0].target, Vec3(0, 0.5, 2.2));
  EXPECT_EQ(grips[0].start, 0);
  EXPECT_FALSE(grips[0].end);
  EXPECT_EQ(grips[1].segment, anim::Segment::kHandRight);
  EXPECT_EQ(grips[1].start, 1.0);
  EXPECT_EQ(grips[1].end, 2.5);

  const auto expect = [&](const std::string& text, const std::string& part, int line) {
    auto bad = ParseScene(text, kSceneFile);
    ASSERT_FALSE(bad.ok()) << text;
    EXPECT_NE(bad.error().message().find(part), std::string::npos) << bad.error().message();
    EXPECT_EQ(bad.error().line, line) << bad.error().message();
  };
  expect(head + "[[character.grip]]\nsegment = \"paw\"\ntarget = [0, 0, 2]\n",
         "character[0].grip[0].segment has unknown segment 'paw'", 5);
  expect(head + "[[character.grip]]\nsegment = \"hand_l\"\n",
         "character[0].grip[0].target is required", 4);
  expect(
      head + "[[character.grip]]\nsegment = \"hand_l\"\ntarget = [0, 0, 2]\nstart = 2\nend = 1\n",
      "character[0].grip[0].end is before", 8);
  expect(head +
             "controller = \"kinematic\"\n[[character.grip]]\nsegment = \"hand_l\"\n"
             "target = [0, 0, 2]\n",
         "needs a simulated character", 5);
}

TEST(SceneTest, AimedLaunchDefaults) {
  auto parsed = ParseScene(
      "[[character]]\nname = \"a\"\nmotion = \"m.bvh\"\n"
      "[[object]]\nname = \"o\"\n[[object.launch]]\ntarget = \"a:head\"\n",
      kSceneFile);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message();
  const SceneLaunch& l = parsed->objects[0].launches[0];
  EXPECT_EQ(l.time, 0);
  EXPECT_EQ(l.from, Vec3(2, 0, 0));
  EXPECT_EQ(l.speed, 6);
}

TEST(SceneTest, RelativePathsResolveAgainstTheSceneFolder) {
  const std::string text =
      "[[character]]\nname = \"a\"\nmotion = \"../motions/./walk.bvh\"\nmapping = \"map.toml\"\n";
  auto parsed = ParseScene(text, "/srv/scenes/one/scene.toml");
  ASSERT_TRUE(parsed.ok()) << parsed.error().message();
  EXPECT_EQ(parsed->characters[0].motion, fs::path("/srv/scenes/motions/walk.bvh"));
  EXPECT_EQ(parsed->characters[0].mapping, fs::path("/srv/scenes/one/map.toml"));

  // a relative scene path resolves against the working directory
  auto relative = ParseScene(text, "scenes/scene.toml");
  ASSERT_TRUE(relative.ok()) << relative.error().message();
  EXPECT_EQ(relative->characters[0].motion,
            (fs::current_path() / "motions/walk.bvh").lexically_normal());
  EXPECT_TRUE(relative->characters[0].motion.is_absolute());
}

TEST(SceneTest, ReadSceneReadsTheFile) {
  const fs::path dir = fs::temp_directory_path() / "tandem_scene_test";
  fs::create_directories(dir);
  const fs::path file = dir / "scene.toml";
  {
    std::ofstream out(file);
    out << "duration = 2\n[[character]]\nname = \"a\"\nmotion = \"walk.bvh\"\n";
  }
  auto parsed = ReadScene(file);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message();
  EXPECT_EQ(parsed->duration, 2);
  EXPECT_EQ(parsed->characters[0].motion, (dir / "walk.bvh").lexically_normal());
  fs::remove_all(dir);
}

TEST(SceneTest, ReadSceneMissingFile) {
  auto parsed = ReadScene("/nonexistent/dir/scene.toml");
  ASSERT_FALSE(parsed.ok());
  EXPECT_EQ(parsed.error().what, "cannot read scene");
  EXPECT_EQ(parsed.error().where, "/nonexistent/dir/scene.toml");
}

TEST(SceneTest, IntegersAreAcceptedForFloats) {
  auto parsed = ParseScene(Replace(kFull, "duration = 6.0", "duration = 6"), kSceneFile);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message();
  EXPECT_EQ(parsed->duration, 6.0);
}

// [character.ls] with a recognizer: q_exp's time from the recognized phase (docs/ls-control.md).
const std::string kLs = R"(duration = 2.0
[[character]]
name = "actor"
motion = "performer.bvh"
  [character.ls]
  actions = "ACTIONS.toml"
  action = "raise"
  recognizer = "models/raise.json"
)";

TEST(SceneTest, LsRecognizerKeysResolveAndKeepTheirPlaces) {
  auto parsed = ParseScene(kLs, kSceneFile);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message();
  const SceneLs& ls = *parsed->characters[0].ls;
  ASSERT_TRUE(ls.recognizer);
  EXPECT_EQ(*ls.recognizer, fs::path("/scenes/demo/models/raise.json"));
  EXPECT_EQ(ls.action, "raise");
  EXPECT_EQ(ls.recognizer_where, "/scenes/demo/scene.toml:8:16");
  EXPECT_EQ(ls.action_where, "/scenes/demo/scene.toml:7:12");
  EXPECT_EQ(ls.unrecognized, "play");  // defaults
  EXPECT_EQ(ls.jump_halflife, 0.1);
  EXPECT_EQ(ls.touch_halflife, 0.02);
  auto hold = ParseScene(
      kLs + "  unrecognized = \"hold\"\n  jump_halflife = 0\n  touch_halflife = 0.1\n", kSceneFile);
  ASSERT_TRUE(hold.ok()) << hold.error().message();
  EXPECT_EQ(hold->characters[0].ls->unrecognized, "hold");
  EXPECT_EQ(hold->characters[0].ls->jump_halflife, 0.0);
  EXPECT_EQ(hold->characters[0].ls->touch_halflife, 0.1);
  // with a clip instead of an ACTIONS.toml, action names the model's action
  auto clip =
      ParseScene(Replace(kLs, "actions = \"ACTIONS.toml\"", "example = \"raise.bvh\""), kSceneFile);
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  EXPECT_EQ(clip->characters[0].ls->action, "raise");
  EXPECT_EQ(*clip->characters[0].ls->example, fs::path("/scenes/demo/raise.bvh"));
  // without one, the example's own clock as before
  auto plain = ParseScene(Replace(kLs, "  recognizer = \"models/raise.json\"\n", ""), kSceneFile);
  ASSERT_TRUE(plain.ok()) << plain.error().message();
  EXPECT_FALSE(plain->characters[0].ls->recognizer);
  EXPECT_TRUE(plain->characters[0].ls->recognizer_where.empty());
}

// A supervised character (second paper): its supervisor and a pool of two clip controllers.
//  1 [[character]]
//  2 name = "walker"
//  3 motion = "walk.bvh"
//  4 [character.supervisor]
//  5 rate = 30
//  6 blend = "linear"
//  7 start = "walk"
//  8 passive = ["mat"]
//  9 [[character.controllers]]
// 10 name = "walk"
// 11 clips = ["clips/walk.bvh"]
// 12 loop = true
// 13 threshold = 0.3
// 14 weights = { hand_l = 0.5 }
// 15 [[character.controllers]]
// 16 name = "getup"
// 17 contact_threshold = 100
const std::string kSupervised = R"(
[[character]]
name = "walker"
motion = "walk.bvh"
[character.supervisor]
rate = 30
blend = "linear"
start = "walk"
passive = ["mat"]
[[character.controllers]]
name = "walk"
clips = ["clips/walk.bvh"]
loop = true
threshold = 0.3
weights = { hand_l = 0.5 }
[[character.controllers]]
name = "getup"
contact_threshold = 100
)";

TEST(SceneTest, SupervisorAndItsPool) {
  auto parsed = ParseScene(kSupervised.substr(1), kSceneFile);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message();
  const SceneCharacter& c = parsed->characters[0];
  ASSERT_TRUE(c.supervisor);
  EXPECT_EQ(c.supervisor->rate, 30);
  EXPECT_EQ(c.supervisor->blend, "linear");
  EXPECT_EQ(c.supervisor->blend_time, 0.5);  // defaults
  EXPECT_EQ(c.supervisor->kk_blend_time, 0.5);
  EXPECT_EQ(c.supervisor->start, "walk");
  EXPECT_EQ(c.supervisor->passive, std::vector<std::string>{"mat"});
  ASSERT_EQ(c.controllers.size(), 2u);
  EXPECT_EQ(c.controllers[0].clips, std::vector<fs::path>{"/scenes/demo/clips/walk.bvh"});
  EXPECT_TRUE(c.controllers[0].loop);
  EXPECT_EQ(c.controllers[0].threshold, 0.3);
  EXPECT_EQ(c.controllers[0].weights.at("hand_l"), 0.5);
  EXPECT_EQ(c.controllers[0].where, "/scenes/demo/scene.toml:9:1");
  EXPECT_EQ(c.controllers[1].type, "clip");
  EXPECT_TRUE(c.controllers[1].clips.empty());  // the character's motion
  EXPECT_EQ(c.controllers[1].contact_threshold, 100);
  EXPECT_EQ(c.controllers[1].threshold, 0.2);
  EXPECT_FALSE(parsed->characters[0].supervisor->where.empty());
  // an old scene has none
  auto plain = ParseScene("[[character]]\nname = \"a\"\nmotion = \"m.bvh\"\n", kSceneFile);
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(plain->characters[0].supervisor);
  EXPECT_TRUE(plain->characters[0].controllers.empty());
}

struct Case {
  std::string name;
  std::string text;
  int line;            // expected error line
  int column;          // expected column, 0 = don't check
  std::string reason;  // a substring of the reason
};

std::vector<Case> Cases() {
  return {
      {"SyntaxError", Replace(kFull, "mass = 80", "mass = = 80"), 14, 8,
       "could not determine value type"},
      {"UnterminatedArray", Replace(kFull, "gravity = [0, 0, -9.8]", "gravity = [0, 0, -9.8"), 4, 1,
       "expected comma or closing ']'"},
      {"DuplicateKey", Replace(kFull, "loop = true", "loop = true\nloop = false"), 12, 8,
       "cannot redefine existing boolean 'loop'"},
      {"UnknownTopLevelKey", Replace(kFull, "duration = 6.0", "durration = 6.0"), 1, 1,
       "unknown key 'durration', did you mean 'duration'? (known: duration, timestep"},
      {"UnknownKdKey", Replace(kFull, "alpha = 0.6", "alhpa = 0.6"), 21, 1,
       "unknown key 'alhpa' in character[0].kd, did you mean 'alpha'?"},
      {"UnknownCharacterKey", Replace(kFull, "yaw = 1.5", "heading = 1.5"), 13, 1,
       "unknown key 'heading' in character[0] (known: name, motion"},
      {"UnknownLaunchKey", Replace(kFull, "speed = 7", "sped = 7"), 58, 1,
       "unknown key 'sped' in object[0].launch[0], did you mean 'speed'?"},
      {"StringForNumber", Replace(kFull, "mass = 80", "mass = \"80\""), 14, 8,
       "character[0].mass must be a number, got a string"},
      {"StringForBool", Replace(kFull, "loop = true", "loop = \"yes\""), 11, 8,
       "character[0].loop must be true or false, got a string"},
      {"NumberForString", Replace(kFull, "motion = \"clips/walk_wave.bvh\"", "motion = 3"), 9, 10,
       "character[0].motion must be a string, got an integer"},
      {"VectorOfTwo", Replace(kFull, "offset = [1, 2, 0]", "offset = [1, 2]"), 12, 10,
       "character[0].offset must be an array of 3 numbers [x, y, z], got 2 values"},
      {"VectorElementNotNumber",
       Replace(kFull, "gravity = [0, 0, -9.8]", "gravity = [0, \"0\", 1]"), 3, 15,
       "gravity[1] must be a number, got a string"},
      {"VectorNotArray", Replace(kFull, "position = [0, 0, 1]", "position = 1"), 49, 12,
       "object[0].position must be an array of 3 numbers [x, y, z], got an integer"},
      {"NonFinite", Replace(kFull, "yaw = 1.5", "yaw = nan"), 13, 7,
       "character[0].yaw must be a finite number, got nan"},
      {"InfiniteInVector", Replace(kFull, "velocity = [1, 0, 0]", "velocity = [1, inf, 0]"), 51, 16,
       "object[0].velocity[1] must be a finite number, got inf"},
      {"AlphaOutOfRange", Replace(kFull, "alpha = 0.6", "alpha = 1.5"), 21, 9,
       "character[0].kd.alpha must be in [0, 1], got 1.5"},
      {"YOutOfRange", Replace(kFull, "y = 0.25", "y = -0.1"), 20, 5,
       "character[0].kd.y must be in [0, 1], got -0.1"},
      {"ZeroDuration", Replace(kFull, "duration = 6.0", "duration = 0"), 1, 12,
       "duration must be > 0, got 0"},
      {"TimestepTooLarge", Replace(kFull, "timestep = 0.002", "timestep = 0.1"), 2, 12,
       "timestep must be in (0, 0.05], got 0.1"},
      {"NegativeMass", Replace(kFull, "mass = 80", "mass = -70"), 14, 8,
       "character[0].mass must be > 0, got -70"},
      {"NegativeGain", Replace(kFull, "kp = 3000", "kp = -1"), 23, 6,
       "character[0].kd.kp must be >= 0, got -1"},
      {"ZeroMaxForce", Replace(kFull, "max_force = 2000", "max_force = 0"), 25, 13,
       "character[0].kd.max_force must be > 0, got 0"},
      {"ZeroOutputRate", Replace(kFull, "output_rate = 30", "output_rate = 0"), 5, 15,
       "output_rate must be > 0, got 0"},
      {"NegativeStart", Replace(kFull, "start = 0.5", "start = -1"), 10, 9,
       "character[0].start must be >= 0, got -1"},
      {"NegativeLaunchTime", Replace(kFull, "time = 1.5", "time = -2"), 55, 8,
       "object[0].launch[0].time must be >= 0, got -2"},
      {"ZeroSpeed", Replace(kFull, "speed = 7", "speed = 0"), 58, 9,
       "object[0].launch[0].speed must be > 0, got 0"},
      {"ZeroRadius", Replace(kFull, "radius = 0.12", "radius = 0"), 46, 10,
       "object[0].radius must be > 0, got 0"},
      {"NegativeHalfExtent",
       Replace(kFull, "half_extents = [0.2, 0.3, 0.4]", "half_extents = [0.2, -0.3, 0.4]"), 68, 22,
       "object[1].half_extents[1] must be > 0, got -0.3"},
      {"UnknownController", Replace(kFull, "controller = \"kd\"", "controller = \"pd\""), 17, 14,
       "character[0].controller must be one of kd, kinematic, ragdoll, got 'pd'"},
      {"UnknownTracker", Replace(kFull, "tracker = \"stable_pd\"", "tracker = \"spd\""), 31, 11,
       "character[0].kd.tracker must be one of pd, stable_pd, got 'spd'"},
      {"UnknownSaturation", Replace(kFull, "saturation = \"paper\"", "saturation = \"tanh\""), 27,
       14, "must be one of bounded, paper"},
      {"UnknownDamping", Replace(kFull, "damping = \"absolute\"", "damping = 1"), 28, 11,
       "character[0].kd.damping must be one of velocity_error, absolute, got an integer"},
      {"UnknownAirborne", Replace(kFull, "airborne = \"from_root\"", "airborne = \"root\""), 22, 12,
       "must be one of pure_dynamic, from_root, hold, got 'root'"},
      {"UnknownShape", Replace(kFull, "shape = \"sphere\"", "shape = \"cylinder\""), 45, 9,
       "object[0].shape must be one of sphere, box, capsule, got 'cylinder'"},
      {"SizeForOtherShape", Replace(kFull, "shape = \"box\"", "shape = \"box\"\nradius = 0.1"), 68,
       10, "object[1].radius applies to spheres and capsules, not to shape 'box'"},
      {"DuplicateCharacterName", Replace(kFull, "name = \"partner-2\"", "name = \"actor\""), 39, 8,
       "character[1].name 'actor' is already the name of character[0]"},
      {"DuplicateObjectName", Replace(kFull, "name = \"crate\"", "name = \"ball\""), 66, 8,
       "object[1].name 'ball' is already the name of object[0]"},
      {"BadCharacterName", Replace(kFull, "name = \"actor\"", "name = \"the actor\""), 8, 8,
       "character[0].name 'the actor' may only contain letters, digits, '_' and '-'"},
      {"EmptyName", Replace(kFull, "name = \"pole\"", "name = \"\""), 72, 8,
       "object[2].name must not be empty"},
      {"MissingName", Replace(kFull, "name = \"partner-2\"\n", ""), 38, 1,
       "character[1].name is required"},
      {"MissingMotion", Replace(kFull, "motion = \"/data/idle.bvh\"\n", ""), 38, 1,
       "character[1].motion is required"},
      {"EmptyMotion", Replace(kFull, "motion = \"/data/idle.bvh\"", "motion = \"\""), 40, 10,
       "character[1].motion must not be empty"},
      {"EmptyMapping", Replace(kFull, "mapping = \"mapping.toml\"", "mapping = \"\""), 15, 11,
       "character[0].mapping must not be empty"},
      {"NoCharacters", "duration = 3\n", 1, 1, "at least one [[character]]"},
      {"CharacterNotArrayOfTables", "[character]\nname = \"a\"\nmotion = \"m.bvh\"\n", 1, 1,
       "character must be an array of tables (write [[character]] sections), got a table"},
      {"KdNotTable", Replace(kFull, "controller = \"ragdoll\"", "controller = \"ragdoll\"\nkd = 1"),
       42, 6, "character[1].kd must be a table, got an integer"},
      {"LaunchWithPositionAndTarget",
       Replace(kFull, "target = \"actor:thorax\"",
               "target = \"actor:thorax\"\nposition = [0, 0, 1]"),
       57, 12, "object[0].launch[0] has both target and position"},
      {"LaunchWithNeither", Replace(kFull, "target = \"actor:thorax\"\n", ""), 54, 1,
       "object[0].launch[0] needs target, or position and velocity"},
      {"LaunchWithPositionOnly", Replace(kFull, "velocity = [0, -5, 2]\n", ""), 60, 1,
       "object[0].launch[1] needs velocity (with position)"},
      {"AimOptionOnAbsoluteLaunch",
       Replace(kFull, "velocity = [0, -5, 2]", "velocity = [0, -5, 2]\nspeed = 3"), 64, 9,
       "object[0].launch[1].speed applies to aimed launches"},
      {"LaunchTargetUnknownCharacter",
       Replace(kFull, "target = \"actor:thorax\"", "target = \"actress:thorax\""), 56, 10,
       "object[0].launch[0].target names unknown character 'actress' (characters: actor, "
       "partner-2)"},
      {"LaunchTargetUnknownSegment",
       Replace(kFull, "target = \"actor:thorax\"", "target = \"actor:chest\""), 56, 10,
       "object[0].launch[0].target names unknown segment 'chest' (known: pelvis, abdomen, thorax"},
      {"LaunchTargetWithoutSegment",
       Replace(kFull, "target = \"actor:thorax\"", "target = \"actor\""), 56, 10,
       "must be \"character:segment\""},
      {"LaunchOnStaticObject",
       Replace(kFull, "dynamic = false",
               "dynamic = false\n[[object.launch]]\ntarget = \"actor:head\""),
       70, 1, "object[1].launch needs a dynamic object (object[1].dynamic is false)"},
      {"VelocityOnStaticObject",
       Replace(kFull, "dynamic = false", "dynamic = false\nvelocity = [1, 0, 0]"), 70, 12,
       "object[1].velocity needs a dynamic object"},
      {"YOverrideUnknownSegment", Replace(kFull, "hand_l = 1", "hand_left = 1"), 36, 1,
       "character[0].kd.y_overrides has unknown segment 'hand_left' (known: pelvis"},
      {"YOverrideOutOfRange", Replace(kFull, "hand_l = 1", "hand_l = 2"), 36, 10,
       "character[0].kd.y_overrides.hand_l must be in [0, 1], got 2"},
      {"LsRecognizerNotAString", Replace(kLs, "\"models/raise.json\"", "3"), 8, 16,
       "character[0].ls.recognizer must be a string, got an integer"},
      {"LsRecognizerEmpty", Replace(kLs, "\"models/raise.json\"", "\"\""), 8, 16,
       "character[0].ls.recognizer must not be empty"},
      {"LsRecognizerWithExampleNeedsAction",
       Replace(Replace(kLs, "actions = \"ACTIONS.toml\"", "example = \"raise.bvh\""),
               "  action = \"raise\"\n", ""),
       7, 16, "character[0].ls.recognizer with example needs character[0].ls.action"},
      {"LsUnrecognizedNeedsARecognizer",
       Replace(kLs, "  recognizer = \"models/raise.json\"\n", "  unrecognized = \"hold\"\n"), 8, 18,
       "character[0].ls.unrecognized needs character[0].ls.recognizer"},
      {"LsUnrecognizedChoice", kLs + "  unrecognized = \"stop\"\n", 9, 18,
       "character[0].ls.unrecognized must be one of play, hold, got 'stop'"},
      {"LsJumpHalflifeNegative", kLs + "  jump_halflife = -1\n", 9, 19,
       "character[0].ls.jump_halflife must be >= 0"},
      {"LsTouchHalflifeNegative", kLs + "  touch_halflife = -1\n", 9, 20,
       "character[0].ls.touch_halflife must be >= 0"},
      {"LsActionWithExampleNeedsActionsOrRecognizer",
       Replace(Replace(kLs, "actions = \"ACTIONS.toml\"", "example = \"raise.bvh\""),
               "  recognizer = \"models/raise.json\"\n", ""),
       7, 12, "character[0].ls.action needs actions (an ACTIONS.toml) or recognizer"},
      {"SupervisorOfAKinematicCharacter",
       Replace(kSupervised.substr(1), "motion = \"walk.bvh\"",
               "motion = \"walk.bvh\"\ncontroller = \"kinematic\""),
       5, 1, "character[0].supervisor needs controller = \"kd\""},
      {"ControllersWithoutSupervisor",
       Replace(kSupervised.substr(1),
               "[character.supervisor]\nrate = 30\nblend = \"linear\"\n"
               "start = \"walk\"\npassive = [\"mat\"]\n",
               ""),
       4, 1, "character[0].controllers needs a [character[0].supervisor]"},
      {"SupervisorStartNotInPool",
       Replace(kSupervised.substr(1), "start = \"walk\"", "start = \"run\""), 7, 9,
       "character[0].supervisor.start 'run' is not a controller of the pool (known: walk, "
       "getup)"},
      {"SupervisorBlendChoice", Replace(kSupervised.substr(1), "\"linear\"", "\"cubic\""), 6, 9,
       "character[0].supervisor.blend must be one of spline, linear"},
      {"SupervisorRateZero", Replace(kSupervised.substr(1), "rate = 30", "rate = 0"), 5, 8,
       "character[0].supervisor.rate must be > 0"},
      {"ControllerUnknownType",
       Replace(kSupervised.substr(1), "name = \"getup\"", "name = \"getup\"\ntype = \"cartwheel\""),
       17, 8,
       "character[0].controllers[1].type must be one of clip, motion, protective, reflex, balance, got 'cartwheel'"},
      {"ControllerNameTwice", Replace(kSupervised.substr(1), "name = \"getup\"", "name = \"walk\""),
       16, 8, "character[0].controllers[1].name 'walk' is already the name of"},
      {"ControllerWeightUnknownSegment",
       Replace(kSupervised.substr(1), "hand_l = 0.5", "wrist = 0.5"), 14, 13,
       "character[0].controllers[0].weights has unknown segment 'wrist'"},
      {"ControllerThresholdNegative",
       Replace(kSupervised.substr(1), "threshold = 0.3", "threshold = -1"), 13, 13,
       "character[0].controllers[0].threshold must be >= 0"},
      {"MotionControllerWithClips",
       Replace(kSupervised.substr(1), "name = \"walk\"", "name = \"walk\"\ntype = \"motion\""), 12,
       9,
       "character[0].controllers[0].clips: only a clip controller has clips (a motion controller "
       "plays the character's own motion)"},
      {"ControllerClipsNotStrings", Replace(kSupervised.substr(1), "[\"clips/walk.bvh\"]", "[1]"),
       11, 10, "character[0].controllers[0].clips[0] must be a non-empty string"},
  };
}

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class SceneErrorTest : public ::testing::TestWithParam<Case> {};

TEST_P(SceneErrorTest, ErrorNamesLineColumnAndReason) {
  const Case& c = GetParam();
  auto parsed = ParseScene(c.text, "bad.toml");
  ASSERT_FALSE(parsed.ok()) << c.name << " parsed";
  const Error& e = parsed.error();
  EXPECT_EQ(e.what, "cannot read scene");
  EXPECT_EQ(e.line, c.line) << e.message();
  if (c.column) {
    EXPECT_EQ(e.column, c.column) << e.message();
  }
  EXPECT_NE(e.why.find(c.reason), std::string::npos) << e.message();
  EXPECT_EQ(e.where.rfind("bad.toml:", 0), 0u) << e.message();
}

INSTANTIATE_TEST_SUITE_P(SceneFile, SceneErrorTest, ::testing::ValuesIn(Cases()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace tandem::io
