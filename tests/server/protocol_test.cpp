// Pose frames, hellos and control commands: every bad input is refused with the field named.
#include "tandem/server/protocol.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

namespace tandem::server {
namespace {

PoseFrame Frame(int joints) {
  PoseFrame f{.seq = 7, .time = 1.25, .root = Vec3(0.1, 0.2, 0.9)};
  for (int j = 0; j < joints; ++j)
    f.rotations.push_back(Quat(Eigen::AngleAxisd(0.1 * j, Vec3::UnitX())));
  return f;
}

std::span<const std::byte> Bytes(const std::string& s) {
  return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
}

TEST(PoseFrame, BinaryRoundTripKeepsFloatPrecision) {
  const PoseFrame f = Frame(5);
  const std::string bytes = EncodePoseFrame(f);
  ASSERT_EQ(bytes.size(), kPoseHeaderBytes + 16 * 5);
  auto back = DecodePoseFrame(Bytes(bytes), 5);
  ASSERT_TRUE(back) << back.error().message();
  EXPECT_EQ(back->seq, 7u);
  EXPECT_DOUBLE_EQ(back->time, 1.25);
  EXPECT_NEAR((back->root - f.root).norm(), 0, 1e-6);
  for (int j = 0; j < 5; ++j)
    EXPECT_NEAR(back->rotations[j].angularDistance(f.rotations[j]), 0, 1e-6);
}

TEST(PoseFrame, WrongJointCountNamesBothCounts) {
  auto r = DecodePoseFrame(Bytes(EncodePoseFrame(Frame(4))), 5);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().where, "num_joints");
  EXPECT_NE(r.error().why.find("4 joints"), std::string::npos);
  EXPECT_NE(r.error().why.find("has 5"), std::string::npos);
}

TEST(PoseFrame, WrongSizeAndTruncatedHeaderAreRefused) {
  std::string bytes = EncodePoseFrame(Frame(3));
  bytes.pop_back();
  auto r = DecodePoseFrame(Bytes(bytes), 3);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().where, "size");
  auto h = DecodePoseFrame(Bytes(bytes.substr(0, 10)), 3);
  ASSERT_FALSE(h);
  EXPECT_EQ(h.error().where, "header");
}

TEST(PoseFrame, GarbageHasNoMagic) {
  const std::string garbage(64, '\x5a');
  auto r = DecodePoseFrame(Bytes(garbage), 2);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().where, "magic");
}

TEST(PoseFrame, NanAndInfAreRefusedWhereTheyAre) {
  PoseFrame f = Frame(3);
  f.rotations[2].x() = std::numeric_limits<double>::quiet_NaN();
  auto r = DecodePoseFrame(Bytes(EncodePoseFrame(f)), 3);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().where, "rotations[2]");
  f = Frame(3);
  f.root.z() = std::numeric_limits<double>::infinity();
  r = DecodePoseFrame(Bytes(EncodePoseFrame(f)), 3);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().where, "root");
}

TEST(PoseFrame, ZeroQuaternionIsRefusedNearUnitIsNormalized) {
  PoseFrame f = Frame(2);
  f.rotations[1] = Quat(0, 0, 0, 0);
  EXPECT_FALSE(DecodePoseFrame(Bytes(EncodePoseFrame(f)), 2));
  f.rotations[1] = Quat(1.1, 0, 0, 0);
  auto r = DecodePoseFrame(Bytes(EncodePoseFrame(f)), 2);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->rotations[1].norm(), 1, 1e-12);
}

TEST(PoseJson, ParsesAndChecksLikeBinary) {
  auto ok = ParsePoseJson(
      R"({"type":"pose","seq":3,"root":[0,0,1],"rotations":[[1,0,0,0],[1,0,0,0]]})", 2);
  ASSERT_TRUE(ok) << ok.error().message();
  EXPECT_EQ(ok->seq, 3u);
  EXPECT_FALSE(ParsePoseJson(R"({"type":"pose","root":[0,0,1],"rotations":[[1,0,0,0]]})", 2));
  auto nan =
      ParsePoseJson(R"({"type":"pose","root":[0,0,1],"rotations":[[1,0,0,0],[null,0,0,0]]})", 2);
  ASSERT_FALSE(nan);
  EXPECT_EQ(nan.error().where, "rotations[1]");
  auto bad = ParsePoseJson("{\"type\":\"pose\",", 2);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().why.find("malformed JSON"), std::string::npos);
  EXPECT_FALSE(ParsePoseJson(R"([1,2,3])", 2));
  EXPECT_FALSE(ParsePoseJson(R"({"type":"pose","root":[0,0],"rotations":[]})", 0));
}

TEST(Hello, VersionAndCharacterAreChecked) {
  auto ok =
      ParseHello(R"({"type":"hello","protocol":1,"character":"actor","rate":120})", Role::kPerform);
  ASSERT_TRUE(ok) << ok.error().message();
  EXPECT_EQ(ok->character, "actor");
  EXPECT_EQ(ok->rate, 120);
  auto version = ParseHello(R"({"type":"hello","protocol":99})", Role::kView);
  ASSERT_FALSE(version);
  EXPECT_NE(version.error().why.find("version 99"), std::string::npos);
  auto nameless = ParseHello(R"({"type":"hello","protocol":1})", Role::kPerform);
  ASSERT_FALSE(nameless);
  EXPECT_EQ(nameless.error().where, "character");
  EXPECT_FALSE(ParseHello(R"({"type":"pose","protocol":1})", Role::kView));
  EXPECT_FALSE(ParseHello(R"({"type":"hello","protocol":"one"})", Role::kView));
  EXPECT_TRUE(ParseHello(R"({"type":"hello","protocol":1})", Role::kControl));
}

// What the fuzzer (fuzz/protocol_fuzz.cpp) found: a "type" that is not a string threw out of the
// readers (nothing above them catches, so one message took the server down), and integers were
// converted by nlohmann's get<int> / get<uint32_t>, undefined for 1e20 and a wrap for -1.
TEST(Messages, FieldsOfTheWrongKindAreRefusedNotThrown) {
  auto type = ParsePoseJson(R"({"type":0.5,"root":[0,0,1],"rotations":[[1,0,0,0]]})", 1);
  ASSERT_FALSE(type);
  EXPECT_EQ(type.error().where, "type");
  EXPECT_FALSE(ParseHello(R"({"type":1,"protocol":1})", Role::kView));
  EXPECT_FALSE(ParseCommand(R"({"type":["throw"],"character":"a"})"));
  for (const char* seq : {"1e20", "-1", "4294967296", "2.5"}) {
    auto bad = ParsePoseJson(
        std::string(R"({"type":"pose","root":[0,0,1],"rotations":[[1,0,0,0]],"seq":)") + seq + "}",
        1);
    ASSERT_FALSE(bad) << seq;
    EXPECT_EQ(bad.error().where, "seq") << seq;
  }
  EXPECT_TRUE(ParsePoseJson(R"({"type":"pose","root":[0,0,1],"rotations":[[1,0,0,0]],)"
                            R"("seq":4294967295})",
                            1));
  auto protocol = ParseHello(R"({"type":"hello","protocol":1e20})", Role::kView);
  ASSERT_FALSE(protocol);
  EXPECT_EQ(protocol.error().where, "protocol");
}

TEST(Roles, FromPaths) {
  EXPECT_EQ(RoleFromPath("/perform"), Role::kPerform);
  EXPECT_EQ(RoleFromPath("/view?x=1"), Role::kView);
  EXPECT_EQ(RoleFromPath("/control"), Role::kControl);
  EXPECT_FALSE(RoleFromPath("/other"));
}

TEST(Command, EveryKindParses) {
  auto t = ParseCommand(R"({"type":"throw","character":"actor","body":"head","speed":8})");
  ASSERT_TRUE(t) << t.error().message();
  EXPECT_EQ(std::get<ThrowCommand>(*t).body, "head");
  auto p = ParseCommand(R"({"type":"push","character":"actor","force":[0,100,0],"duration":0.2})");
  ASSERT_TRUE(p);
  EXPECT_EQ(std::get<PushCommand>(*p).force, Vec3(0, 100, 0));
  auto s = ParseCommand(R"({"type":"set","character":"actor","alpha":0.3,"y":null,"kq":200})");
  ASSERT_TRUE(s);
  const auto& set = std::get<SetCommand>(*s);
  EXPECT_EQ(set.alpha, 0.3);
  ASSERT_TRUE(set.y.has_value());
  EXPECT_FALSE(set.y->has_value());
  EXPECT_EQ(set.kq, 200);
  EXPECT_TRUE(std::get<PauseCommand>(*ParseCommand(R"({"type":"pause"})")).paused);
  EXPECT_FALSE(std::get<PauseCommand>(*ParseCommand(R"({"type":"resume"})")).paused);
  EXPECT_EQ(std::get<StepCommand>(*ParseCommand(R"({"type":"step","steps":5})")).steps, 5);
  EXPECT_TRUE(std::holds_alternative<ResetCommand>(*ParseCommand(R"({"type":"reset"})")));
  const auto steer = std::get<SteerCommand>(*ParseCommand(R"({"type":"steer","distance":-0.1})"));
  EXPECT_EQ(steer.distance, -0.1);
  EXPECT_EQ(steer.turn, 0.0);
  auto wild = ParseCommand(R"({"type":"steer","turn":5})");
  ASSERT_FALSE(wild);
  EXPECT_EQ(wild.error().where, "turn");
}

TEST(Command, BadFieldsAreNamed) {
  auto alpha = ParseCommand(R"({"type":"set","character":"actor","alpha":3})");
  ASSERT_FALSE(alpha);
  EXPECT_EQ(alpha.error().where, "alpha");
  auto force = ParseCommand(R"({"type":"push","character":"a","force":[1,2]})");
  ASSERT_FALSE(force);
  EXPECT_EQ(force.error().where, "force");
  auto who = ParseCommand(R"({"type":"throw"})");
  ASSERT_FALSE(who);
  EXPECT_EQ(who.error().where, "character");
  auto type = ParseCommand(R"({"type":"explode"})");
  ASSERT_FALSE(type);
  EXPECT_NE(type.error().why.find("explode"), std::string::npos);
  auto kind = ParseCommand(R"({"type":"set","character":"a","kp":"stiff"})");
  ASSERT_FALSE(kind);
  EXPECT_EQ(kind.error().where, "kp");
  EXPECT_FALSE(ParseCommand("not json"));
}

TEST(ErrorJson, SurvivesBinaryInTheMessage) {
  const std::string j = ErrorJson(Error{"bad", "x", std::string("\xff\xfe", 2)});
  EXPECT_NE(j.find("\"type\":\"error\""), std::string::npos);
}

}  // namespace
}  // namespace tandem::server
